"""QP backends for `BoxQP`: persistent workspaces set up once per shape, or qpsolvers by name.

The controller's QP keeps its shape `(n, m)` (n controlled joints, m image rows) for
many frames and changes its values every frame, so the default backends keep one
workspace per shape and update it in place:

* `osqp` (`WarmOSQP`, the default): one OSQP workspace per shape, constraint matrix
  `[I; G]` (the bounds are its identity rows), `P` and `G` stored dense in CSC; each
  frame updates `Px` (all of it: the Hessian changes with the Jacobian), only the `G`
  entries of `Ax` (the identity is constant), `q`, `l`, `u`, and warm starts from the
  last solution. Iterations and time are bounded (`OSQP_MAX_ITER`, `OSQP_TIME_LIMIT_S`);
  no polishing (measured on the recorded Panda run, `eps` 1e-5: polishing takes the
  solve from 13.4 to 17.6 us p50 and the largest difference from DAQP's exact solution
  from 2.4e-4 to 5e-7 rad/s; the command is clipped to the joint box either way).
* `daqp` (`DenseDAQP`): DAQP's dense active-set solver, one `daqp.Model` per shape,
  warm started from the last working set (its `update` keeps it).
* `proxsuite` (`DenseProxQP`): proxsuite's dense ProxQP with native box constraints,
  one `proxqp.dense.QP` per shape, solved from no initial guess (see the class).
* any other name qpsolvers knows (`proxqp`, `qpsolvers-osqp`, `qpsolvers-daqp`, ...):
  `qpsolvers.solve_problem(qp.problem(), name)`, a new workspace every call.

A backend returns the minimiser, or None when it fails or finds none (never raises).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any, Protocol

import daqp
import numpy as np
import osqp
import qpsolvers
from proxsuite import proxqp
from scipy import sparse

from qpservo.control.box_qp import BoxQP
from qpservo.errors import SolverError

WARM_OSQP = "osqp"
"""The persistent OSQP workspace (the default)."""
DENSE_DAQP = "daqp"
DENSE_PROXQP = "proxsuite"
QPSOLVERS_PREFIX = "qpsolvers-"
"""`qpsolvers-osqp`: a backend through qpsolvers' per-call path (for comparison)."""
OSQP_MAX_ITER = 4000
OSQP_TIME_LIMIT_S = 0.1
"""Bounds on one OSQP solve. The iterations bound the work (it takes tens on ~7 variables;
4000 are ~1-2 ms here); the time limit is wall clock, a backstop set well above what a
preempted solve takes on a loaded machine (at 5 and 20 ms, load 8-13 on 2 cores cut solves
short and changed results)."""


class Backend(Protocol):
    def solve(self, qp: BoxQP) -> np.ndarray | None: ...


def available_solvers() -> list[str]:
    """Every solver name the controller accepts: the persistent backends, every installed
    qpsolvers backend by its own name, and each of those as `qpsolvers-<name>`."""
    through_qpsolvers = set(qpsolvers.available_solvers)
    return sorted({WARM_OSQP, DENSE_DAQP, DENSE_PROXQP} | through_qpsolvers
                  | {QPSOLVERS_PREFIX + name for name in through_qpsolvers})


class _PerShape:
    """Workspaces by QP shape `(n, m)`, each set up on the first QP of its shape."""

    def __init__(self) -> None:
        self._workspaces: dict[tuple[int, int], Any] = {}

    def solve(self, qp: BoxQP) -> np.ndarray | None:
        shape = qp.G.shape
        workspace = self._workspaces.get(shape)
        if workspace is None:
            workspace = self._workspaces[shape] = self._setup(qp)
        else:
            self._update(workspace, qp)
        return self._solve(workspace)

    def _setup(self, qp: BoxQP) -> Any:
        raise NotImplementedError

    def _update(self, workspace: Any, qp: BoxQP) -> None:
        raise NotImplementedError

    def _solve(self, workspace: Any) -> np.ndarray | None:
        raise NotImplementedError


class _OSQPWorkspace:
    """One OSQP workspace and where `P` and `G` sit in its CSC value arrays."""

    def __init__(self, qp: BoxQP, eps: float) -> None:
        (m, n) = qp.G.shape
        self.p_rows, self.p_cols = np.triu_indices(n)
        order = np.lexsort((self.p_rows, self.p_cols))  # CSC: column by column
        self.p_rows, self.p_cols = self.p_rows[order], self.p_cols[order]
        self.p_flat = self.p_rows * n + self.p_cols  # where P's CSC values sit in H, flattened
        P = sparse.csc_matrix((qp.H[self.p_rows, self.p_cols], (self.p_rows, self.p_cols)), shape=(n, n))
        # A = [I; G]: column j holds row j (the bound) and then rows n..n+m-1 (G[:, j])
        rows = np.concatenate([np.r_[j, n + np.arange(m)] for j in range(n)])
        indptr = np.arange(n + 1) * (m + 1)
        values = np.concatenate([np.r_[1.0, qp.G[:, j]] for j in range(n)])
        A = sparse.csc_matrix((values, rows, indptr), shape=(n + m, n))
        self.g_idx = np.flatnonzero(rows >= n)
        self.l = np.concatenate([qp.lb, np.full(m, -osqp.constant("OSQP_INFTY"))])
        self.u = np.concatenate([qp.ub, qp.h])
        self.n = n
        self.solver = osqp.OSQP()
        self.solver.setup(P, qp.g, A, self.l, self.u, eps_abs=eps, eps_rel=eps, polishing=False,
                          warm_starting=True, max_iter=OSQP_MAX_ITER, time_limit=OSQP_TIME_LIMIT_S,
                          verbose=False)
        # the extension object itself: the wrapper's update/solve add ~15 us of Python a frame
        self.ext = self.solver._solver

    def update(self, qp: BoxQP) -> None:
        n = self.n
        self.l[:n] = qp.lb
        self.u[:n] = qp.ub
        self.u[n:] = qp.h
        self.ext.update_data_vec(q=qp.g, l=self.l, u=self.u)
        Px = qp.H.take(self.p_flat)
        if len(self.g_idx):
            self.ext.update_data_mat(P_x=Px, P_i=None, A_x=qp.G.T.ravel(), A_i=self.g_idx)
        else:
            self.ext.update_data_mat(P_x=Px, P_i=None, A_x=None, A_i=None)

    def solve(self) -> np.ndarray | None:
        self.ext.solve()
        if self.ext.info.status_val != osqp.SolverStatus.OSQP_SOLVED:
            return None
        return np.array(self.ext.solution.x)


class WarmOSQP(_PerShape):
    """Persistent OSQP workspaces, one per QP shape, updated in place and warm started."""

    def __init__(self, eps: float) -> None:
        super().__init__()
        self.eps = eps

    def _setup(self, qp: BoxQP) -> _OSQPWorkspace:
        return _OSQPWorkspace(qp, self.eps)

    def _update(self, workspace: _OSQPWorkspace, qp: BoxQP) -> None:
        workspace.update(qp)

    def _solve(self, workspace: _OSQPWorkspace) -> np.ndarray | None:
        return workspace.solve()


class DenseDAQP(_PerShape):
    """DAQP dense, one model per QP shape; `update` keeps the last working set (warm start).
    DAQP takes the bounds as the first n entries of its bound vectors."""

    def __init__(self, eps: float) -> None:
        super().__init__()
        self.eps = eps

    @staticmethod
    def _bounds(qp: BoxQP) -> tuple[np.ndarray, np.ndarray]:
        return np.concatenate([qp.ub, qp.h]), np.concatenate([qp.lb, np.full(len(qp.h), -1e30)])

    def _setup(self, qp: BoxQP) -> daqp.Model:
        model = daqp.Model()
        upper, lower = self._bounds(qp)
        model.setup(qp.H, qp.g, qp.G, upper, lower)
        return model

    def _update(self, model: daqp.Model, qp: BoxQP) -> None:
        upper, lower = self._bounds(qp)
        model.update(H=qp.H, f=qp.g, A=qp.G if len(qp.h) else None, bupper=upper, blower=lower)  # no empty A

    def _solve(self, model: daqp.Model) -> np.ndarray | None:
        x, _, exitflag, _ = model.solve()
        return np.asarray(x) if exitflag > 0 else None


class DenseProxQP(_PerShape):
    """proxsuite's dense ProxQP with box constraints, one per QP shape (set up once, updated
    in place), solved from no initial guess. Measured on 120 sampled controller QPs against
    DAQP at eps 1e-5: warm started with the previous result, one solution was 0.83 rad/s off
    (cost 30 % above the optimum) and 9 feasible QPs were called infeasible; from no guess
    every QP solves, within 0.055 rad/s (cost within 1e-3 relative: its absolute tolerance
    is loose on these millirad steps). A first-order option, not the default."""

    def __init__(self, eps: float) -> None:
        super().__init__()
        self.eps = eps

    def _setup(self, qp: BoxQP) -> proxqp.dense.QP:
        m, n = qp.G.shape
        solver = proxqp.dense.QP(n, 0, m, box_constraints=True)
        solver.settings.eps_abs = self.eps
        solver.settings.eps_rel = 0.0
        # proxsuite's default infeasibility tolerance (1e-4) called a feasible controller QP
        # (two image rows, a 0.017 rad wide box) primal infeasible after 11 iterations
        solver.settings.eps_primal_inf = solver.settings.eps_dual_inf = 1e-9
        solver.settings.verbose = False
        solver.settings.initial_guess = proxqp.InitialGuess.NO_INITIAL_GUESS
        solver.init(qp.H, qp.g, None, None, qp.G, np.full(m, -1e20), qp.h, qp.lb, qp.ub)
        return solver

    def _update(self, solver: proxqp.dense.QP, qp: BoxQP) -> None:
        solver.update(qp.H, qp.g, None, None, qp.G, np.full(len(qp.h), -1e20), qp.h, qp.lb, qp.ub)

    def _solve(self, solver: proxqp.dense.QP) -> np.ndarray | None:
        solver.solve()
        if solver.results.info.status != proxqp.QPSolverOutput.PROXQP_SOLVED:
            return None
        return np.array(solver.results.x)


# Tolerance options per qpsolvers backend.
_OPTIONS: dict[str, Callable[[float], dict[str, object]]] = {
    "osqp": lambda eps: {"eps_abs": eps, "eps_rel": eps, "polish": True, "max_iter": 20000},
    "proxqp": lambda eps: {"eps_abs": eps, "eps_rel": 0.0},
}


class ThroughQPSolvers:
    """`qpsolvers.solve_problem` by backend name (a new workspace every call)."""

    def __init__(self, name: str, eps: float) -> None:
        self.name = name
        self.options = _OPTIONS.get(name, lambda eps: {})(eps)

    def solve(self, qp: BoxQP) -> np.ndarray | None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # dense->sparse conversions, inexact exits
            solution = qpsolvers.solve_problem(qp.problem(), solver=self.name, **self.options)
        return solution.x if solution.found else None


_PERSISTENT: dict[str, Callable[[float], Backend]] = {
    WARM_OSQP: WarmOSQP, DENSE_DAQP: DenseDAQP, DENSE_PROXQP: DenseProxQP,
}


class QPSolver:
    """Solve `BoxQP`s with the backend named `name` (see `available_solvers`)."""

    def __init__(self, name: str, eps: float) -> None:
        if name not in available_solvers():
            raise SolverError(f"unknown or uninstalled QP solver {name!r}: expected one of {available_solvers()}")
        self.name = name
        self.eps = eps
        persistent = _PERSISTENT.get(name)
        self._backend: Backend = (
            persistent(eps) if persistent is not None else ThroughQPSolvers(name.removeprefix(QPSOLVERS_PREFIX), eps)
        )

    def solve(self, qp: BoxQP) -> np.ndarray | None:
        """The minimiser, or None when the backend fails or finds none (never raises)."""
        try:
            x = self._backend.solve(qp)
        except Exception:  # a backend error is a failed solve, never a crash
            return None
        if x is None or not np.isfinite(x).all():
            return None
        return x
