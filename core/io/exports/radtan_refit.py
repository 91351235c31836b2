"""A camera with k3 as Kalibr's ``radtan`` model (k1, k2, p1, p2), refit over its image.

``radtan`` is OpenCV's Brown-Conrady model without k3. Dropping k3 alone would move the
image's corners by the whole of its term; instead k1, k2, p1 and p2 are fitted again, fx,
fy, cx, cy and skew kept:

1. a grid of pixels covers the whole image, its edges and corners included
   (:data:`GRID_POINTS` along the longer side);
2. each is undistorted with the camera's full model, giving the normalized ray it sees;
3. the 4-term model's coefficients are the linear least-squares solution (the model is
   linear in them) that makes it project those rays where the full model does;
4. the figure reported is the largest distance, over the grid, between where the two models
   put the same ray: the pixel difference the refit introduces.

For the lenses courtside calibrates the largest difference sits at the image's corners,
which the grid holds; the difference varies slowly over the image, so between grid points
(a few pixels apart) it stays within a hair of the figure.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...geometry.camera import CameraModel, distort, distort_jacobians

GRID_POINTS = 129  # grid points along the image's longer side
DEFAULT_MAX_REFIT_PX = 0.05  # the largest difference an export accepts unless told otherwise


@dataclass(frozen=True)
class RadtanRefit:
    """A camera's 4-term stand-in and what it costs.

    Attributes
    ----------
    name : str
        The camera's name.
    k3 : float
        The term the 4-term model has no room for.
    camera : CameraModel
        The refit camera: same fx, fy, cx, cy and skew, ``dist = [k1, k2, p1, p2, 0]``.
    max_px : float
        Largest pixel distance between the two models' projections of one ray, over the
        image (infinite when the full model does not invert over the whole image).
    rms_px : float
        Root mean square of that distance over the grid.
    """

    name: str
    k3: float
    camera: CameraModel
    max_px: float
    rms_px: float

    def summary(self) -> str:
        """One line: the camera, its k3 and the difference the refit introduces."""
        w, h = self.camera.image_size
        return (f"camera '{self.name}': k3 = {self.k3:.6g} refit into radtan (k1, k2, p1, p2); "
                f"it moves pixels by up to {self.max_px:.4f} px (RMS {self.rms_px:.4f} px) "
                f"over the {w}x{h} image")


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


def refit_radtan(camera: CameraModel, name: str = "camera") -> RadtanRefit:
    """Fit k1, k2, p1, p2 so that the 4-term model images rays where ``camera`` does.

    Parameters
    ----------
    camera : CameraModel
        Any 5-term camera; with k3 = 0 the refit gives back its own coefficients.
    name : str
        The camera's name, kept in the result for messages.

    Returns
    -------
    RadtanRefit
    """
    uv = image_grid(camera.image_size)
    xn = camera.undistort_normalized(uv)
    seen = np.all(np.isfinite(xn), axis=1)
    xn = xn[seen]
    target = camera.normalized_to_pixels(distort(xn, camera.dist))
    # Pixels are linear in the 4 coefficients: uv = K (xn + D(xn) k), D the (2, 4) blocks.
    _, _, d_dist = distort_jacobians(xn, np.zeros(5))
    linear = np.array([[camera.fx, camera.skew], [0.0, camera.fy]])
    A = np.einsum("ij,njk->nik", linear, d_dist[:, :, :4]).reshape(-1, 4)
    b = (target - camera.normalized_to_pixels(xn)).reshape(-1)
    coeffs = np.linalg.lstsq(A, b, rcond=None)[0] if len(xn) else np.zeros(4)
    if not np.all(np.isfinite(coeffs)):
        coeffs = np.asarray(camera.dist[:4], dtype=float)
    refit = camera.with_dist(np.append(coeffs, 0.0))
    moved = np.linalg.norm(refit.normalized_to_pixels(distort(xn, refit.dist)) - target, axis=1)
    finite = bool(seen.all() and np.all(np.isfinite(moved)))
    return RadtanRefit(name=name, k3=float(camera.dist[4]), camera=refit,
                       max_px=float(moved.max()) if finite else float("inf"),
                       rms_px=float(np.sqrt(np.mean(moved ** 2))) if finite else float("inf"))
