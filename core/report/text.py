"""Calibration results as text, in the form of the seed paper's Tables 2 and 3."""

from __future__ import annotations

from ..calibration.result import CalibrationResult
from ..calibration.stereo import StereoCalibration
from ..geometry.distortion import OPENCV_NAMES, is_fisheye


def _vec(values, fmt: str = "{:10.5f}") -> str:
    return "[" + " ".join(fmt.format(float(v)) for v in values) + " ]"


def calibration_table(result: CalibrationResult) -> str:
    """The paper's table: fc, cc, alpha_c, kc (each +- 3 sigma) and err."""
    c, s = result.camera, result.sigma3
    used = sum(v.used for v in result.views)
    alpha = c.skew / c.fx
    lines = [
        f"Calibration ({result.method}): {used} of {len(result.views)} views used, "
        f"RMS {result.rms_px:.4f} px",
        f"  fc      = {_vec([c.fx, c.fy])} +- {_vec([s.fx, s.fy])}",
        f"  cc      = {_vec([c.cx, c.cy])} +- {_vec([s.cx, s.cy])}",
        f"  alpha_c = {_vec([alpha])} +- {_vec([s.skew / c.fx])}",
        f"  kc      = {_vec(c.dist)} +- {_vec(s.dist)} ({c.model}: "
        f"{', '.join(c.dist_names)})",
        f"  err     = {_vec(result.err_px)}",
    ]
    if result.warp is not None:
        lines.insert(5, f"  warp    = {_vec(1e3 * result.warp.warp_m)} +- "
                        f"{_vec(1e3 * result.warp_sigma3_m)} mm (board bow at its centre, x y)")
    for note in result.notes:
        lines.append(f"  note: {note}")
    for v in result.views:
        if not v.used:
            lines.append(f"  skipped {v.image}: {v.rejected_because}")
    return "\n".join(lines)


def stereo_table(st: StereoCalibration) -> str:
    """R (Rodrigues), T, baseline (+- 3 sigma), RMS, epipolar error and the rigidity verdict."""
    rep = st.rig.stereo
    assert rep is not None
    from ..geometry.rotations import rvec_from_rotation

    om = rvec_from_rotation(st.R_right_left)
    lines = [
        "Stereo (right from left):",
        f"  om (rad) = {_vec(om)} +- {_vec(rep.rotation_3sigma_rad)}",
        f"  T  (m)   = {_vec(st.t_right_left)} +- {_vec(rep.translation_3sigma_m)}",
        f"  baseline = {rep.baseline_m:.5f} m +- {rep.baseline_3sigma_m:.5f} m",
        f"  RMS {rep.rms_px:.4f} px over {rep.pairs_used} pairs, epipolar error "
        f"{rep.epipolar_px:.4f} px",
        "  rig: " + ("rigid during capture" if rep.rigid else
                     f"NOT rigid: {len(rep.flagged_pairs)} pairs flagged and left out"),
    ]
    for f in rep.flagged_pairs:
        lines.append(f"    pair {f.pair} ({f.left} / {f.right}): {f.reason}")
    return "\n".join(lines)


def bow_text(result: CalibrationResult) -> str:
    """The board's bow at its centre along x and y, mm ± 3 sigma, or "held flat"."""
    if result.warp is None:
        return "held flat"
    w = 1e3 * result.warp.warp_m
    s3 = 1e3 * result.warp_sigma3_m
    return f"{w[0]:+.3f} ± {s3[0]:.3f}, {w[1]:+.3f} ± {s3[1]:.3f}"


def lens_rows(a: CalibrationResult, b: CalibrationResult
              ) -> list[tuple[str, tuple[float, float] | None, tuple[float, float] | None]]:
    """The distortion coefficients of two calibrations, row by row: ``(name, (value, 3
    sigma) of a or None, the same of b)``. Coefficients of the same name are on one row
    when both lenses are pinhole models (or both fisheyes); a fisheye's and a pinhole's are
    on rows of their own, named with the model."""
    def terms(r: CalibrationResult) -> dict[str, tuple[float, float]]:
        c = r.camera
        return {n: (float(c.dist[i]), float(r.sigma3.dist[i]))
                for i, n in enumerate(c.dist_names)}

    ta, tb = terms(a), terms(b)
    if is_fisheye(a.camera.model) != is_fisheye(b.camera.model):
        return ([(f"{n} ({a.camera.model})", v, None) for n, v in ta.items()]
                + [(f"{n} ({b.camera.model})", None, v) for n, v in tb.items()])
    order = [n for n in OPENCV_NAMES if n in ta or n in tb] or list(ta)
    return [(n, ta.get(n), tb.get(n)) for n in order]


def side_by_side(a: CalibrationResult, b: CalibrationResult) -> list[tuple[str, str, str]]:
    """Rows ``(parameter, a, b)`` of two calibrations, for reports."""
    def fmt(v, s):
        return f"{v:.5f} ± {s:.5f}"

    rows = [("fx", fmt(a.camera.fx, a.sigma3.fx), fmt(b.camera.fx, b.sigma3.fx)),
            ("fy", fmt(a.camera.fy, a.sigma3.fy), fmt(b.camera.fy, b.sigma3.fy)),
            ("cx", fmt(a.camera.cx, a.sigma3.cx), fmt(b.camera.cx, b.sigma3.cx)),
            ("cy", fmt(a.camera.cy, a.sigma3.cy), fmt(b.camera.cy, b.sigma3.cy)),
            ("alpha_c", fmt(a.camera.skew / a.camera.fx, a.sigma3.skew / a.camera.fx),
             fmt(b.camera.skew / b.camera.fx, b.sigma3.skew / b.camera.fx))]
    rows.append(("lens model", a.camera.model, b.camera.model))
    for n, va, vb in lens_rows(a, b):
        rows.append((n, fmt(*va) if va else "", fmt(*vb) if vb else ""))
    rows.append(("err x, y", f"{a.err_px[0]:.5f}, {a.err_px[1]:.5f}",
                 f"{b.err_px[0]:.5f}, {b.err_px[1]:.5f}"))
    rows.append(("RMS px", f"{a.rms_px:.5f}", f"{b.rms_px:.5f}"))
    rows.append(("views used", str(sum(v.used for v in a.views)),
                 str(sum(v.used for v in b.views))))
    rows.append(("board bow x, y (mm)", bow_text(a), bow_text(b)))
    return rows


__all__ = ["bow_text", "calibration_table", "lens_rows", "side_by_side", "stereo_table"]
