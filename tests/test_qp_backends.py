"""The QP backends by name: the persistent ones (`osqp`, `daqp`, `proxsuite`) and qpsolvers'
give the same solution of the same `BoxQP`s as DAQP's exact active set, through shape changes
(image rows coming and going) and infeasible problems; unknown names are refused."""

from __future__ import annotations

import numpy as np
import pytest
from controller_states import sample_state

from qpservo.config import ControllerConfig
from qpservo.control.box_qp import BoxQP
from qpservo.control.controller import Controller
from qpservo.control.qp_backends import QPSolver, available_solvers
from qpservo.errors import SolverError
from qpservo.robot import RobotModel
from qpservo_sim.kinematic import KinematicWorld

NAMES = ("osqp", "daqp", "proxsuite", "qpsolvers-osqp", "qpsolvers-daqp")
"""Held to DAQP on every recorded QP. qpsolvers' `proxqp` (a new workspace a call) is accepted
too but called 1 of these 120 feasible QPs primal infeasible, so it is only run."""
COST_GAP = {"osqp": 2e-5, "proxsuite": 2e-3, "qpsolvers-osqp": 1e-9}
"""How far above DAQP's optimum (relative) a first-order solver may stop at the product's
eps (measured: OSQP 1.0e-5, proxsuite 1.0e-3, qpsolvers' polished OSQP 2e-12)."""
EXACT = ("daqp", "qpsolvers-daqp")
"""Active-set solvers: the exact minimiser; the others stop within their tolerance."""
DT_S = 1 / 30


def recorded_qps(count: int) -> list[BoxQP]:
    """The QPs a controller compiles on sampled states (some with image rows, some without)."""
    world = KinematicWorld()
    controller = Controller(RobotModel(world.spec), world.cameras, ControllerConfig(solver="daqp"))
    qps: list[BoxQP] = []
    solve = controller.law.ik.qp.solve  # type: ignore[attr-defined]

    def keep(qp: BoxQP) -> np.ndarray | None:
        qps.append(qp)
        return solve(qp)

    controller.law.ik.qp.solve = keep  # type: ignore[attr-defined]
    rng = np.random.default_rng(3)
    while len(qps) < count:
        state = sample_state(rng, controller, stoppable=True, offset_px=10.0)
        controller.reset()
        controller.set_target(state.target)
        controller.step(state.observation)
    return qps


QPS = recorded_qps(120)


@pytest.mark.parametrize("name", NAMES)
def test_every_backend_solves_the_same_qps(name: str) -> None:
    assert {*NAMES, "proxqp"} <= set(available_solvers())
    exact, backend = QPSolver("daqp", 1e-9), QPSolver(name, ControllerConfig().solver_eps)  # the product's
    shapes = {qp.G.shape for qp in QPS}
    assert len(shapes) > 2, "the recorded QPs change shape"
    for qp in QPS:
        x, reference = backend.solve(qp), exact.solve(qp)
        assert (x is None) == (reference is None)
        if x is None or reference is None:
            continue
        if name in EXACT:
            assert np.max(np.abs(x - reference)) / DT_S < 1e-6
        else:  # within its tolerance: feasible, and as good (the cost is flat along the posture's
            # weak directions, so a first-order solver may stop elsewhere in that valley)
            assert np.all(x >= qp.lb - 1e-4) and np.all(x <= qp.ub + 1e-4) and np.all(qp.G @ x <= qp.h + 1e-4)
            cost, best = (0.5 * v @ qp.H @ v + qp.g @ v for v in (x, reference))
            assert cost - best <= COST_GAP[name] * max(1.0, abs(best)), (cost, best)


@pytest.mark.parametrize("name", ["osqp", "daqp", "proxsuite"])
def test_an_infeasible_qp_is_no_solution_and_the_next_one_solves(name: str) -> None:
    qp = QPS[0]
    infeasible = BoxQP(qp.H, qp.g, qp.lb, qp.ub, np.vstack([qp.G, np.ones(len(qp.g))]),
                       np.concatenate([qp.h, [float(np.ones(len(qp.g)) @ qp.lb) - 1.0]]))
    solver = QPSolver(name, 1e-7)
    assert solver.solve(infeasible) is None
    assert solver.solve(qp) is not None


def test_any_qpsolvers_backend_runs_by_name() -> None:
    x = QPSolver("proxqp", 1e-7).solve(QPS[0])
    reference = QPSolver("daqp", 1e-9).solve(QPS[0])
    assert x is not None and reference is not None and np.max(np.abs(x - reference)) / DT_S < 1e-3


def test_unknown_solver_names_are_refused_with_the_valid_ones() -> None:
    with pytest.raises(SolverError, match=r"unknown or uninstalled QP solver 'nope': expected one of .*proxsuite"):
        QPSolver("nope", 1e-5)
