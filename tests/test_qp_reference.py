"""mink is the reference model of the compiled QP: on more than 1,000 controller states
(closed-loop runs of both robots and sampled states with calibration error, joints at
their margins and image limits active) `mink.solve_ik` on the same tasks and limits
(`laws.mink_reference`: every DoF, the uncontrolled ones frozen, three stacked joint
boxes, every image row) gives the controller's command to 1e-5 rad/s, both with DAQP;
and where the compiled QP is infeasible, so is mink's."""

from __future__ import annotations

from collections import Counter

import mink
import numpy as np
import pytest
from controller_states import sample_state

from qpservo.config import ControllerConfig
from qpservo.control.controller import Controller, ControllerStatus, Observation
from qpservo.control.laws.mink_reference import configuration_at, mink_inputs
from qpservo.control.status import StatusCode
from qpservo.robot import RobotModel
from qpservo_clients.bench.qp import record_servo_run

TOL_RAD_S = 1e-5
CONFIG = ControllerConfig(solver="daqp")


def mink_velocity(controller: Controller, image_rows: bool | None = None) -> np.ndarray | None:
    """mink's solution of the controller's last QP (None: mink finds none)."""
    record = controller.last_qp
    assert record is not None
    if image_rows is not None:
        record = type(record)(**{**record.__dict__, "image_rows": image_rows})
    inputs = mink_inputs(record, controller.robot, controller.config)
    try:
        v = mink.solve_ik(configuration_at(controller.robot, record), inputs.tasks, record.dt_s, "daqp",
                          damping=inputs.damping, limits=inputs.limits, constraints=list(inputs.constraints))
    except mink.NoSolutionFound:
        return None
    return np.asarray(v[controller.robot.controlled_dofs])


def check(controller: Controller, v: np.ndarray, status: ControllerStatus, tally: Counter[str]) -> None:
    """The controller's QP against mink's on the frame it just stepped."""
    if controller.last_qp is None:
        return
    tally["compared"] += 1
    if status.code is StatusCode.QP_FAILED:
        assert mink_velocity(controller) is None, "mink solves what the compiled QP found infeasible"
        tally["infeasible"] += 1
        return
    if status.code is StatusCode.FOV_RELAXED:
        assert mink_velocity(controller, image_rows=True) is None, "mink meets the image limits we relaxed"
        tally["relaxed"] += 1
    reference = mink_velocity(controller)
    assert reference is not None
    assert np.max(np.abs(v - reference)) <= TOL_RAD_S
    tally.update(name.split(":")[0] for name in status.active_limits)


@pytest.mark.parametrize("robot", ["panda", "atlas"])
def test_closed_loop_runs_agree_with_mink(robot: str) -> None:
    recording = record_servo_run(robot, 150)
    controller = Controller(RobotModel(recording.world.spec), recording.world.cameras, CONFIG)
    tally: Counter[str] = Counter()
    for obs in recording.observations:
        controller.reset()
        controller.set_target(recording.target)
        command, status = controller.step(obs)
        check(controller, command.velocity_rad_s, status, tally)
    assert tally["compared"] == 150


def test_sampled_states_agree_with_mink() -> None:
    """Joints anywhere in range (some at their margins), previous commands anywhere the joints
    can stop from (and one in ten anywhere), measured fingertips up to 30 px off the model's,
    targets anywhere."""
    rng = np.random.default_rng(13)
    world_robot = record_servo_run("panda", 1).world
    controller = Controller(RobotModel(world_robot.spec), world_robot.cameras, CONFIG)
    tally: Counter[str] = Counter()
    while tally["compared"] < 900:
        stoppable = tally["sampled"] % 10 != 0  # one in ten anywhere: some joints cannot stop any more
        tally["sampled"] += 1
        state = sample_state(rng, controller, stoppable, offset_px=float(rng.uniform(0.0, 30.0)))
        controller.reset()
        controller.set_target(state.target)
        obs: Observation = state.observation
        command, status = controller.step(obs)
        check(controller, command.velocity_rad_s, status, tally)
    # the states reach every kind of limit
    for kind in ("velocity", "acceleration", "position", "fov", "separation", "relaxed", "infeasible"):
        assert tally[kind] >= 10, (kind, tally)
