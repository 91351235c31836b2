"""A camera's lens written in a format's own model: exactly where the format holds it, refit
over the whole image where it does not.

Each format names a few lens models (:class:`FormatLens`): Kalibr's ``radtan`` is OpenCV's
pinhole model without k3 and without the rational and thin-prism terms; ROS's
``rational_polynomial`` and COLMAP's ``FULL_OPENCV`` are OpenCV's 8-term model, without the
thin-prism terms s1 to s4. A camera whose non-zero terms the format's model holds is written
as it is (:func:`written_camera`); otherwise the model's coefficients are fitted again so
that it images rays where the camera does (:func:`refit_lens`), fx, fy, cx, cy and skew
kept:

1. a grid of pixels covers the whole image, its edges and corners included
   (:data:`GRID_POINTS` along the longer side);
2. each is undistorted with the camera's own model, giving the normalized ray it sees;
3. the target model's coefficients are the linear least-squares solution that makes it
   project those rays where the camera does: pixels are linear in every coefficient but
   the rational denominator's k4, k5 and k6, which are kept at the camera's own values
   (zero when it has none). Fitting them too (Levenberg-Marquardt) gains nothing and costs
   much: refitting 12-term cameras into the 8-term model, its largest difference was no
   smaller (0.00302 px either way for a 640x480 camera, 0.2712 against 0.2709 px for a
   1280x720 wide lens), but the rational model trades its numerator against its
   denominator and the free fit wandered to coefficients of several units in both (k1 =
   -0.28 became -7.5), far from the calibration and wild outside the image;
4. the figure reported is the largest distance between where the two models put the same
   ray (:func:`largest_difference`): the largest over the grid, then searched for around
   the grid's largest values on ever finer grids, so that a peak between grid points is
   found too. For the lenses tried the peak is at a corner, which the grid holds; for a
   peak inside a 640x480 image the grid alone comes within 1e-7 px of it and the search
   within 1e-10 px, so that the figure bounds every pixel's difference. The RMS is over the
   grid.

The camera's own projection of each ray is the reference, not the grid pixel: where the
camera's distortion does not invert (its round trip misses the pixel by more than
:data:`ROUND_TRIP_PX`) no refit can reproduce it and the figure is infinite.

An export refuses a refit whose figure exceeds its ``max_refit_px``
(:data:`DEFAULT_MAX_REFIT_PX` by default) with :func:`refuse_refit`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from ...errors import FormatError
from ...geometry.camera import CameraModel
from ...geometry.distortion import MODEL_TERMS, distort, distort_jacobians, is_fisheye

GRID_POINTS = 129  # grid points along the image's longer side
DEFAULT_MAX_REFIT_PX = 0.05  # the largest difference an export accepts unless told otherwise
ROUND_TRIP_PX = 1e-3  # a camera whose undistortion misses a pixel by more does not invert
RATIONAL_DENOMINATOR = ("k4", "k5", "k6")  # pinhole terms pixels are not linear in: kept
#: The formats that hold each lens model without a refit, for messages.
HELD_BY = {
    "pinhole-opencv5": "opencv, ros or colmap",
    "pinhole-opencv8": "opencv, ros or colmap",
    "pinhole-opencv12": "opencv",
    "fisheye-kb4": "opencv, ros, kalibr or colmap",
}
_SEARCH_CANDIDATES = 8  # grid points around which the largest difference is searched for
_SEARCH_LEVELS = 6  # each level a 9x9 grid four times finer than the last


@dataclass(frozen=True)
class FormatLens:
    """A lens model as a format names and holds it.

    Attributes
    ----------
    tool : str
        The format's owner, for messages (``"Kalibr"``).
    name : str
        The format's name for the model (``"radtan"``, ``"rational_polynomial"``).
    model : str
        The courtside lens model it is (:data:`.distortion.MODEL_TERMS`).
    terms : tuple of str
        The coefficients of ``model`` the format holds; the others are zero in it.
    """

    tool: str
    name: str
    model: str
    terms: tuple[str, ...]

    def holds(self, camera: CameraModel) -> bool:
        """Whether the camera is this model exactly: the same family (pinhole or fisheye),
        and every non-zero coefficient one of :attr:`terms`."""
        if is_fisheye(camera.model) != is_fisheye(self.model):
            return False
        return all(v == 0 or n in self.terms for n, v in zip(camera.dist_names, camera.dist,
                                                              strict=True))

    def exact(self, camera: CameraModel) -> CameraModel:
        """The camera as this model, its coefficients moved by name (:meth:`holds` it)."""
        own = dict(zip(camera.dist_names, camera.dist, strict=True))
        return camera.with_dist(np.array([own.get(n, 0.0) if n in self.terms else 0.0
                                          for n in MODEL_TERMS[self.model]]), self.model)


@dataclass(frozen=True)
class LensRefit:
    """A camera's stand-in in a format's lens model, and what it costs.

    Attributes
    ----------
    name : str
        The camera's name.
    source : CameraModel
        The camera as calibrated.
    lens : FormatLens
        The format's model it was refit into.
    camera : CameraModel
        The refit camera: the source's fx, fy, cx, cy and skew, ``lens.model`` with the
        :attr:`fitted` terms, the rational denominator's k4, k5, k6 (where ``lens.terms``
        has them) kept from the source, and zero for the model's other terms.
    fitted : tuple of str
        The coefficients fitted: ``lens.terms`` but the rational denominator's, which keep
        the source's values.
    dropped : tuple of (str, float)
        The source's non-zero coefficients the format's model has no room for (all of them
        when the refit changes the family).
    max_px : float
        Largest pixel distance between the two models' projections of one ray, over the
        image (infinite when the source does not invert over the whole image).
    rms_px : float
        Root mean square of that distance over the grid.
    """

    name: str
    source: CameraModel
    lens: FormatLens
    camera: CameraModel
    fitted: tuple[str, ...]
    dropped: tuple[tuple[str, float], ...]
    max_px: float
    rms_px: float

    @property
    def source_model(self) -> str:
        """The source camera's lens model (``"pinhole-opencv12"``)."""
        return self.source.model

    @property
    def target_model(self) -> str:
        """The lens model written (``"pinhole-opencv8"``)."""
        return self.camera.model

    def dropped_text(self) -> str:
        """``"k3 = 0.02"``: the dropped coefficients and their values."""
        return ", ".join(f"{n} = {v:.6g}" for n, v in self.dropped)

    def summary(self) -> str:
        """One line: the camera, what its format has no room for, and the difference the
        refit introduces."""
        w, h = self.camera.image_size
        return (f"camera '{self.name}': {self.source_model} with {self.dropped_text()} refit "
                f"into {self.lens.name} ({self.fitted_text()}); it moves pixels by up to "
                f"{self.max_px:.4f} px (RMS {self.rms_px:.4f} px) over the {w}x{h} image")

    @property
    def k3(self) -> float:
        """The source's k3 that the format has no room for (0 when it has), as the k3 refit
        reported it before the other lens models."""
        return float(dict(self.dropped).get("k3", 0.0))

    def fitted_text(self) -> str:
        """``"k1, k2, p1, p2"``, or ``"k1, k2, p1, p2, k3 fitted, k4, k5, k6 kept"``."""
        kept = [t for t in self.lens.terms if t not in self.fitted]
        return ", ".join(self.fitted) + (f" fitted, {', '.join(kept)} kept" if kept else "")


def image_grid(image_size: tuple[int, int], points: int = GRID_POINTS) -> np.ndarray:
    """Pixels on a regular grid from the first pixel centre to the last, both included.

    Parameters
    ----------
    image_size : tuple of int
        ``(width, height)``.
    points : int
        Grid points along the longer side; the shorter side gets as many in proportion
        (at least 2).

    Returns
    -------
    ndarray, shape (N, 2)
        ``(u, v)`` pixels, pixel (0, 0) the centre of the top-left pixel.
    """
    w, h = image_size
    longer = max(w, h)
    nu, nv = (max(2, round(points * side / longer)) for side in (w, h))
    u, v = np.meshgrid(np.linspace(0.0, w - 1.0, nu), np.linspace(0.0, h - 1.0, nv))
    return np.column_stack([u.ravel(), v.ravel()])


def _rays(camera: CameraModel, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rays the camera sees at ``uv``, where it images them, and which pixels invert."""
    xn = camera.undistort_normalized(uv)
    with np.errstate(all="ignore"):
        seen = camera.normalized_to_pixels(camera.distort(xn))
        ok = np.all(np.isfinite(xn), axis=1) & (np.linalg.norm(seen - uv, axis=1)
                                                <= ROUND_TRIP_PX)
    return xn, seen, ok


def pixel_difference(source: CameraModel, refit: CameraModel, uv: np.ndarray) -> np.ndarray:
    """How far ``refit`` puts the rays that ``source`` sees at ``uv``, shape (N,).

    Parameters
    ----------
    source, refit : CameraModel
        The same image size; ``refit`` in any lens model.
    uv : ndarray, shape (N, 2)
        Pixels of ``source``.

    Returns
    -------
    ndarray, shape (N,)
        Pixels; infinite where ``source`` does not invert (:data:`ROUND_TRIP_PX`).
    """
    xn, seen, ok = _rays(source, np.asarray(uv, dtype=float).reshape(-1, 2))
    with np.errstate(all="ignore"):
        moved = np.linalg.norm(refit.normalized_to_pixels(refit.distort(xn)) - seen, axis=1)
    return np.where(ok & np.isfinite(moved), moved, np.inf)


def largest_difference(source: CameraModel, refit: CameraModel,
                       points: int = GRID_POINTS) -> float:
    """The largest distance between where two cameras put the rays ``source`` sees over its
    whole image.

    The largest over :func:`image_grid`, then searched for around the grid's
    :data:`_SEARCH_CANDIDATES` largest values on 9x9 grids, each four times finer than the
    last (:data:`_SEARCH_LEVELS` of them), so that a peak between grid points is found.

    Parameters
    ----------
    source, refit : CameraModel
        The same image size; any lens models.
    points : int
        Grid points along the image's longer side.

    Returns
    -------
    float
        Pixels; infinite where ``source`` does not invert (:data:`ROUND_TRIP_PX`).
    """
    w, h = source.image_size
    uv = image_grid(source.image_size, points)
    moved = pixel_difference(source, refit, uv)
    best = float(moved.max())
    if not math.isfinite(best):
        return math.inf
    step = np.array([(w - 1.0) / max(1, len(np.unique(uv[:, 0])) - 1),
                     (h - 1.0) / max(1, len(np.unique(uv[:, 1])) - 1)])
    centres = uv[np.argsort(moved)[-_SEARCH_CANDIDATES:]]
    offsets = np.stack(np.meshgrid(np.linspace(-1, 1, 9), np.linspace(-1, 1, 9)),
                       axis=-1).reshape(-1, 2)
    for _ in range(_SEARCH_LEVELS):
        pts = np.clip(centres[:, None, :] + offsets[None] * step, 0.0, [w - 1.0, h - 1.0])
        d = pixel_difference(source, refit, pts.reshape(-1, 2)).reshape(len(centres), -1)
        best = max(best, float(d.max()))
        centres = pts[np.arange(len(centres)), np.argmax(d, axis=1)]
        step = step / 4.0
    return best


def _fit(camera: CameraModel, model: str, free: list[int], start: np.ndarray,
         xn: np.ndarray, seen: np.ndarray) -> np.ndarray:
    """``start`` with the coefficients ``free`` fitted so that it images ``xn`` at ``seen``;
    pixels are linear in them (none is a rational denominator's)."""
    linear = np.array([[camera.fx, camera.skew], [0.0, camera.fy]])
    coeffs = start.copy()
    coeffs[free] = 0.0
    # uv = uv(0) + J c, J the same for every c: d_dist does not depend on the free terms.
    xd0, _, d_dist = distort_jacobians(xn, coeffs, model)
    J = np.einsum("ij,njk->nik", linear, d_dist[:, :, free]).reshape(-1, len(free))
    b = (seen - camera.normalized_to_pixels(xd0)).reshape(-1)
    coeffs[free] = np.linalg.lstsq(J, b, rcond=None)[0]
    return coeffs


def refit_lens(camera: CameraModel, lens: FormatLens, name: str = "camera") -> LensRefit:
    """Fit a format's lens model so that it images rays where ``camera`` does.

    Parameters
    ----------
    camera : CameraModel
        Any camera; one that ``lens`` holds refits to its own coefficients.
    lens : FormatLens
        The model and the coefficients of it the format holds: all fitted but the rational
        denominator's k4, k5, k6, which keep the camera's values; the model's other
        coefficients are zero.
    name : str
        The camera's name, kept in the result for messages.

    Returns
    -------
    LensRefit
    """
    names = MODEL_TERMS[lens.model]
    pinhole = not is_fisheye(lens.model)
    fitted = tuple(t for t in lens.terms if not (pinhole and t in RATIONAL_DENOMINATOR))
    free = [names.index(t) for t in fitted]
    same_family = is_fisheye(camera.model) == is_fisheye(lens.model)
    own = dict(zip(camera.dist_names, camera.dist, strict=True)) if same_family else {}
    start = np.array([own.get(n, 0.0) if n in lens.terms else 0.0 for n in names])
    uv = image_grid(camera.image_size)
    xn, seen, ok = _rays(camera, uv)
    coeffs = _fit(camera, lens.model, free, start, xn[ok], seen[ok]) if ok.any() else start
    if not np.all(np.isfinite(coeffs)):
        coeffs = start
    refit = camera.with_dist(coeffs, lens.model)
    dropped = tuple((n, float(v)) for n, v in zip(camera.dist_names, camera.dist, strict=True)
                    if v != 0 and not (same_family and n in lens.terms))
    with np.errstate(all="ignore"):
        moved = np.linalg.norm(refit.normalized_to_pixels(distort(xn, coeffs, lens.model))
                               - seen, axis=1)
    if not (ok.all() and np.all(np.isfinite(moved))):
        return LensRefit(name, camera, lens, refit, fitted, dropped, math.inf, math.inf)
    return LensRefit(name, camera, lens, refit, fitted, dropped,
                     max_px=largest_difference(camera, refit),
                     rms_px=float(np.sqrt(np.mean(moved ** 2))))


def refuse_refit(refit: LensRefit, path: str | os.PathLike, max_refit_px: float) -> None:
    """Refuse a refit that moves pixels by more than ``max_refit_px``.

    Parameters
    ----------
    refit : LensRefit
    path : str or path-like
        The file that would have been written, for the message.
    max_refit_px : float

    Raises
    ------
    FormatError
        Always: the message names the camera, what the format lacks and the figure.
    """
    w, h = refit.camera.image_size
    lens = refit.lens
    into = f"its refit into {lens.name} ({refit.fitted_text()})"
    how = (f"its distortion does not invert over the whole {w}x{h} image, so no "
           f"{lens.name} refit reproduces it" if math.isinf(refit.max_px) else
           f"{into} moves pixels by up to {refit.max_px:.4f} px over the {w}x{h} image, more "
           f"than the {max_refit_px:g} px allowed")
    missing = ", ".join(n for n, _ in refit.dropped)
    raise FormatError(
        f"{path}: {lens.tool}'s {lens.name} model has no {missing}, and camera "
        f"'{refit.name}' ({refit.source_model}) has {refit.dropped_text()}; {how}; calibrate "
        f"it without those terms, export to {HELD_BY[refit.source_model]} (which keep them), "
        f"or allow a larger difference (courtside export --max-refit-px)")


def written_camera(camera: CameraModel, lens: FormatLens, *, name: str,
                   path: str | os.PathLike, max_refit_px: float
                   ) -> tuple[CameraModel, LensRefit | None]:
    """The camera as a format writes it: exactly where ``lens`` holds it, refit otherwise.

    Parameters
    ----------
    camera : CameraModel
    lens : FormatLens
        The format's model for this camera.
    name : str
        The camera's name, for the refit and messages.
    path : str or path-like
        The file being written, for messages.
    max_refit_px : float
        The largest difference a refit may introduce.

    Returns
    -------
    camera : CameraModel
        In ``lens.model``, with only ``lens.terms`` non-zero.
    refit : LensRefit or None
        The refit made, or None when the camera was written exactly.

    Raises
    ------
    FormatError
        The refit moves pixels by more than ``max_refit_px``.
    """
    if lens.holds(camera):
        return lens.exact(camera), None
    refit = refit_lens(camera, lens, name)
    if not refit.max_px <= max_refit_px:
        refuse_refit(refit, path, max_refit_px)
    return refit.camera, refit

