"""Choosing the lens model and its distortion terms, by cross-validation over views.

The seed paper notes that adding tangential or radial terms "has no experience to refer and
the judgement is made only by naked eyes". Here each candidate (a lens model of
:mod:`..geometry.distortion` with a set of its terms: nested sets of ``[k1, k2, p1, p2,
k3]``, OpenCV's rational and thin-prism models, Kannala-Brandt's fisheye) is fitted on all
views but one fold, and scored on the held-out views, whose poses alone are fitted with the
intrinsics frozen. Of the 5-term model's sets, the simplest whose held-out RMS is within
``tolerance`` of the best is chosen, so an extra term must *predict* unseen views better to
be kept: a k3 that only bends the model to fit the training views (k3 = -46 on narrow views)
is left out. A candidate that predicts the held-out views consistently worse, view by view,
is not chosen however small the difference. Across the families, of the candidates that
predict as well as the best, the one that determines the intrinsics best is chosen
(:func:`select_model`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import CalibrationError, FormatError
from ..geometry.camera import CameraModel
from ..geometry.distortion import (
    DEFAULT_MODEL,
    LENS_MODELS,
    MODEL_TERMS,
    distort_jacobians,
    is_fisheye,
)
from ..progress import Cancelled, Progress, check, report
from .board_warp import BoardWarp
from .bundle_adjust import LMFit, bundle_adjust

LENS_CHOICES = ("auto", *LENS_MODELS)
#: A candidate whose held-out views are worse than the best's by a paired t above this is
#: not chosen (one-sided, about 1% false alarms at 15 views).
SIGNIFICANCE_T = 2.6
#: Another family is cross-validated only where it fits all views this much better (in RMS)
#: than the best-fitting 5-term set.
WIDE_GAIN = 0.005
#: A principal point farther from the image's centre than this share of its size, along
#: either axis, is not a lens's: the model's extra terms trade against it (a thin prism
#: shifts the image as a displaced principal point does). Such a candidate is not chosen.
PRINCIPAL_POINT_REACH = 0.25


@dataclass(frozen=True)
class Candidate:
    """A lens model and the terms of it that are estimated (the others are 0)."""

    model: str
    terms: tuple[str, ...]

    def label(self) -> str:
        if self.model == DEFAULT_MODEL:
            return "+".join(self.terms) or "none"
        full = self.terms == MODEL_TERMS[self.model]
        return self.model if full else f"{self.model} {'+'.join(self.terms)}"


CANDIDATE_MODELS: tuple[Candidate, ...] = tuple(Candidate(DEFAULT_MODEL, t) for t in (
    (),
    ("k1",),
    ("k1", "k2"),
    ("k1", "k2", "p1", "p2"),
    ("k1", "k2", "k3"),
    ("k1", "k2", "p1", "p2", "k3"),
))
WIDE_MODELS: tuple[Candidate, ...] = tuple(
    Candidate(m, MODEL_TERMS[m]) for m in ("pinhole-opencv8", "pinhole-opencv12", "fisheye-kb4"))


def candidates_for(lens_model: str) -> tuple[Candidate, ...]:
    """The candidates the refined method compares for a ``--lens-model`` choice.

    ``auto`` compares every family. A pinhole model asked for is fitted with all its terms
    (the 5-term one with its nested sets, as before). The fisheye asked for is compared
    with the 5-term model's sets, so that a lens that does not need it keeps the simpler
    model (and the notes say so).
    """
    if lens_model not in LENS_CHOICES:
        raise CalibrationError(f"unknown lens model {lens_model!r}; use one of "
                               f"{', '.join(LENS_CHOICES)}")
    if lens_model == "auto":
        return (*CANDIDATE_MODELS, *WIDE_MODELS)
    if lens_model == DEFAULT_MODEL:
        return CANDIDATE_MODELS
    if is_fisheye(lens_model):
        return (*CANDIDATE_MODELS, Candidate(lens_model, MODEL_TERMS[lens_model]))
    return (Candidate(lens_model, MODEL_TERMS[lens_model]),)


@dataclass(frozen=True)
class ModelScore:
    candidate: Candidate
    cv_rms_px: float
    fit_rms_px: float
    worse_t: float = 0.0  # paired t statistic against the best candidate (:func:`worse_by`)
    intrinsics_3sigma_px: float = 0.0  # mean 3 sigma of fx, fy, cx, cy on all views
    plausible: bool = True  # its principal point within PRINCIPAL_POINT_REACH of the centre

    @property
    def terms(self) -> tuple[str, ...]:
        return self.candidate.terms


@dataclass(frozen=True)
class ModelSelection:
    chosen: Candidate
    scores: tuple[ModelScore, ...]
    folds: int

    def describe(self) -> str:
        parts = [f"{s.candidate.label()} {s.cv_rms_px:.4f}"
                 + ("" if s.plausible else " (principal point implausible)")
                 if np.isfinite(s.cv_rms_px)
                 else f"{s.candidate.label()} "
                      f"{'fits no better' if np.isfinite(s.fit_rms_px) else 'diverged'}"
                 for s in self.scores]
        what = ("distortion terms" if all(s.candidate.model == DEFAULT_MODEL
                                          for s in self.scores) else "lens model")
        return (f"{what} chosen by {self.folds}-fold cross-validation over views: "
                f"{self.chosen.label()} (held-out RMS px: {', '.join(parts)})")

    def score(self, candidate: Candidate) -> float:
        return next(s.cv_rms_px for s in self.scores if s.candidate == candidate)


def start_camera(camera: CameraModel, candidate: Candidate) -> CameraModel:
    """``camera`` in the candidate's lens model, with the terms it does not estimate at 0.

    Coefficients carry over to the same model and to a richer pinhole model. Otherwise the
    candidate starts from the camera's own distortion over the field its image spans: a
    fisheye from its radial curve, a pinhole model from the 5-term model fitted to it
    (both linear least squares), so that LM starts near the candidate's optimum.
    """
    model = candidate.model
    n_terms = len(MODEL_TERMS[model])
    if model == camera.model or (not is_fisheye(model) and not is_fisheye(camera.model)
                                 and n_terms >= len(camera.dist)):
        coeffs = np.concatenate([camera.dist, np.zeros(12)])[:n_terms]
    elif is_fisheye(model):
        coeffs = _fisheye_from_curve(camera)
    else:
        coeffs = np.concatenate([_five_terms_from_curve(camera), np.zeros(12)])[:n_terms]
    names = MODEL_TERMS[model]
    d = np.array([c if n in candidate.terms else 0.0 for c, n in zip(coeffs, names,
                                                                      strict=True)])
    return camera.with_dist(d, model)


def _inverted(camera: CameraModel, xd: np.ndarray, xn: np.ndarray) -> np.ndarray:
    """Where ``xn`` is a true inverse of ``xd`` (finite, and mapped back to it)."""
    ok = np.all(np.isfinite(xn), axis=1)
    back = camera.distort(np.where(ok[:, None], xn, 0.0))
    return ok & (np.max(np.abs(back - xd), axis=1) < 1e-9)


def _five_terms_from_curve(camera: CameraModel) -> np.ndarray:
    """The 5-term model closest to a camera's distortion over its image (linear in the
    coefficients: ``xd = x + J(x) d``)."""
    w, h = camera.image_size
    u, v = np.meshgrid(np.linspace(0, w - 1, 24), np.linspace(0, h - 1, 14))
    uv = np.column_stack([u.ravel(), v.ravel()])
    xd = camera.pixels_to_normalized(uv)
    xn = camera.undistort(xd)
    ok = _inverted(camera, xd, xn)
    if ok.sum() < 10:
        return np.zeros(5)
    _, _, basis = distort_jacobians(xn[ok], np.zeros(5), DEFAULT_MODEL)
    coeffs, *_ = np.linalg.lstsq(basis.reshape(-1, 5), (xd[ok] - xn[ok]).ravel(), rcond=None)
    return coeffs


def _fisheye_from_curve(camera: CameraModel) -> np.ndarray:
    """Kannala-Brandt's ``[k1, k2, k3, k4]`` closest to a camera's radial curve."""
    w, h = camera.image_size
    corners = np.array([[-0.5, -0.5], [w - 0.5, -0.5], [-0.5, h - 0.5], [w - 0.5, h - 0.5]])
    reach = float(np.max(np.linalg.norm(camera.pixels_to_normalized(corners), axis=1)))
    xd = np.column_stack([np.linspace(reach / 50, reach, 50), np.zeros(50)])
    xn = camera.undistort(xd)
    ok = _inverted(camera, xd, xn)
    # Only the increasing part of the curve from the centre: past a fold, roots are others.
    ok &= np.cumprod(np.concatenate([[True], np.diff(xn[:, 0]) > 0])).astype(bool)
    if ok.sum() < 6:
        return np.zeros(4)
    rd, theta = xd[ok, 0], np.arctan(xn[ok, 0])
    # theta_d = theta (1 + k1 theta^2 + ... + k4 theta^8) = rd
    A = np.stack([theta ** (2 * i + 3) for i in range(4)], axis=1)
    coeffs, *_ = np.linalg.lstsq(A, rd - theta, rcond=None)
    return coeffs


def heldout_errors(fit_train: LMFit, R0, t0, object_points, image_points, masks
                   ) -> np.ndarray:
    """Fit only the poses of held-out views with the training intrinsics; the sum of
    squared residuals of each view, shape (V,), px^2."""
    test = bundle_adjust(fit_train.camera, R0, t0, object_points, image_points, free=(),
                         masks=masks, warp=fit_train.warp)
    return np.array([float(np.nansum(r * r)) for r in test.residuals])


def _plausible(camera: CameraModel) -> bool:
    """Whether the principal point is within :data:`PRINCIPAL_POINT_REACH` of the image's
    centre, as a share of its width and height."""
    w, h = camera.image_size
    return bool(abs(camera.cx - (w - 1) / 2.0) <= PRINCIPAL_POINT_REACH * w
                and abs(camera.cy - (h - 1) / 2.0) <= PRINCIPAL_POINT_REACH * h)


def worse_by(sse: np.ndarray, sse_best: np.ndarray) -> float:
    """How significantly a candidate predicts the held-out views worse than the best one:
    the paired t statistic of their per-view squared errors (0 where they are equal)."""
    d = np.asarray(sse, float) - np.asarray(sse_best, float)
    spread = float(np.std(d, ddof=1)) if len(d) > 1 else 0.0
    if spread <= 0.0:
        return 0.0 if abs(float(np.mean(d))) < 1e-300 else float(np.inf * np.sign(np.mean(d)))
    return float(np.mean(d) / (spread / np.sqrt(len(d))))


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
    candidates: Sequence[Candidate] = CANDIDATE_MODELS,
    folds: int = 5,
    tolerance: float = 0.01,
    significance: float = SIGNIFICANCE_T,
    progress: Progress | None = None,
    cancelled: Cancelled | None = None,
) -> tuple[ModelSelection, dict[Candidate, LMFit]]:
    """Score every candidate lens model by K-fold cross-validation over views.

    ``base_free`` are the terms every candidate estimates (the board's bow among them when
    it is estimated, starting from ``warp``). A candidate is *good* when its held-out RMS
    is within ``tolerance`` of the best's and it does not predict the held-out views
    significantly worse: a paired t statistic of the views' squared errors
    (:func:`worse_by`) at most ``significance`` (so a richer model that is better on nearly
    every view is kept even where it gains less than ``tolerance``). Of the 5-term model's
    good sets the smallest stands for its family; of it and the other families' good
    models, the one whose fit determines fx, fy, cx and cy best (the smallest mean 3 sigma)
    is chosen. Models that predict alike can still differ in what they pin down: a thin
    prism trades against the principal point, so a fisheye lens that OpenCV's 12 terms
    describe as well is calibrated with the fisheye's 4. A candidate of another family than
    the 5-term model's whose fit on all views is not :data:`WIDE_GAIN` better than the best
    5-term set's is not cross-validated (nor chosen): held-out views are predicted no
    better than the training views are fitted. A candidate whose principal point is farther
    from the image's centre than :data:`PRINCIPAL_POINT_REACH` of its size is not chosen
    either: its extra terms have traded against the principal point (on a narrow capture a
    thin prism predicts held-out views 10% better with the principal point 280 px off).

    Returns
    -------
    ModelSelection
        The chosen candidate and every candidate's held-out RMS.
    dict
        The fit of each candidate on all views (to continue from the chosen one), by
        :class:`Candidate`.
    """
    n = len(image_points)
    if n < 4:
        raise CalibrationError("model selection needs at least 4 views")
    k = min(folds, n)
    order = np.arange(n)
    fold_of = order % k
    scores, fits, per_view = [], {}, []
    five_rms: list[float] = []
    n_corners = sum(int(np.sum(m)) for m in masks)
    total = len(candidates) * (k + 1)
    step = 0
    for cand in candidates:
        check(cancelled)
        terms = cand.terms
        start = start_camera(camera, cand)
        try:
            full = bundle_adjust(start, R_cam_board, t_cam_board, object_points, image_points,
                                 free=(*base_free, *terms), masks=masks, warp=warp,
                                 cancelled=cancelled)
        except (CalibrationError, FormatError):
            if cand.model == DEFAULT_MODEL or not five_rms:
                raise
            full = None  # another family that diverges is simply not a candidate
        step += 1
        if full is not None:
            fits[cand] = full
        if full is None or (cand.model != DEFAULT_MODEL and five_rms
                            and full.rms_px > min(five_rms) * (1.0 - WIDE_GAIN)):
            # Another family that fits all views no better than the 5-term model cannot
            # predict held-out views better: it is not cross-validated.
            step += k
            scores.append(ModelScore(cand, float("nan"),
                                     float("nan") if full is None else full.rms_px))
            per_view.append(np.full(n, np.nan))
            continue
        if cand.model == DEFAULT_MODEL:
            five_rms.append(full.rms_px)
        sse = np.zeros(n)
        for f in range(k):
            report(progress, step / total, f"cross-validating lens model {cand.label()}")
            step += 1
            tr = np.flatnonzero(fold_of != f)
            te = np.flatnonzero(fold_of == f)
            train = bundle_adjust(full.camera, [full.R_cam_board[i] for i in tr],
                           [full.t_cam_board[i] for i in tr], [object_points[i] for i in tr],
                           [image_points[i] for i in tr], free=(*base_free, *terms),
                           masks=[masks[i] for i in tr], warp=full.warp, max_iterations=10)
            sse[te] = heldout_errors(train, [full.R_cam_board[i] for i in te],
                                     [full.t_cam_board[i] for i in te],
                                     [object_points[i] for i in te],
                                     [image_points[i] for i in te], [masks[i] for i in te])
        per_view.append(sse)
        scores.append(ModelScore(cand, float(np.sqrt(sse.sum() / n_corners)), full.rms_px,
                                 intrinsics_3sigma_px=float(np.mean(
                                     [full.sigma3(t) for t in ("fx", "fy", "cx", "cy")])),
                                 plausible=_plausible(full.camera)))
    # An implausible candidate is left out of the choice (all are kept if none is plausible).
    usable = [s.plausible and np.isfinite(s.cv_rms_px) for s in scores]
    if not any(usable):
        usable = [bool(np.isfinite(s.cv_rms_px)) for s in scores]
    i_best = int(np.nanargmin([s.cv_rms_px if u else np.nan
                               for s, u in zip(scores, usable, strict=True)]))
    best = scores[i_best].cv_rms_px
    scores = [dataclasses.replace(s, worse_t=worse_by(e, per_view[i_best]))
              for s, e in zip(scores, per_view, strict=True)]
    scores_used = [s for s, u in zip(scores, usable, strict=True) if u]
    good = [s for s in scores_used if s.cv_rms_px <= best * (1.0 + tolerance)
            and s.worse_t <= significance]
    # The 5-term model's smallest good set stands for its family; of it and the other
    # families' good models, the one that determines the intrinsics best is chosen.
    five = sorted((s for s in good if s.candidate.model == DEFAULT_MODEL),
                  key=lambda s: len(s.terms))
    others = [s for s in good if s.candidate.model != DEFAULT_MODEL]
    chosen = min([*five[:1], *others], key=lambda s: s.intrinsics_3sigma_px).candidate
    return ModelSelection(chosen, tuple(scores), k), fits
