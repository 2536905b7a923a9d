"""QP backends for the controller: qpsolvers by name, or a persistent, warm-started OSQP.

`qpsolvers.solve_problem(problem, "osqp")` builds a new OSQP workspace, converts the
dense matrices to sparse and factorises on every call (about a millisecond here).
The controller's problem keeps its shape from frame to frame, so `WarmOSQP` sets one
workspace up per shape with a FULL sparsity pattern (every entry stored, zeros
included) and afterwards only updates the values (`Px`, `Ax`, `q`, `l`, `u`) and warm
starts from the last solution: the same OSQP algorithm, set up once.

Both take the `qpsolvers.Problem` that `mink.build_ik` returns:
`min 1/2 x^T P x + q^T x  s.t.  G x <= h,  A x = b`.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
import osqp
import qpsolvers
from scipy import sparse

from qpservo.errors import SolverError

WARM_OSQP = "osqp"
"""Solver name of the persistent workspace (the default)."""
QPSOLVERS_PREFIX = "qpsolvers-"
"""`qpsolvers-osqp`: OSQP through qpsolvers' per-call path (for comparison)."""


def available_solvers() -> list[str]:
    """Every solver name the controller accepts: `osqp` (warm), `qpsolvers-osqp`, and
    every other installed qpsolvers backend by its own name."""
    return sorted(set(qpsolvers.available_solvers) | {WARM_OSQP, QPSOLVERS_PREFIX + "osqp"})


def _full_pattern(rows: int, cols: int, upper: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(row index, column index, indptr) of a CSC matrix storing every (upper) entry."""
    indices, indptr = [], [0]
    for j in range(cols):
        column_rows = np.arange(min(j + 1, rows) if upper else rows)
        indices.append(column_rows)
        indptr.append(indptr[-1] + len(column_rows))
    row_idx = np.concatenate(indices) if indices else np.zeros(0, int)
    col_idx = np.repeat(np.arange(cols), np.diff(indptr))
    return row_idx, col_idx, np.asarray(indptr)


class WarmOSQP:
    """Persistent OSQP workspaces, one per problem shape, updated in place."""

    def __init__(self, eps: float) -> None:
        self.eps = eps
        self._workspaces: dict[tuple[int, int], tuple[osqp.OSQP, tuple[np.ndarray, ...]]] = {}

    def solve(self, problem: qpsolvers.Problem) -> np.ndarray | None:
        P, q = np.asarray(problem.P, float), np.asarray(problem.q, float)
        blocks: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        if problem.G is not None and problem.h is not None:
            h = np.asarray(problem.h, float)
            blocks.append((np.asarray(problem.G, float), np.full(len(h), -np.inf), h))
        if problem.A is not None and problem.b is not None:
            b = np.asarray(problem.b, float)
            blocks.append((np.asarray(problem.A, float), b, b))
        n = P.shape[0]
        C = np.vstack([blk[0] for blk in blocks]) if blocks else np.zeros((0, n))
        lower = np.concatenate([blk[1] for blk in blocks]) if blocks else np.zeros(0)
        upper = np.concatenate([blk[2] for blk in blocks]) if blocks else np.zeros(0)
        shape = (n, C.shape[0])
        if shape not in self._workspaces:
            self._workspaces[shape] = self._setup(P, q, C, lower, upper)
        else:
            solver, (p_rows, p_cols, _, c_rows, c_cols, _) = self._workspaces[shape]
            solver.update(q=q, l=lower, u=upper, Px=P[p_rows, p_cols], Ax=C[c_rows, c_cols])
        solver = self._workspaces[shape][0]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = solver.solve()
        if result.info.status_val != osqp.SolverStatus.OSQP_SOLVED or result.x is None:
            return None
        return np.asarray(result.x)

    def _setup(self, P: np.ndarray, q: np.ndarray, C: np.ndarray, lower: np.ndarray,
               upper: np.ndarray) -> tuple[osqp.OSQP, tuple[np.ndarray, ...]]:
        n, m = P.shape[0], C.shape[0]
        p_rows, p_cols, p_ptr = _full_pattern(n, n, upper=True)
        c_rows, c_cols, c_ptr = _full_pattern(m, n, upper=False)
        P_csc = sparse.csc_matrix((P[p_rows, p_cols], p_rows, p_ptr), shape=(n, n))
        C_csc = sparse.csc_matrix((C[c_rows, c_cols], c_rows, c_ptr), shape=(m, n))
        solver = osqp.OSQP()
        solver.setup(P_csc, q, C_csc, lower, upper, eps_abs=self.eps, eps_rel=self.eps, polishing=True,
                     warm_starting=True, max_iter=20000, verbose=False)
        return solver, (p_rows, p_cols, p_ptr, c_rows, c_cols, c_ptr)


# Tolerance options per qpsolvers backend.
_OPTIONS: dict[str, Callable[[float], dict[str, object]]] = {
    "osqp": lambda eps: {"eps_abs": eps, "eps_rel": eps, "polish": True, "max_iter": 20000},
    "proxqp": lambda eps: {"eps_abs": eps, "eps_rel": 0.0},
}


class QPSolver:
    """Solve `qpsolvers.Problem`s with the backend named `name` (see `available_solvers`)."""

    def __init__(self, name: str, eps: float) -> None:
        if name not in available_solvers():
            raise SolverError(f"unknown or uninstalled QP solver {name!r}: expected one of {available_solvers()}")
        self.name = name
        self.eps = eps
        self._warm = WarmOSQP(eps) if name == WARM_OSQP else None
        self._backend = name.removeprefix(QPSOLVERS_PREFIX)

    def solve(self, problem: qpsolvers.Problem) -> np.ndarray | None:
        """The minimiser, or None when the backend fails or finds none (never raises)."""
        try:
            if self._warm is not None:
                x = self._warm.solve(problem)
            else:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # dense->sparse conversions, inexact exits
                    options = _OPTIONS.get(self._backend, lambda eps: {})(self.eps)
                    solution = qpsolvers.solve_problem(problem, solver=self._backend, **options)
                x = solution.x if solution.found else None
        except Exception:  # a backend error is a failed solve, never a crash
            return None
        if x is None or not np.all(np.isfinite(x)):
            return None
        return np.asarray(x)
