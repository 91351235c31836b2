"""Choosing which distortion terms to estimate, by cross-validation over views.

The seed paper notes that adding tangential or radial terms "has no experience to refer and
the judgement is made only by naked eyes". Here each candidate model (nested sets of
``[k1, k2, p1, p2, k3]``) is fitted on all views but one fold, and scored on the held-out
views, whose poses alone are fitted with the intrinsics frozen. The simplest model whose
held-out RMS is within ``tolerance`` of the best is chosen, so an extra term must *predict*
unseen views better to be kept: a k3 that only bends the model to fit the training views
(k3 = -46 on narrow views) is left out.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import CalibrationError
from ..geometry.camera import CameraModel
from ..progress import Cancelled, Progress, check, report
from .board_warp import BoardWarp
from .bundle_adjust import LMFit, bundle_adjust

CANDIDATE_MODELS: tuple[tuple[str, ...], ...] = (
    (),
    ("k1",),
    ("k1", "k2"),
    ("k1", "k2", "p1", "p2"),
    ("k1", "k2", "k3"),
    ("k1", "k2", "p1", "p2", "k3"),
)


@dataclass(frozen=True)
class ModelScore:
    terms: tuple[str, ...]
    cv_rms_px: float
    fit_rms_px: float


@dataclass(frozen=True)
class ModelSelection:
    chosen: tuple[str, ...]
    scores: tuple[ModelScore, ...]
    folds: int

    def describe(self) -> str:
        parts = [f"{'+'.join(s.terms) or 'none'} {s.cv_rms_px:.4f}" for s in self.scores]
        return (f"distortion terms chosen by {self.folds}-fold cross-validation over views: "
                f"{'+'.join(self.chosen) or 'none'} (held-out RMS px: {', '.join(parts)})")


def _zeroed(camera: CameraModel, terms: Sequence[str]) -> CameraModel:
    names = ("k1", "k2", "p1", "p2", "k3")
    d = np.array([camera.dist[i] if n in terms else 0.0 for i, n in enumerate(names)])
    return camera.with_dist(d)


def heldout_rms(fit_train: LMFit, R0, t0, object_points, image_points, masks) -> np.ndarray:
    """Fit only the poses of held-out views with the training intrinsics; their residuals."""
    test = bundle_adjust(fit_train.camera, R0, t0, object_points, image_points, free=(),
                         masks=masks, warp=fit_train.warp)
    return test.all_residuals


def select_model(
    camera: CameraModel,
    R_cam_board: Sequence[np.ndarray],
    t_cam_board: Sequence[np.ndarray],
    object_points: Sequence[np.ndarray],
    image_points: Sequence[np.ndarray],
    masks: Sequence[np.ndarray],
    *,
    base_free: Sequence[str] = ("fx", "fy", "cx", "cy"),
    warp: BoardWarp | None = None,
    candidates: Sequence[tuple[str, ...]] = CANDIDATE_MODELS,
    folds: int = 5,
    tolerance: float = 0.01,
    progress: Progress | None = None,
    cancelled: Cancelled | None = None,
) -> tuple[ModelSelection, dict[tuple[str, ...], LMFit]]:
    """Score every candidate distortion model by K-fold cross-validation over views.

    ``base_free`` are the terms every candidate estimates (the board's bow among them when
    it is estimated, starting from ``warp``).

    Returns
    -------
    ModelSelection
        The chosen terms and every candidate's held-out RMS.
    dict
        The fit of each candidate on all views (to continue from the chosen one).
    """
    n = len(image_points)
    if n < 4:
        raise CalibrationError("model selection needs at least 4 views")
    k = min(folds, n)
    order = np.arange(n)
    fold_of = order % k
    scores, fits = [], {}
    total = len(candidates) * (k + 1)
    step = 0
    for terms in candidates:
        check(cancelled)
        start = _zeroed(camera, terms)
        full = bundle_adjust(start, R_cam_board, t_cam_board, object_points, image_points,
                      free=(*base_free, *terms), masks=masks, warp=warp, cancelled=cancelled)
        fits[terms] = full
        step += 1
        errs = []
        for f in range(k):
            report(progress, step / total, f"cross-validating distortion model "
                   f"{'+'.join(terms) or 'none'}")
            step += 1
            tr = np.flatnonzero(fold_of != f)
            te = np.flatnonzero(fold_of == f)
            train = bundle_adjust(full.camera, [full.R_cam_board[i] for i in tr],
                           [full.t_cam_board[i] for i in tr], [object_points[i] for i in tr],
                           [image_points[i] for i in tr], free=(*base_free, *terms),
                           masks=[masks[i] for i in tr], warp=full.warp, max_iterations=10)
            errs.append(heldout_rms(train, [full.R_cam_board[i] for i in te],
                                    [full.t_cam_board[i] for i in te],
                                    [object_points[i] for i in te],
                                    [image_points[i] for i in te], [masks[i] for i in te]))
        e = np.concatenate(errs)
        scores.append(ModelScore(tuple(terms), float(np.sqrt(np.mean(np.sum(e * e, axis=1)))),
                                 full.rms_px))
    best = min(s.cv_rms_px for s in scores)
    # Candidates are ordered from simple to complex: the first within tolerance wins.
    by_size = sorted(scores, key=lambda s: len(s.terms))
    chosen = next(s.terms for s in by_size if s.cv_rms_px <= best * (1.0 + tolerance))
    return ModelSelection(chosen, tuple(scores), k), fits
