"""`BoxQP`: the controller's QP in the form every backend takes.

    min_x  1/2 x^T H x + g^T x    s.t.   lb <= x <= ub,   G x <= h

`x` is the step `dq = v dt` of the controlled joints only (joints the controller does not
command are not variables, so no equality rows hold them still); `lb, ub` is ONE bound
vector, the joint box the controller also clips to; `G x <= h` are the image rows that can
become active within the box. `problem()` is the same QP as a `qpsolvers.Problem`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import qpsolvers


@dataclass(frozen=True)
class BoxQP:
    """One frame's QP: Hessian H (n, n), gradient g (n,), bounds lb, ub (n,), rows G (m, n), h (m,)."""

    H: np.ndarray
    g: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    G: np.ndarray
    h: np.ndarray

    def problem(self) -> qpsolvers.Problem:
        """The same QP for `qpsolvers.solve_problem`."""
        rows = len(self.h) > 0
        return qpsolvers.Problem(
            self.H, self.g, self.G if rows else None, self.h if rows else None, lb=self.lb, ub=self.ub
        )

    def without_rows(self) -> BoxQP:
        """The QP with the bounds alone (the image limits relaxed)."""
        return BoxQP(self.H, self.g, self.lb, self.ub, self.G[:0], self.h[:0])
