"""`qpservo bench --only qp` reports INTERFACE v2 section 6's keys per robot and solver, and the
peers on the same states solve the same QP (their commands agree with the controller's)."""

from __future__ import annotations

import pytest

from qpservo_clients.bench.peers import PEERS
from qpservo_clients.bench.qp import SOLVERS, bench_robot, record_servo_run


@pytest.mark.parametrize("robot", ["panda", "atlas"])
def test_figures_per_solver_and_peer_on_the_same_states(robot: str) -> None:
    figures = bench_robot(record_servo_run(robot, 12))
    assert figures["frames"] == 12
    for solver in SOLVERS:
        for key in ("build_us", "solve_us", "step_us"):
            assert 0 < figures[solver][key]["p50"] <= figures[solver][key]["p99"]
    for peer in PEERS:
        assert 0 < figures["peers"][peer]["step_us"]["p50"] <= figures["peers"][peer]["step_us"]["p99"]
    # mink and Pink with DAQP solve the controller's QP exactly; mink-OSQP at qpsolvers' default tolerance
    assert figures["peers"]["mink-daqp"]["agree_rad_s"] < 1e-8
    assert figures["peers"]["pink-daqp"]["agree_rad_s"] < 1e-8
    assert set(figures["ratio"]) == set(SOLVERS)
