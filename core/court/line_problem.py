"""The least-squares problem of :mod:`courtside.core.court.line_fit`: its parameters, its
residuals in pixels and their analytic Jacobian.

Parameters, in order: a small rotation ``r`` (3, radians) applied on the left of the
reference rotation, ``R_cam_court = exp([r]x) @ R_ref``; the translation ``t_cam_court``
(3, metres); the width of every fitted line (L, metres); and the intrinsics being refined
(D, none by default: indices into :data:`INTRINSICS`, such as the principal point or ``k1,
k2``).

The residual of a measured edge point ``p`` is its distance to the projected model edge
along the edge's image normal ``n``, ``n . (project(X) - p)``, with ``X`` the model point
the measurement was searched from. ``n`` is held fixed during one solve (it is the normal at
the start of the stage), so the residual is the point-to-line distance to first order and
its Jacobian is exact: ``n^T A (d xd / d xn) (d xn / d X_cam) (d X_cam / d params)``.
Priors add one residual per width, ``(w - w_prior) / sigma``, and per refined intrinsic.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry.camera import CameraModel, perspective_jacobian
from ..geometry.rotations import rotation_from_rvec
from .line_edges import EdgeSamples, LineGeometry, ground_points

_EPS_M = 0.01
#: The intrinsics a fit may refine, by index, of the 5-term lens model (other lens models
#: have their own distortion terms after ``fx, fy, cx, cy``: :func:`intrinsic_terms`).
INTRINSICS = ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3")


def intrinsic_terms(camera: CameraModel) -> tuple[str, ...]:
    """The names of :meth:`CameraModel.intrinsics_vector`'s entries."""
    return ("fx", "fy", "cx", "cy", *camera.dist_names)


@dataclass(frozen=True)
class Observations:
    """Measured points with the model samples they belong to.

    Attributes
    ----------
    samples : EdgeSamples
    uv : ndarray, shape (M, 2)
        Measured points, distorted pixels.
    normal : ndarray, shape (M, 2)
        Unit image normals the distances are measured along.
    weight : ndarray, shape (M,)
        Each residual is multiplied by it (1 / sigma).
    """

    samples: EdgeSamples
    uv: np.ndarray
    normal: np.ndarray
    weight: np.ndarray


class LineProblem:
    """The parameter vector and the residuals of a line fit.

    Parameters
    ----------
    camera : CameraModel
    R_ref : ndarray, shape (3, 3)
        The rotation the small rotation ``r`` is applied to.
    geometry : tuple of LineGeometry
    width_prior : ndarray, shape (L, 2)
        (mean, std) of each line's width, metres.
    camera_terms : tuple of int
        Indices into :func:`intrinsic_terms` of the intrinsics refined.
    camera_sigma : ndarray, shape (D,), optional
        Std of the prior on each refined term, around the camera's value.
    """

    def __init__(self, camera: CameraModel, R_ref: np.ndarray,
                 geometry: tuple[LineGeometry, ...], width_prior: np.ndarray,
                 camera_terms: tuple[int, ...] = (), camera_sigma: np.ndarray | None = None
                 ) -> None:
        self.camera = camera
        self.R_ref = np.asarray(R_ref, float)
        self.geometry = geometry
        self.prior = np.asarray(width_prior, float)
        self.camera_terms = tuple(camera_terms)
        self.camera0 = camera.intrinsics_vector()[list(self.camera_terms)]
        self.camera_sigma = None if camera_sigma is None else np.asarray(camera_sigma, float)
        self.L = len(geometry)
        self._axis_x = np.array([g.axis == "x" for g in geometry])
        self._inward = np.array([g.inward for g in geometry])
        self._centre_off = np.array([g.centre_offset for g in geometry])

    @property
    def size(self) -> int:
        return 6 + self.L + len(self.camera_terms)

    def start(self, t_cam_court: np.ndarray, widths: np.ndarray | None = None) -> np.ndarray:
        """A parameter vector at ``R_ref``, ``t_cam_court``, the given (or prior) widths."""
        w = self.prior[:, 0] if widths is None else np.asarray(widths, float)
        return np.concatenate([np.zeros(3), np.asarray(t_cam_court, float).reshape(3), w,
                               self.camera0])

    def rebased(self, p: np.ndarray) -> tuple[LineProblem, np.ndarray]:
        """The same problem with its reference rotation moved to ``p``'s, and ``p`` there."""
        _, R, _, _ = self.unpack(p)
        q = p.copy()
        q[:3] = 0.0
        out = LineProblem(self.camera, R, self.geometry, self.prior, self.camera_terms,
                          self.camera_sigma)
        return out, q

    def unpack(self, p: np.ndarray) -> tuple[CameraModel, np.ndarray, np.ndarray, np.ndarray]:
        """``(camera, R_cam_court, t_cam_court, widths)`` of a parameter vector."""
        R = rotation_from_rvec(p[:3]) @ self.R_ref
        cam = self.camera
        if self.camera_terms:
            v = cam.intrinsics_vector()
            v[list(self.camera_terms)] = p[6 + self.L:]
            cam = cam.with_intrinsics(v)
        return cam, R, p[3:6], p[6:6 + self.L]

    def _across_unit(self, samples: EdgeSamples) -> np.ndarray:
        """Ground unit vectors pointing into each sample's line, shape (M, 3)."""
        ax = self._axis_x[samples.line]
        inward = self._inward[samples.line]
        e = np.zeros((len(samples), 3))
        e[:, 0] = np.where(ax, inward, 0.0)
        e[:, 1] = np.where(ax, 0.0, inward)
        return e

    def predict(self, p: np.ndarray, samples: EdgeSamples
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Projected samples, their normals into the paint, and the line's width along them.

        Returns
        -------
        uv : ndarray, shape (M, 2)
        normal : ndarray, shape (M, 2)
            Unit normals pointing from the court into the paint (across the line for a
            centre sample).
        width_px : ndarray, shape (M,)
        """
        cam, R, t, widths = self.unpack(p)
        X = ground_points(samples, self.geometry, widths)
        across = self._across_unit(samples)
        into = np.where(samples.offset < self._centre_off[samples.line] - 1e-9, 1.0, -1.0)
        into = np.where(samples.kind == 1, 1.0, into)
        along = np.zeros_like(X)
        ax = self._axis_x[samples.line]
        along[:, 0] = np.where(ax, 0.0, _EPS_M)
        along[:, 1] = np.where(ax, _EPS_M, 0.0)
        uv = cam.project(X, R, t)
        tangent = cam.project(X + along, R, t) - uv
        normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
        normal /= np.linalg.norm(normal, axis=1, keepdims=True) + 1e-12
        w = widths[samples.line]
        cross = cam.project(X + across * (into * w)[:, None], R, t) - uv
        normal *= np.where(np.sum(normal * cross, axis=1) < 0, -1.0, 1.0)[:, None]
        return uv, normal, np.linalg.norm(cross, axis=1)

    def _prior_residuals(self, p: np.ndarray) -> list[np.ndarray]:
        parts = [(p[6:6 + self.L] - self.prior[:, 0]) / self.prior[:, 1]]
        if self.camera_terms:
            parts.append((p[6 + self.L:] - self.camera0) / self.camera_sigma)
        return parts

    def residuals(self, p: np.ndarray, obs: Observations) -> np.ndarray:
        """Weighted distances along the normals, then the priors, shape (M + L + D,)."""
        cam, R, t, widths = self.unpack(p)
        X = ground_points(obs.samples, self.geometry, widths)
        uv = cam.project(X, R, t)
        r = np.sum((uv - obs.uv) * obs.normal, axis=1) * obs.weight
        return np.concatenate([r, *self._prior_residuals(p)])

    def jacobian(self, p: np.ndarray, obs: Observations) -> np.ndarray:
        """The analytic Jacobian of :meth:`residuals`, shape (M + L + D, size)."""
        cam, R, t, widths = self.unpack(p)
        s = obs.samples
        X = ground_points(s, self.geometry, widths)
        Xc = X @ R.T + t
        xn = Xc[:, :2] / Xc[:, 2:3]
        xd, d_xn, d_dist = cam.distort_jacobians(xn)
        A = np.array([[cam.fx, cam.skew], [0.0, cam.fy]])
        nA = obs.normal @ A                                           # (M, 2)
        g = np.einsum("mi,mij->mj", nA, d_xn)                         # n^T A dxd/dxn
        dXc = np.einsum("mi,mij->mj", g, perspective_jacobian(Xc))    # (M, 3)
        RX = Xc - t
        # d Xc / d r = -[R X]x (a rotation applied on the left, at r = 0)
        d_r = np.cross(RX, dXc)
        M = len(s)
        J = np.zeros((M + self.L + len(self.camera_terms), self.size))
        J[:M, :3] = d_r
        J[:M, 3:6] = dXc
        off = s.offset[:, None] * self._across_unit(s)                 # dX / dw, (M, 3)
        J[np.arange(M), 6 + s.line] = np.sum(dXc * (off @ R.T), axis=1)
        d_camera = {0: obs.normal[:, 0] * xd[:, 0], 1: obs.normal[:, 1] * xd[:, 1],
                    2: obs.normal[:, 0], 3: obs.normal[:, 1]}
        for j, term in enumerate(self.camera_terms):
            J[:M, 6 + self.L + j] = d_camera[term] if term < 4 else \
                np.einsum("mi,mi->m", nA, d_dist[:, :, term - 4])
        J[:M] *= obs.weight[:, None]
        J[M + np.arange(self.L), 6 + np.arange(self.L)] = 1.0 / self.prior[:, 1]
        for j in range(len(self.camera_terms)):
            J[M + self.L + j, 6 + self.L + j] = 1.0 / self.camera_sigma[j]
        return J
