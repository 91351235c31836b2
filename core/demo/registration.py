"""The demo's court registration: the review rally's rig registered to the court from
clicked keypoints, against the rig it was rendered with.

:func:`run_registration` projects every court keypoint
(:data:`courtside.core.court.model.KEYPOINTS`) that both cameras of the true rig
(:func:`courtside.core.synth.rally.courtside_rig`) see into each camera, adds seeded click
noise (``CLICK_SIGMA_PX``, 0.5 px), and expresses the rig in the left camera's frame as
``stereo-calibrate`` would give it: the relative pose off the truth by a seeded draw from a
plausible stereo covariance (``REL_ROT_SIGMA_RAD``, ``REL_T_SIGMA_M``), which goes into the
rig as its ``relative_pose_cov``. It then calls
:func:`courtside.core.court.registration.register_court` and compares the result with the
truth.
"""

from __future__ import annotations

import html
from dataclasses import dataclass

import numpy as np

from ..court.model import KEYPOINTS
from ..geometry.rig import PosedCamera, Rig, StereoReport
from ..geometry.rotations import rotation_angle, rotation_from_rvec, rvec_from_rotation
from ..progress import Cancelled, Progress, check, report

CLICK_SIGMA_PX = 0.5
SEED = 8
REL_ROT_SIGMA_RAD = 3e-4   # per component of the rotation vector (about 0.017°)
REL_T_SIGMA_M = 0.004      # per component of the translation, over a 13 m baseline
_EDGE_PX = 8.0             # a keypoint this close to the image border is not clicked


@dataclass(frozen=True)
class RegistrationDemo:
    """What the registration section found (all against the true rig).

    Attributes
    ----------
    keypoints : tuple of str
        The keypoints clicked (those both cameras see).
    per_point_px : dict of str to dict of str to float
        ``[camera][keypoint]``: reprojection error after the fit, pixels.
    rms_px : float
        Over every point of both cameras.
    camera_error_mm : dict of str to float
        Distance of each registered optical centre from the true one, mm.
    camera_positions_m, true_positions_m : dict of str to list of 3 float
    relative_pose, relative_pose_moved_deg, relative_pose_moved_mm, relative_pose_moved_sigmas
        As :class:`courtside.core.court.registration.Registration` reports them.
    relative_error_before_deg, relative_error_before_mm : float
        How far the stereo calibration's relative pose was from the truth.
    relative_error_after_deg, relative_error_after_mm : float
        How far the registered one is.
    warnings : tuple of str
    """

    keypoints: tuple[str, ...]
    per_point_px: dict[str, dict[str, float]]
    rms_px: float
    camera_error_mm: dict[str, float]
    camera_positions_m: dict[str, list[float]]
    true_positions_m: dict[str, list[float]]
    relative_pose: str
    relative_pose_moved_deg: float
    relative_pose_moved_mm: float
    relative_pose_moved_sigmas: float | None
    relative_error_before_deg: float
    relative_error_before_mm: float
    relative_error_after_deg: float
    relative_error_after_mm: float
    warnings: tuple[str, ...]

    def as_dict(self) -> dict:
        return {"click_sigma_px": CLICK_SIGMA_PX, "seed": SEED,
                "prior_sigma": {"rotation_rad": REL_ROT_SIGMA_RAD, "translation_m": REL_T_SIGMA_M},
                "keypoints": list(self.keypoints), "per_point_px": self.per_point_px,
                "rms_px": self.rms_px, "camera_error_mm": self.camera_error_mm,
                "camera_positions_m": self.camera_positions_m,
                "true_positions_m": self.true_positions_m,
                "relative_pose": self.relative_pose,
                "relative_pose_moved_deg": self.relative_pose_moved_deg,
                "relative_pose_moved_mm": self.relative_pose_moved_mm,
                "relative_pose_moved_sigmas": self.relative_pose_moved_sigmas,
                "relative_error_vs_truth": {
                    "before_deg": self.relative_error_before_deg,
                    "before_mm": self.relative_error_before_mm,
                    "after_deg": self.relative_error_after_deg,
                    "after_mm": self.relative_error_after_mm},
                "warnings": list(self.warnings)}


def _visible(cam: PosedCamera, names: list[str]) -> tuple[list[str], np.ndarray]:
    X = np.array([KEYPOINTS[n] for n in names])
    depth = (X @ cam.R_cam_world.T + cam.t_cam_world)[:, 2]
    uv = cam.camera.project(X, cam.R_cam_world, cam.t_cam_world)
    w, h = cam.camera.image_size
    ok = (depth > 0) & (uv[:, 0] > _EDGE_PX) & (uv[:, 0] < w - 1 - _EDGE_PX) \
        & (uv[:, 1] > _EDGE_PX) & (uv[:, 1] < h - 1 - _EDGE_PX)
    return [n for n, k in zip(names, ok, strict=True) if k], uv


def _relative(a: PosedCamera, b: PosedCamera) -> tuple[np.ndarray, np.ndarray]:
    R = b.R_cam_world @ a.R_cam_world.T
    return R, b.t_cam_world - R @ a.t_cam_world


def _stereo_rig(true: Rig, rng: np.random.Generator) -> Rig:
    """The true rig in its left camera's frame, its relative pose off by a draw from the
    covariance a stereo calibration would report."""
    left, right = true.cameras[0], true.cameras[1]
    R, t = _relative(left, right)
    sig = np.array([REL_ROT_SIGMA_RAD] * 3 + [REL_T_SIGMA_M] * 3)
    cov = np.diag(sig ** 2)
    d = rng.normal(0.0, sig)
    R_est = rotation_from_rvec(rvec_from_rotation(R) + d[:3])
    t_est = t + d[3:]
    baseline = float(np.linalg.norm(t_est))
    report_ = StereoReport(rms_px=0.3, epipolar_px=0.2, baseline_m=baseline,
                           baseline_3sigma_m=3 * REL_T_SIGMA_M, rigid=True,
                           rotation_3sigma_rad=(3 * REL_ROT_SIGMA_RAD,) * 3,
                           translation_3sigma_m=(3 * REL_T_SIGMA_M,) * 3, pairs_used=16,
                           relative_pose_cov=cov)
    cams = (PosedCamera(left.name, left.camera, np.eye(3), np.zeros(3)),
            PosedCamera(right.name, right.camera, R_est, t_est))
    return Rig(cams, "left", report_)


def run_registration(*, progress: Progress | None = None,
                     cancelled: Cancelled | None = None) -> RegistrationDemo:
    """Register the review rally's rig to the court from noisy clicked keypoints.

    Returns
    -------
    RegistrationDemo
    """
    from ..court.registration import register_court
    from ..synth.rally import courtside_rig

    check(cancelled)
    report(progress, 0.0, "registering the rig to the court")
    rng = np.random.default_rng(SEED)
    true = courtside_rig()
    names = list(KEYPOINTS)
    seen = {}
    for cam in true.cameras:
        vis, uv = _visible(cam, names)
        seen[cam.name] = (set(vis), uv)
    common = [n for n in names if all(n in v for v, _ in seen.values())]
    points = {}
    for cam in true.cameras:
        uv = seen[cam.name][1]
        points[cam.name] = {n: tuple(float(c) for c in uv[names.index(n)]
                                     + rng.normal(0.0, CLICK_SIGMA_PX, 2)) for n in common}
    stereo_rig = _stereo_rig(true, rng)
    reg = register_court(stereo_rig, points, point_sigma_px=CLICK_SIGMA_PX)
    check(cancelled)
    true_pos = {c.name: c.centre_world for c in true.cameras}
    R_true, t_true = _relative(*true.cameras[:2])
    R_before, t_before = _relative(*stereo_rig.cameras[:2])
    R_after, t_after = _relative(*reg.rig.cameras[:2])
    report(progress, 1.0, "rig registered")
    return RegistrationDemo(
        keypoints=tuple(common), per_point_px=reg.per_point_px, rms_px=float(reg.rms_px),
        camera_error_mm={n: float(1000 * np.linalg.norm(reg.camera_positions[n] - p))
                         for n, p in true_pos.items()},
        camera_positions_m={n: [float(v) for v in p] for n, p in reg.camera_positions.items()},
        true_positions_m={n: [float(v) for v in p] for n, p in true_pos.items()},
        relative_pose=reg.relative_pose,
        relative_pose_moved_deg=float(reg.relative_pose_moved_deg),
        relative_pose_moved_mm=float(reg.relative_pose_moved_mm),
        relative_pose_moved_sigmas=(None if reg.relative_pose_moved_sigmas is None
                                    else float(reg.relative_pose_moved_sigmas)),
        relative_error_before_deg=float(np.degrees(rotation_angle(R_before @ R_true.T))),
        relative_error_before_mm=float(1000 * np.linalg.norm(t_before - t_true)),
        relative_error_after_deg=float(np.degrees(rotation_angle(R_after @ R_true.T))),
        relative_error_after_mm=float(1000 * np.linalg.norm(t_after - t_true)),
        warnings=tuple(reg.warnings))


def registration_html(r: RegistrationDemo, figures: dict[str, str]) -> str:
    """The report's registration section. ``figures``: ``{"errors": file name}``."""
    cams = list(r.per_point_px)
    head = "".join(f"<th>{html.escape(c)} camera (px)</th>" for c in cams)
    rows = [f"<tr><th>keypoint</th>{head}</tr>"]
    for k in r.keypoints:
        cells = "".join(f'<td class="num">{r.per_point_px[c][k]:.3f}</td>' for c in cams)
        rows.append(f"<tr><td>{html.escape(k)}</td>{cells}</tr>")
    pos = ["<tr><th>camera</th><th>registered position (m)</th><th>true position (m)</th>"
           "<th>error (mm)</th></tr>"]
    for c in cams:
        p, q = r.camera_positions_m[c], r.true_positions_m[c]
        pos.append(f"<tr><td>{html.escape(c)}</td>"
                   f'<td class="num">[{", ".join(f"{v:.4f}" for v in p)}]</td>'
                   f'<td class="num">[{", ".join(f"{v:.4f}" for v in q)}]</td>'
                   f'<td class="num">{r.camera_error_mm[c]:.1f}</td></tr>')
    sig = ("" if r.relative_pose_moved_sigmas is None
           else f" ({r.relative_pose_moved_sigmas:.2f} sigma of the stereo calibration)")
    warn = "".join(f"<li>{html.escape(w)}</li>" for w in r.warnings) or "<li>none</li>"
    worst = max(v for d in r.per_point_px.values() for v in d.values())
    fig = figures.get("errors")
    img = (f'<figure><img src="{html.escape(fig)}" alt="reprojection error per keypoint">'
           "<figcaption>Reprojection error of every clicked keypoint after the fit, both "
           f"cameras. The clicks carry {CLICK_SIGMA_PX:g} px of noise per axis, so errors of "
           "about that size are expected.</figcaption></figure>") if fig else ""
    err = r.camera_error_mm
    return f"""<h2 id="registration">2. Court registration</h2>
<div class="box"><p><b>What the demo did.</b> It took the rig that rendered the rally of
section 3 (two 1280x720 cameras high behind the near baseline, 13 m apart) and clicked
{len(r.keypoints)} court keypoints in both views: their true projections plus
{CLICK_SIGMA_PX:g} px of seeded noise per axis. The rig started in the left camera's frame, as
<code>stereo-calibrate</code> leaves it, with its relative pose off the truth by
{r.relative_error_before_deg:.4f}° and {r.relative_error_before_mm:.1f} mm (a draw from a
stereo covariance of {1000 * REL_ROT_SIGMA_RAD:.2f} mrad and {1000 * REL_T_SIGMA_M:.0f} mm
per component, stored in the rig as its prior). <code>register-court</code> then posed both
cameras in the court frame.</p>
<p><b>Findings.</b> Reprojection error {r.rms_px:.3f} px RMS over both cameras (worst point
{worst:.3f} px). The registered optical centres are {err[cams[0]]:.1f} mm ({cams[0]}) and
{err[cams[1]]:.1f} mm ({cams[1]}) from the true ones, seen from about 20 m. The relative pose
was {html.escape(r.relative_pose)}: the fit moved it by {r.relative_pose_moved_deg:.4f}° and
{r.relative_pose_moved_mm:.1f} mm{sig}, leaving it {r.relative_error_after_deg:.4f}° and
{r.relative_error_after_mm:.1f} mm from the truth.</p></div>
<h3>Camera positions in the court frame</h3><table>{"".join(pos)}</table>
<h3>Reprojection error per keypoint</h3><table>{"".join(rows)}</table>
<p><b>Warnings</b></p><ul>{warn}</ul>
{img}
"""


__all__ = ["RegistrationDemo", "registration_html", "run_registration"]
