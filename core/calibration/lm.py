"""A Levenberg-Marquardt solver for the block-sparse problems of calibration.

``scipy.optimize.least_squares`` either forms dense QR factorizations (``"lm"``: slow for
hundreds of pose unknowns) or solves sparse steps iteratively (``"trf"`` with ``lsmr``:
inexact, so it converges slowly to the 1e-10 tolerances calibration needs). Calibration
problems are small enough to solve the damped normal equations exactly: ``J`` is kept
sparse, ``J^T J`` (a few hundred unknowns) is factorized densely by Cholesky. Damping is
Marquardt's, scaled by ``diag(J^T J)``.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse
from threadpoolctl import threadpool_limits

from ..progress import Cancelled, check

Evaluate = Callable[[np.ndarray, bool], tuple[np.ndarray | None, object]]


@dataclass(frozen=True)
class NormalEquations:
    """``J^T J`` and ``J^T r``, for problems that assemble them faster than a sparse ``J``."""

    A: np.ndarray
    g: np.ndarray


@dataclass(frozen=True)
class LMSolution:
    x: np.ndarray
    residuals: np.ndarray
    normal_matrix: np.ndarray  # J^T J at the solution, dense
    iterations: int
    cost: float


def solve(evaluate: Evaluate, x0: np.ndarray, *, max_iterations: int = 100,
          tolerance: float = 1e-10, cancelled: Cancelled | None = None) -> LMSolution | None:
    """Minimize ``|r(x)|^2``.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(x, want_jac)`` returns ``(r, J)``: residuals, shape (M,), and the Jacobian
        (sparse or dense, shape (M, P), or its :class:`NormalEquations`) when ``want_jac``;
        ``(None, None)`` where ``x`` is infeasible (a point behind a camera).
    x0 : ndarray, shape (P,)

    Returns
    -------
    LMSolution, or None when ``x0`` itself is infeasible.
    """
    # The systems are a few hundred unknowns: one BLAS thread is fastest, and spares the
    # machine the oversubscription of BLAS threads spinning against other work.
    # Ill-conditioned steps are expected on the way (damping handles them, and callers judge
    # the solution's uncertainty), so LAPACK's warning about them is not the user's concern.
    with threadpool_limits(limits=1, user_api="blas"), warnings.catch_warnings():
        warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
        return _solve(evaluate, x0, max_iterations, tolerance, cancelled)


def _solve(evaluate, x0, max_iterations, tolerance, cancelled) -> LMSolution | None:
    x = np.asarray(x0, float).copy()
    res, J = evaluate(x, True)
    if res is None:
        return None
    cost = float(res @ res)
    mu = 1e-3
    it = 0
    for it in range(1, max_iterations + 1):
        check(cancelled)
        A, g = _normal(J, res)
        diag = np.maximum(np.diag(A), 1e-12)
        improved = False
        for _ in range(8):
            try:
                step = scipy.linalg.solve(A + mu * np.diag(diag), -g, assume_a="pos")
            except (np.linalg.LinAlgError, ValueError):
                mu *= 10.0
                continue
            x_new = x + step
            r_new, _ = evaluate(x_new, False)
            if r_new is not None and np.all(np.isfinite(r_new)):
                c_new = float(r_new @ r_new)
                if c_new < cost:
                    improved = True
                    break
            mu *= 10.0
        if not improved:
            break
        rel = (cost - c_new) / max(cost, 1e-300)
        small_step = np.linalg.norm(step) <= 1e-12 * (np.linalg.norm(x) + 1e-12)
        x, cost = x_new, c_new
        res, J = evaluate(x, True)
        mu = max(mu / 10.0, 1e-12)
        if rel < tolerance or small_step or (it > 3 and rel < 1e-7 and mu < 1e-2):
            break
    return LMSolution(x, res, _normal(J, res)[0], it, cost)


def _normal(J, res: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(J^T J, J^T r)`` from a Jacobian (sparse or dense) or :class:`NormalEquations`."""
    if isinstance(J, NormalEquations):
        return J.A, J.g
    A = J.T @ J
    return (A.toarray() if scipy.sparse.issparse(A) else np.asarray(A)), J.T @ res


def covariance(normal_matrix: np.ndarray) -> np.ndarray:
    """``(J^T J)^-1``, by pseudo-inverse where singular."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
            return scipy.linalg.inv(normal_matrix)
    except (np.linalg.LinAlgError, ValueError):
        return np.linalg.pinv(normal_matrix)


def grouped_jacobian(
    fun: Callable[[np.ndarray], np.ndarray], x: np.ndarray, r0: np.ndarray,
    groups: list[np.ndarray], rows_of: list[np.ndarray],
) -> scipy.sparse.csr_matrix:
    """Forward-difference Jacobian that perturbs several independent columns at once.

    Parameters
    ----------
    groups : list of ndarray of int
        Column sets perturbed together; no two columns of a group share a residual row.
    rows_of : list of ndarray of int
        For every column, the residual rows it affects.
    """
    rows, cols, vals = [], [], []
    for grp in groups:
        h = 1e-7 * np.maximum(1.0, np.abs(x[grp]))
        xp = x.copy()
        xp[grp] += h
        d = (fun(xp) - r0)
        for c, hc in zip(grp, h, strict=True):
            rr = rows_of[c]
            rows.append(rr)
            cols.append(np.full(len(rr), c))
            vals.append(d[rr] / hc)
    return scipy.sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows),
                                    np.concatenate(cols))), shape=(len(r0), len(x)))
