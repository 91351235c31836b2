"""The two calibration methods, on the same detected corners.

``default``
    Zhang's closed form, then LM over all intrinsics and the full 5-term distortion model
    (or the lens model asked for): what OpenCV or the MATLAB toolbox gives a user.
``refined``
    What the seed paper asks for without "judgement by naked eyes": outlier corners and
    views rejected at stated thresholds (:mod:`.outliers`), the lens model and its terms
    chosen by cross-validation (:mod:`.model_selection`), the control points refined iteratively
    in fronto-parallel views (:mod:`.control_points`), and the board's bow estimated with
    everything else (:mod:`.board_warp`), since no printed board is flat.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..board.detection import Detection
from ..board.spec import BoardSpec
from ..errors import CalibrationError
from ..geometry.camera import CameraModel
from ..geometry.distortion import DEFAULT_MODEL, MODEL_TERMS, is_fisheye
from ..progress import Cancelled, Progress, check, report, sub_progress
from .board_warp import RICH_WARP_NAMES, WARP_NAMES, check_warp, z_points_away
from .bundle_adjust import FULL_MODEL, LMFit, bundle_adjust
from .control_points import refine_control_points
from .model_selection import Candidate, candidates_for, select_model, start_camera
from .outliers import find_outliers
from .residual_structure import check_model
from .result import CalibrationResult, Intrinsics3Sigma, ViewReport
from .zhang import PARALLEL_VIEWS_MESSAGE, zhang_calibrate

METHODS = ("default", "refined")
MIN_VIEWS = 3
CONTROL_POINT_ROUNDS = 3
CONTROL_POINT_TOL_PX = 0.01
SHAPE_TOLERANCE = 0.01  # the richer board shape must predict held-out views 1% better
FISHEYE_GAIN = 0.01  # a fisheye asked for must fit the default method's views 1% better


def _base_free(fix_skew: bool) -> tuple[str, ...]:
    return ("fx", "fy", "cx", "cy") if fix_skew else ("fx", "fy", "cx", "cy", "skew")


def initial_fit(uv: Sequence[np.ndarray], board: BoardSpec, image_size: tuple[int, int], *,
                free: Sequence[str], fix_skew: bool = True,
                cancelled: Cancelled | None = None) -> LMFit:
    """Zhang's closed form, then LM with the given free terms."""
    obj = board.object_points()
    z = zhang_calibrate([obj[:, :2]] * len(uv), uv, zero_skew=fix_skew)
    cam = CameraModel.from_matrix(z.K, None, image_size)
    return bundle_adjust(cam, z.R_cam_board, z.t_cam_board, [obj] * len(uv), uv, free=free,
                  cancelled=cancelled)


def _check_solvable(fit: LMFit) -> None:
    rel = max(fit.sigma3("fx") / fit.camera.fx, fit.sigma3("fy") / fit.camera.fy)
    if not np.isfinite(rel) or rel > 0.2:
        raise CalibrationError(PARALLEL_VIEWS_MESSAGE
                               + f" (fx is uncertain by {100 * rel:.0f}% at 3 sigma)")


def calibrate(
    detections: Sequence[Detection],
    board: BoardSpec,
    image_size: tuple[int, int],
    *,
    method: str = "refined",
    images: Sequence[np.ndarray] | None = None,
    fix_skew: bool = True,
    fit_warp: bool | None = None,
    lens_model: str = "auto",
    progress: Progress | None = None,
    cancelled: Cancelled | None = None,
) -> CalibrationResult:
    """Calibrate one camera from detected board corners.

    Parameters
    ----------
    detections : sequence of Detection
        One per image, found or not (the report lists every image).
    board : BoardSpec
    image_size : tuple of int
        ``(width, height)``.
    method : {"default", "refined"}
    images : sequence of ndarray, shape (H, W), optional
        The grayscale images, in the order of ``detections``; the refined method needs them
        to refine the control points (without them it skips that step and says so).
    fix_skew : bool
        Hold the skew at 0 (the MATLAB toolbox's default ``est_alpha = 0``).
    fit_warp : bool, optional
        Estimate the board's bow (:mod:`.board_warp`). By default the refined method does
        and the default method (what OpenCV gives) holds the board flat.
    lens_model : {"auto", "pinhole-opencv5", "pinhole-opencv8", "pinhole-opencv12", \
"fisheye-kb4"}
        The lens model (:mod:`..geometry.distortion`). ``auto`` is the 5-term model for the
        default method, and for the refined method the family and terms that predict
        held-out views best. A pinhole model asked for is fitted with all its terms. A
        fisheye asked for on a lens that does not need it is not used: the notes say so.

    Returns
    -------
    CalibrationResult

    Raises
    ------
    CalibrationError
        Fewer than 3 usable views, views too close to parallel, a diverged solve, or a
        bow too large for a printed plane.
    """
    if method not in METHODS:
        raise CalibrationError(f"unknown method {method!r}; use one of {', '.join(METHODS)}")
    candidates = candidates_for(lens_model)
    if images is not None and len(images) != len(detections):
        raise CalibrationError(f"{len(images)} images for {len(detections)} detections; give "
                               "one image per detection, in the same order")
    used = [i for i, d in enumerate(detections) if d.found]
    if len(used) < MIN_VIEWS:
        missing = [f"{d.image}: {d.reason}" for d in detections if not d.found]
        raise CalibrationError(
            f"only {len(used)} of {len(detections)} images show the board; at least {MIN_VIEWS} "
            "are needed. Capture more views" + (f" (not found: {'; '.join(missing[:4])})"
                                                if missing else ""))
    uv = [np.asarray(detections[i].corners, float) for i in used]
    warp = (method == "refined") if fit_warp is None else bool(fit_warp)
    base = (*_base_free(fix_skew), *(WARP_NAMES if warp else ()))
    report(progress, 0.02, "closed-form solution")
    fit = initial_fit(uv, board, image_size, free=(*base, *FULL_MODEL), fix_skew=fix_skew,
                      cancelled=cancelled)
    _check_solvable(fit)
    masks = [np.ones(len(u), bool) for u in uv]
    rejected: dict[int, str] = {}
    notes: list[str] = []
    terms: tuple[str, ...] = FULL_MODEL
    if method == "refined":
        fit, uv, masks, rejected, terms, notes = _refined(
            fit, uv, masks, board, used, images, base, candidates, progress, cancelled)
        if is_fisheye(lens_model) and not is_fisheye(fit.camera.model):
            notes.append(_fisheye_not_needed(fit.camera, "predicts held-out views as well"))
    elif lens_model not in ("auto", DEFAULT_MODEL):
        fit, terms, note = _default_model(fit, uv, board, base, lens_model, cancelled)
        if note:
            notes.append(note)
    if warp:
        check_warp(fit.warp)
        notes.append(fit.warp.describe(fit.warp_sigma3_m,
                                       z_away_from_camera=z_points_away(fit.R_cam_board)))
    report(progress, 1.0, "calibrated")
    return _result(method, fit, detections, used, uv, masks, rejected, board, terms, notes)


def _default_model(fit: LMFit, uv, board, base, lens_model, cancelled):
    """The default method with the lens model asked for: all its terms, from the 5-term fit.
    A fisheye that fits no better than the 5-term model is not kept."""
    obj = board.object_points()
    terms = MODEL_TERMS[lens_model]
    other = bundle_adjust(start_camera(fit.camera, Candidate(lens_model, terms)),
                          fit.R_cam_board, fit.t_cam_board, [obj] * len(uv), uv,
                          free=(*base, *terms), warp=fit.warp, cancelled=cancelled)
    if is_fisheye(lens_model) and other.rms_px > fit.rms_px * (1.0 - FISHEYE_GAIN):
        return fit, FULL_MODEL, _fisheye_not_needed(
            fit.camera, f"fits the views as well (RMS {fit.rms_px:.4f} px, the fisheye's "
            f"{other.rms_px:.4f} px)")
    return other, terms, None


def _fisheye_not_needed(camera: CameraModel, why: str) -> str:
    w, h = camera.image_size
    corners = np.array([[-0.5, -0.5], [w - 0.5, h - 0.5], [w - 0.5, -0.5], [-0.5, h - 0.5]])
    xn = camera.undistort_normalized(corners)
    diag = np.degrees(np.arctan(np.linalg.norm(xn[0] - xn[1]) / 2.0)) * 2.0
    return (f"a fisheye lens model was asked for, but this lens's field of view "
            f"({diag:.0f} degrees across the diagonal) does not need one: the "
            f"{camera.model} model {why}, so the simpler model is kept")


def _refined(fit, uv, masks, board, used, images, base, candidates, progress, cancelled):
    obj = board.object_points()
    notes: list[str] = []
    rejected: dict[int, str] = {}
    full = (*base, *FULL_MODEL)
    # (c) outliers, first on the raw corners (a wrong detection would bias everything else).
    # Views are judged only once their corners are refined: a steep view's detected corners
    # are the least accurate, and the refinement is what fixes them.
    fit, masks, rejected = _reject(fit, uv, masks, rejected, obj, full,
                                   views=images is None)
    # The working lens model, for the control points and the outliers: the 5-term model,
    # or the one family asked for. Where the lens model chosen at the end is of another
    # family, the control points are refined once more through it (below): a wide lens
    # seen through the 5-term model would bend the fronto-parallel views, and so the
    # refined corners.
    families = tuple(dict.fromkeys(Candidate(c.model, MODEL_TERMS[c.model])
                                   for c in candidates))
    if len(families) == 1 and families[0].model != DEFAULT_MODEL:
        working = families[0]
        keep = [k for k in range(len(uv)) if k not in rejected]
        fit = bundle_adjust(start_camera(fit.camera, working), fit.R_cam_board,
                            fit.t_cam_board, [obj] * len(keep), [uv[k] for k in keep],
                            free=(*base, *working.terms), masks=[masks[k] for k in keep],
                            warp=fit.warp, cancelled=cancelled)
        full = (*base, *working.terms)
    # (b) control points, re-localized in fronto-parallel views until they stop moving. The
    # working model warps well enough here: the views only need to be made fronto-parallel.
    imgs = [images[i] for i in used] if images is not None else None
    if imgs is not None:
        fit, uv, masks, rejected, note = _control_points(fit, uv, masks, rejected, imgs, board,
                                                         full, progress, cancelled)
        notes.append(note)
    else:
        notes.append("control points not refined: the images were not given")
    selecting = sub_progress(progress, 0.55, 0.75)
    # (a) the lens model, by cross-validation over the views still in use.
    keep = [k for k in range(len(uv)) if k not in rejected]
    sel, fits = _select(fit, uv, masks, keep, obj, base, candidates, selecting, cancelled)
    if sel.chosen.model != fit.camera.model:
        # The corners were refined, and the outliers judged, through another family than
        # the one chosen: once more through the chosen one, and choose again. (A view that
        # was rejected stays out: its pose was never estimated with the others.)
        working = Candidate(sel.chosen.model, MODEL_TERMS[sel.chosen.model])
        full = (*base, *working.terms)
        fit = fits[sel.chosen]
        if imgs is not None:
            fit, uv, masks, rejected, note = _control_points(
                fit, uv, masks, rejected, imgs, board, full, sub_progress(progress, 0.75, 0.8),
                cancelled)
        else:
            masks = [np.ones(len(u), bool) for u in uv]
            fit = _restrict(fit, uv, masks, keep, obj, full)
            fit, masks, rejected = _reject(fit, uv, masks, rejected, obj, full, views=False)
            note = "outlier corners judged again"
        notes.append(f"working lens model changed to {working.model}; {note}")
        keep = [k for k in range(len(uv)) if k not in rejected]
        sel, fits = _select(fit, uv, masks, keep, obj, base, candidates,
                            sub_progress(progress, 0.8, 0.9), cancelled)
    chosen = sel.chosen
    terms = chosen.terms
    fit = fits[chosen]
    notes.insert(0, sel.describe())
    if "warp_x" in base:
        # (d) the board's shape: the richer one is kept only where it predicts held-out
        # views better than mrcal's parabola, by the distortion terms' own test.
        report(progress, 0.9, "cross-validating the board's shape")
        rich = (*[n for n in base if n not in WARP_NAMES], *RICH_WARP_NAMES)
        sel_rich, fits_rich = select_model(
            fit.camera, fit.R_cam_board, fit.t_cam_board, [obj] * len(keep),
            [uv[k] for k in keep], [masks[k] for k in keep], base_free=rich, warp=fit.warp,
            candidates=(Candidate(fit.camera.model, terms),),
            progress=sub_progress(progress, 0.9, 0.99), cancelled=cancelled)
        cv_bow = sel.score(chosen)
        cv_rich = sel_rich.scores[0].cv_rms_px
        if cv_bow > cv_rich * (1.0 + SHAPE_TOLERANCE):
            fit = fits_rich[sel_rich.chosen]
        notes.append(f"board shape chosen by the same cross-validation: "
                     f"{'5-term sag' if fit is not fits[chosen] else 'parabolic bow'} "
                     f"(held-out RMS px: bow {cv_bow:.4f}, 5-term {cv_rich:.4f})")
    n_out = sum(int((~m).sum()) for k, m in enumerate(masks) if k not in rejected)
    notes.append(f"{n_out} outlier corners and {len(rejected)} views rejected "
                 f"(corner threshold 5 robust sigma)")
    return fit, uv, masks, rejected, terms, notes


def _control_points(fit, uv, masks, rejected, imgs, board, full, progress, cancelled):
    """Control points re-localized in fronto-parallel views until they stop moving, then
    the outliers once more (all views, so a view may come back). ``uv`` is updated."""
    obj = board.object_points()
    moved = np.inf
    rounds = 0
    uv = list(uv)
    for rounds in range(1, CONTROL_POINT_ROUNDS + 1):
        check(cancelled)
        report(progress, 0.05 + 0.09 * rounds, f"refining control points, round {rounds}")
        idx = [k for k in range(len(uv)) if k not in rejected]
        new = refine_control_points([imgs[k] for k in idx], fit.camera, fit.R_cam_board,
                                    fit.t_cam_board, board,
                                    start_uv=[uv[k] for k in idx] if rounds > 1 else None,
                                    warp=fit.warp)
        moved = 0.0
        for k, c in zip(idx, new, strict=True):
            ok = np.all(np.isfinite(c), axis=1)
            if ok.any():
                moved = max(moved, float(np.max(np.linalg.norm(c[ok] - uv[k][ok], axis=1))))
            uv[k] = np.where(ok[:, None], c, uv[k])
        fit = bundle_adjust(fit.camera, fit.R_cam_board, fit.t_cam_board, [obj] * len(idx),
                            [uv[k] for k in idx], free=full, masks=[masks[k] for k in idx],
                            warp=fit.warp, cancelled=cancelled)
        if moved < CONTROL_POINT_TOL_PX:
            break
    masks = [np.ones(len(u), bool) for u in uv]
    fit = _restrict(fit, uv, masks, [k for k in range(len(uv)) if k not in rejected], obj, full)
    fit, masks, rejected = _reject(fit, uv, masks, rejected, obj, full)
    return fit, uv, masks, rejected, (f"control points refined in fronto-parallel views: "
                                      f"{rounds} rounds, last move {moved:.4f} px")


def _reject(fit, uv, masks, rejected, obj, free, *, views: bool = True):
    """One round of outlier rejection and a refit; ``fit`` covers the views not rejected.
    With ``views=False`` only corners are left out."""
    keep = [k for k in range(len(uv)) if k not in rejected]
    dec = find_outliers(fit.residuals, [masks[k] for k in keep],
                        min_views=MIN_VIEWS if views else len(keep))
    new_masks = list(masks)
    for j, k in enumerate(keep):
        new_masks[k] = dec.masks[j]
    new_rejected = dict(rejected)
    for j, reason in dec.rejected_views.items():
        new_rejected[keep[j]] = reason
    keep2 = [k for k in range(len(uv)) if k not in new_rejected]
    pos = {k: j for j, k in enumerate(keep)}
    fit2 = bundle_adjust(fit.camera, [fit.R_cam_board[pos[k]] for k in keep2],
                  [fit.t_cam_board[pos[k]] for k in keep2], [obj] * len(keep2),
                  [uv[k] for k in keep2], free=free, masks=[new_masks[k] for k in keep2],
                  warp=fit.warp)
    return fit2, new_masks, new_rejected


def _select(fit, uv, masks, keep, obj, base, candidates, progress, cancelled):
    return select_model(fit.camera, fit.R_cam_board, fit.t_cam_board, [obj] * len(keep),
                        [uv[k] for k in keep], [masks[k] for k in keep], base_free=base,
                        warp=fit.warp, candidates=candidates, progress=progress,
                        cancelled=cancelled)


def _restrict(fit, uv, masks, keep, obj, free):
    return bundle_adjust(fit.camera, fit.R_cam_board, fit.t_cam_board, [obj] * len(keep),
                  [uv[k] for k in keep], free=free, masks=[masks[k] for k in keep],
                  warp=fit.warp)


def _result(method, fit: LMFit, detections, used, uv, masks, rejected, board, terms, notes
            ) -> CalibrationResult:
    keep = [k for k in range(len(used)) if k not in rejected]
    pos = {k: j for j, k in enumerate(keep)}
    views = []
    for i, d in enumerate(detections):
        if not d.found:
            views.append(ViewReport(d.image, False, None, d.reason or "board not found"))
            continue
        k = used.index(i)
        if k in rejected:
            views.append(ViewReport(d.image, False, None, rejected[k]))
            continue
        r = fit.residuals[pos[k]]
        ok = np.all(np.isfinite(r), axis=1)
        rms = float(np.sqrt(np.mean(np.sum(r[ok] ** 2, axis=1))))
        views.append(ViewReport(d.image, True, rms, None, int((~ok).sum())))
    all_r = fit.all_residuals
    err = (float(np.std(all_r[:, 0])), float(np.std(all_r[:, 1])))
    warp = fit.warp if "warp_x" in fit.free else None
    corners = tuple(uv[k] for k in keep)
    model_check = check_model(fit.camera, fit.R_cam_board, fit.t_cam_board, corners,
                              fit.residuals, board, warp)
    if model_check.warning:
        notes = [*notes, f"warning: {model_check.warning}"]
    s3 = Intrinsics3Sigma(fit.sigma3("fx"), fit.sigma3("fy"), fit.sigma3("cx"),
                          fit.sigma3("cy"), fit.sigma3("skew"),
                          np.array([fit.sigma3(n) for n in fit.camera.dist_names]))
    return CalibrationResult(
        method=method, camera=fit.camera, sigma3=s3, rms_px=fit.rms_px, err_px=err,
        views=tuple(views), board=board, R_cam_board=fit.R_cam_board,
        t_cam_board=fit.t_cam_board, estimated=tuple(terms), residuals=fit.residuals,
        corners=corners, notes=tuple(notes), warp=warp,
        warp_sigma3_m=None if warp is None else fit.warp_sigma3_m,
        model_check=model_check)
