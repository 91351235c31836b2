"""Levenberg-Marquardt refinement of intrinsics, distortion, board bow and poses together.

The residual is the reprojection error of every used corner. The Jacobian is analytic and
block-sparse (each corner depends on the global terms, the intrinsics and the board's bow
(:mod:`.board_warp`), and on its own view's six pose terms),
so the normal equations are assembled from a sparse matrix and solved densely: a problem of
50 views has ~310 unknowns. Uncertainties follow the MATLAB calibration toolbox that the
seed paper used: ``3 * sqrt(diag((J^T J)^-1)) * sigma``, with ``sigma`` the standard
deviation of the residual.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import CalibrationError
from ..geometry.camera import CameraModel, intrinsics_jacobian, perspective_jacobian
from ..geometry.distortion import DEFAULT_MODEL, MODEL_TERMS, distort_jacobians
from ..geometry.rotations import rotation_and_jacobian, rvec_from_rotation
from ..progress import Cancelled
from . import lm
from .board_warp import CENTRE_BOW, RICH_WARP_NAMES, BoardWarp

PINHOLE_NAMES = ("fx", "fy", "cx", "cy", "skew")
FULL_MODEL = MODEL_TERMS[DEFAULT_MODEL]
INTRINSIC_NAMES = (*PINHOLE_NAMES, *FULL_MODEL)
GLOBAL_NAMES = (*INTRINSIC_NAMES, *RICH_WARP_NAMES)


def intrinsic_names(model: str = DEFAULT_MODEL) -> tuple[str, ...]:
    """The intrinsics of a camera with lens ``model``: ``fx, fy, cx, cy, skew`` and the
    distortion's terms."""
    return (*PINHOLE_NAMES, *MODEL_TERMS[model])


def global_names(model: str = DEFAULT_MODEL) -> tuple[str, ...]:
    """Every global term of a refinement: the intrinsics, then the board's shape."""
    return (*intrinsic_names(model), *RICH_WARP_NAMES)


@dataclass(frozen=True)
class LMFit:
    """The optimum of one refinement.

    Attributes
    ----------
    camera : CameraModel
    R_cam_board, t_cam_board : tuple of ndarray
        Pose of each view, shape (3, 3) and (3,).
    residuals : tuple of ndarray
        Per view, ``observed - projected``, shape (N_i, 2); NaN where the corner is masked.
    free : tuple of str
        The estimated global names (intrinsics, then ``warp_x, warp_y`` when the bow was
        estimated), in the order of ``covariance``'s first block.
    normal_matrix : ndarray, shape (P, P)
        ``J^T J`` over all free parameters (global terms first, then 6 per view); its inverse,
        :attr:`covariance`, is computed when first asked for.
    sigma : float
        Standard deviation of the residual (x and y together).
    iterations : int
    """

    camera: CameraModel
    R_cam_board: tuple[np.ndarray, ...]
    t_cam_board: tuple[np.ndarray, ...]
    residuals: tuple[np.ndarray, ...]
    free: tuple[str, ...]
    normal_matrix: np.ndarray
    sigma: float
    iterations: int
    warp: BoardWarp | None = None

    @functools.cached_property
    def covariance(self) -> np.ndarray:
        """``(J^T J)^-1``, shape (P, P), unscaled."""
        return lm.covariance(self.normal_matrix)

    @property
    def all_residuals(self) -> np.ndarray:
        r = np.concatenate(self.residuals)
        return r[np.all(np.isfinite(r), axis=1)]

    @property
    def rms_px(self) -> float:
        r = self.all_residuals
        return float(np.sqrt(np.mean(np.sum(r * r, axis=1)))) if len(r) else float("nan")

    @property
    def warp_sigma3_m(self) -> np.ndarray:
        """Three-sigma uncertainty of the centre's bow along x and y
        (:attr:`BoardWarp.warp_m`), metres; 0 when the board was held flat."""
        idx = [self.free.index(n) for n in RICH_WARP_NAMES if n in self.free]
        if not idx:
            return np.zeros(2)
        A = CENTRE_BOW[:, [RICH_WARP_NAMES.index(self.free[i]) for i in idx]]
        C = self.covariance[np.ix_(idx, idx)]
        return 3.0 * np.sqrt(np.maximum(np.diag(A @ C @ A.T), 0.0)) * self.sigma

    def sigma3(self, name: str) -> float:
        """Three-sigma uncertainty of one global term (0 when it was held fixed)."""
        if name not in self.free:
            return 0.0
        i = self.free.index(name)
        return float(3.0 * np.sqrt(max(self.covariance[i, i], 0.0)) * self.sigma)

    def pose_covariance(self, view: int) -> np.ndarray:
        """Covariance, shape (6, 6), of ``[rvec, t]`` of one view (scaled by sigma^2)."""
        o = len(self.free) + 6 * view
        return self.covariance[o : o + 6, o : o + 6] * self.sigma**2


def _pack_intrinsics(cam: CameraModel) -> np.ndarray:
    return np.array([cam.fx, cam.fy, cam.cx, cam.cy, cam.skew, *cam.dist])


def _camera_from(vec: np.ndarray, like: CameraModel) -> CameraModel:
    return CameraModel(vec[0], vec[1], vec[2], vec[3], vec[4], vec[5:], like.image_size,
                       like.model)


class _Problem:
    """Corners of all views stacked, with the bookkeeping for the Jacobian's sparsity."""

    def __init__(self, object_points, image_points, masks, free_idx: np.ndarray,
                 warp: BoardWarp, model: str):
        self.model = model
        self.n_cam = len(intrinsic_names(model))
        self.n_views = len(object_points)
        keep = [np.asarray(m, bool) for m in masks]
        self.keep = keep
        self.X = np.concatenate([np.asarray(o, float)[k] for o, k in zip(object_points, keep,
                                                                          strict=True)])
        self.uv = np.concatenate([np.asarray(p, float)[k] for p, k in zip(image_points, keep,
                                                                           strict=True)])
        self.view = np.concatenate([np.full(int(k.sum()), i) for i, k in enumerate(keep)])
        self.warp_basis = warp.basis(self.X[:, :2])  # (m, 5): dz / d coefficients
        self.free_idx = free_idx
        self.n_intr = len(free_idx)
        m = len(self.X)
        self.n_params = self.n_intr + 6 * self.n_views
        # Each view's residual rows are contiguous: two per kept corner.
        counts = np.array([int(k.sum()) for k in keep])
        ends = 2 * np.cumsum(counts)
        self.row_ranges = list(zip(ends - 2 * counts, ends, strict=True))
        assert m == int(counts.sum())

    def evaluate(self, glob: np.ndarray, rvecs: np.ndarray, tvecs: np.ndarray,
                 want_jac: bool = True):
        Rs, dRs = zip(*(rotation_and_jacobian(r) for r in rvecs), strict=True)
        Rs, dRs = np.asarray(Rs), np.asarray(dRs)
        v = self.view
        nc = self.n_cam
        intr = glob[:nc]
        X = self.X.copy()
        X[:, 2] += self.warp_basis @ glob[nc:]
        Xc = np.einsum("mkj,mj->mk", Rs[v], X) + tvecs[v]
        Z = Xc[:, 2]
        if np.any(Z <= 1e-9):
            return None, None
        xn = Xc[:, :2] / Z[:, None]
        fx, fy, cx, cy, s = intr[:5]
        xd, d_xn, d_dist = distort_jacobians(xn, intr[5:], self.model)
        proj = np.stack([fx * xd[:, 0] + s * xd[:, 1] + cx, fy * xd[:, 1] + cy], axis=1)
        res = (proj - self.uv).ravel()
        if not want_jac:
            return res, None
        m = len(Z)
        A = np.zeros((m, 2, 2))
        A[:, 0, 0], A[:, 0, 1], A[:, 1, 1] = fx, s, fy
        d_xc = perspective_jacobian(Xc)
        d_uv_xc = A @ d_xn @ d_xc  # (m, 2, 3)
        d_xc_r = np.einsum("mikj,mj->mki", dRs[v], X)  # (m, 3, 3): d Xc_k / d r_i
        d_uv_r = d_uv_xc @ d_xc_r
        d_intr = intrinsics_jacobian(xd, d_dist, A)
        # The bow moves a corner along the board's z, R[:, 2] in the camera frame.
        d_uv_z = np.einsum("mij,mj->mi", d_uv_xc, Rs[v][:, :, 2])  # (m, 2)
        d_glob = np.concatenate([d_intr, d_uv_z[:, :, None] * self.warp_basis[:, None, :]],
                                axis=2)
        blocks = np.concatenate([d_glob[:, :, self.free_idx], d_uv_r, d_uv_xc], axis=2)
        return res, self._normal_equations(blocks.reshape(2 * m, -1), res)

    def _normal_equations(self, J: np.ndarray, res: np.ndarray) -> lm.NormalEquations:
        """``J^T J`` and ``J^T r`` from the dense rows ``[intrinsics | own pose]``, summing
        each view's contiguous rows (the Jacobian's block-arrow structure)."""
        ni = self.n_intr
        Ji, Jp = J[:, :ni], J[:, ni:]
        A = np.zeros((self.n_params, self.n_params))
        g = np.zeros(self.n_params)
        A[:ni, :ni] = Ji.T @ Ji
        g[:ni] = Ji.T @ res
        cross = np.einsum("ri,rj->rij", Ji, Jp)
        own = np.einsum("ri,rj->rij", Jp, Jp)
        gp = Jp * res[:, None]
        for v, (a, b) in enumerate(self.row_ranges):
            o = ni + 6 * v
            if b > a:
                W = cross[a:b].sum(axis=0)
                A[:ni, o : o + 6] = W
                A[o : o + 6, :ni] = W.T
                A[o : o + 6, o : o + 6] = own[a:b].sum(axis=0)
                g[o : o + 6] = gp[a:b].sum(axis=0)
        return lm.NormalEquations(A, g)


def bundle_adjust(
    camera: CameraModel,
    R_cam_board: Sequence[np.ndarray],
    t_cam_board: Sequence[np.ndarray],
    object_points: Sequence[np.ndarray],
    image_points: Sequence[np.ndarray],
    *,
    free: Sequence[str] | None = None,
    masks: Sequence[np.ndarray] | None = None,
    warp: BoardWarp | None = None,
    max_iterations: int = 100,
    tolerance: float = 1e-10,
    cancelled: Cancelled | None = None,
) -> LMFit:
    """Minimize the reprojection error over the free global terms and all view poses.

    Parameters
    ----------
    camera : CameraModel
        Starting intrinsics; terms not in ``free`` keep their values.
    R_cam_board, t_cam_board : sequence of ndarray, shape (3, 3) and (3,)
        Starting pose of each view.
    object_points : sequence of ndarray, shape (N_i, 3)
        Board coordinates of the corners of each view.
    image_points : sequence of ndarray, shape (N_i, 2)
        Observed pixels.
    free : sequence of str
        Terms to estimate, from :func:`global_names` of the camera's lens model: intrinsics
        and the board's shape
        (``warp_x, warp_y`` for the parabola, and ``warp_x4, warp_y4, warp_xy`` for the
        richer shape). An empty sequence fits poses only; by default fx, fy, cx, cy and
        every distortion term of the camera's model.
    masks : sequence of ndarray of bool, shape (N_i,), optional
        Corners to use (others are left out, e.g. outliers).
    warp : BoardWarp, optional
        The board's bow to start from (or to hold, when its terms are not free); flat over
        the corners' extent by default. ``object_points`` are the flat nominal corners.

    Returns
    -------
    LMFit
    """
    names = global_names(camera.model)
    if free is None:
        free = ("fx", "fy", "cx", "cy", *MODEL_TERMS[camera.model])
    unknown = set(free) - set(names)
    if unknown:
        raise ValueError(f"unknown parameter names {sorted(unknown)} for the {camera.model} "
                         "lens model")
    free_idx = np.array([names.index(n) for n in names if n in free], int)
    free_names = tuple(names[i] for i in free_idx)
    if masks is None:
        masks = [np.ones(len(p), bool) for p in image_points]
    if warp is None:
        warp = BoardWarp.flat(np.concatenate([np.asarray(o, float) for o in object_points]))
    prob = _Problem(object_points, image_points, masks, free_idx, warp, camera.model)
    if 2 * len(prob.X) <= prob.n_params:
        raise CalibrationError(
            f"{len(prob.X)} corners cannot determine {prob.n_params} unknowns; add views")
    intr = np.concatenate([_pack_intrinsics(camera), warp.coefficients])
    rvecs = np.array([rvec_from_rotation(R) for R in R_cam_board])
    tvecs = np.array([np.asarray(t, float).reshape(3) for t in t_cam_board])

    def unpack(x):
        i2 = intr.copy()
        i2[free_idx] = x[: prob.n_intr]
        p = x[prob.n_intr :].reshape(-1, 6)
        return i2, p[:, :3], p[:, 3:]

    x0 = np.concatenate([intr[free_idx], np.column_stack([rvecs, tvecs]).ravel()])
    sol = lm.solve(lambda x, want: prob.evaluate(*unpack(x), want_jac=want), x0,
                   max_iterations=max_iterations, tolerance=tolerance, cancelled=cancelled)
    if sol is None:
        raise CalibrationError("a board lies behind the camera in the starting solution")
    x, res, it = sol.x, sol.residuals, sol.iterations
    intr_f, rv, tv = unpack(x)
    cam = _camera_from(intr_f[: prob.n_cam], camera)
    warp_f = warp.with_warp(intr_f[prob.n_cam :])
    if not (cam.fx > 0 and cam.fy > 0):
        raise CalibrationError("the refinement diverged; check the board size and the views")
    r = res.reshape(-1, 2)
    sigma = float(np.std(r.ravel(), ddof=0))
    # Scatter the residuals back per view (observed - projected), NaN for masked corners.
    out_res = []
    offset = 0
    for k in prob.keep:
        full = np.full((len(k), 2), np.nan)
        n = int(k.sum())
        full[k] = -r[offset : offset + n]
        offset += n
        out_res.append(full)
    Rs = tuple(rotation_and_jacobian(v)[0] for v in rv)
    return LMFit(cam, Rs, tuple(t.copy() for t in tv), tuple(out_res), free_names,
                 sol.normal_matrix, sigma, it, warp_f)
