"""The control laws behind `ControlLaw`, each given a `Frame` built on a real model state
(the Panda at a pose both cameras see), as the controller builds it."""

from __future__ import annotations

import numpy as np
import pytest

from qpservo.config import AfterConvergence, ControllerConfig, ControlMode
from qpservo.control.controller import Controller, make_law
from qpservo.control.features import StereoView, model_stereo_features, pixel_error_norms
from qpservo.control.laws.law import Frame
from qpservo.control.laws.limited_ik import ImageRows, active_limits
from qpservo.control.laws.mink_reference import mink_inputs
from qpservo.control.laws.pbvs import PBVSLaw
from qpservo.control.laws.pinv import PinvLaw
from qpservo.control.laws.qp import QPLaw
from qpservo.control.shaping import intersect_boxes
from qpservo.control.status import StatusCode
from qpservo.control.tasks import StereoImageTask, image_task_cost
from qpservo.control.triangulation import triangulate
from qpservo.errors import InvalidInputError
from qpservo.robot import RobotModel
from qpservo_sim.kinematic import START_Q, KinematicWorld

WORLD = KinematicWorld()
CONFIG = ControllerConfig()
DT_S = CONFIG.control_period_s
Q_GOAL = START_Q + np.array([0.05, 0.04, -0.03, 0.05, 0.02, -0.04, 0.03])


def model_at(q: np.ndarray) -> RobotModel:
    robot = RobotModel(WORLD.spec)
    robot.set_controlled_positions(q)
    return robot


def features_at(q: np.ndarray, with_angle: bool) -> np.ndarray:
    return model_stereo_features(model_at(q), WORLD.cameras, with_angle)[0]


def frame(robot: RobotModel, target_s: np.ndarray, with_angle: bool, v_prev: np.ndarray | None = None) -> Frame:
    """This frame at `robot`'s configuration, measured as the model sees it."""
    view = StereoView(robot, WORLD.cameras)
    view.update()
    error = view.features(with_angle)[0] - target_s
    v_prev = np.zeros(7) if v_prev is None else v_prev
    boxes = Controller(robot, WORLD.cameras, CONFIG).joint_boxes(v_prev)
    assert view.model is not None
    pixels = view.model.px
    return Frame(error, with_angle, 0.5, target_s, view, pixels, v_prev, boxes, intersect_boxes(boxes.values()), DT_S)


@pytest.mark.parametrize(
    ("mode", "law", "solver"),
    [(ControlMode.QP, QPLaw, "osqp"), (ControlMode.PINV, PinvLaw, "pinv"), (ControlMode.PBVS, PBVSLaw, "osqp")],
)
def test_each_mode_has_its_law(mode: ControlMode, law: type, solver: str) -> None:
    built = make_law(mode, model_at(START_Q), WORLD.cameras, CONFIG)
    assert type(built) is law and built.solver == solver


def weighted_jacobian(robot: RobotModel, with_angle: bool) -> tuple[np.ndarray, np.ndarray]:
    """The image task's weights `W` and `W J` on the controlled joints."""
    J = model_stereo_features(robot, WORLD.cameras, with_angle)[1][:, robot.controlled_dofs]
    W = image_task_cost(with_angle, CONFIG.angle_weight_px_per_rad)
    return W, W[:, None] * J


def dls_velocity(robot: RobotModel, error: np.ndarray, with_angle: bool, gain: float) -> np.ndarray:
    """Eq. 8 with damped least squares, by the SVD: `sigma / (sigma^2 + lambda^2)` per direction."""
    W, WJ = weighted_jacobian(robot, with_angle)
    U, sigma, Vt = np.linalg.svd(WJ, full_matrices=False)
    response = sigma / (sigma**2 + CONFIG.pinv_damping_px_per_rad**2)
    return np.asarray(-(gain / DT_S) * Vt.T @ (response * (U.T @ (W * error))))


@pytest.mark.parametrize("with_angle", [False, True], ids=["point", "point+angle"])
def test_pinv_law_is_the_papers_eq_8_damped(with_angle: bool) -> None:
    robot = model_at(START_Q)
    law = PinvLaw(robot, CONFIG)
    f = frame(robot, features_at(Q_GOAL, with_angle), with_angle)
    result = law.command(f)
    assert result.code is StatusCode.SERVOING and result.velocity_rad_s is not None and result.qp is None
    # the error is small enough that no step limit applies: gain = alpha
    assert np.max(pixel_error_norms(f.error, with_angle)) * CONFIG.alpha < CONFIG.max_feature_speed_px_s * DT_S
    expected = dls_velocity(robot, f.error, with_angle, CONFIG.alpha)
    assert np.allclose(result.velocity_rad_s, expected, rtol=1e-9, atol=1e-9)
    assert np.linalg.norm(expected) > 0.01
    # where the features are controllable (sigma >= 10 px/rad) it is the pseudo-inverse's
    W, WJ = weighted_jacobian(robot, with_angle)
    U, sigma, _ = np.linalg.svd(WJ, full_matrices=False)
    controllable = U[:, sigma >= 10.0]
    reachable_error = controllable @ (controllable.T @ (W * f.error)) / W
    J = WJ / W[:, None]
    assert np.allclose(dls_velocity(robot, reachable_error, with_angle, CONFIG.alpha),
                       -(CONFIG.alpha / DT_S) * np.linalg.pinv(J) @ reachable_error, rtol=0.02, atol=1e-6)


def test_pinv_law_ignores_vertical_disparity_the_pseudo_inverse_chases() -> None:
    """1 px of vertical disparity (v_L - v_R): no motion of the Panda changes it; the undamped
    pseudo-inverse asked ~100 rad/s for it, the damped law asks for nearly nothing."""
    robot = model_at(START_Q)
    target_s = features_at(START_Q, False) + np.array([0.0, 0.5, 0.0, -0.5])
    f = frame(robot, target_s, False)
    J = model_stereo_features(robot, WORLD.cameras, False)[1][:, robot.controlled_dofs]
    assert np.linalg.norm((CONFIG.alpha / DT_S) * np.linalg.pinv(J) @ f.error) > 10.0  # rad/s
    v = PinvLaw(robot, CONFIG).command(f).velocity_rad_s
    assert v is not None and np.linalg.norm(v) < 0.1


def test_pinv_law_limits_the_feature_step_on_large_errors() -> None:
    robot = model_at(START_Q)
    target_s = features_at(START_Q, False) + np.array([150.0, 0.0, 90.0, 0.0])
    f = frame(robot, target_s, False)
    v = PinvLaw(robot, CONFIG).command(f).velocity_rad_s
    assert v is not None
    gain = CONFIG.max_feature_speed_px_s * DT_S / 150.0  # 10 px per frame on the worse camera
    assert np.allclose(v, dls_velocity(robot, f.error, False, gain))


def test_qp_law_moves_the_features_toward_the_target_inside_every_box() -> None:
    robot = model_at(START_Q)
    f = frame(robot, features_at(Q_GOAL, False), False)
    result = QPLaw(robot, CONFIG).command(f)
    v = result.velocity_rad_s
    assert result.code is StatusCode.SERVOING and v is not None and result.solve_us > 0
    for lo, hi in f.boxes.values():
        assert np.all(v >= lo - 1e-4) and np.all(v <= hi + 1e-4)
    J = model_stereo_features(robot, WORLD.cameras, False)[1][:, robot.controlled_dofs]
    predicted = f.error + J @ v * DT_S
    assert np.linalg.norm(predicted) < (1 - 0.5 * CONFIG.alpha) * np.linalg.norm(f.error)
    assert result.qp is not None
    inputs = mink_inputs(result.qp, robot, CONFIG)
    task = inputs.tasks[0]
    assert isinstance(task, StereoImageTask) and np.array_equal(task.error, f.error)
    assert [getattr(lim, "name", None) for lim in inputs.limits][-2:] == ["fov", "separation"]


def test_active_limits_are_read_from_the_boxes_and_rows_built_this_frame() -> None:
    dt = 0.1
    v = np.array([1.0, 0.5, -2.0])
    boxes = {"velocity": (np.full(3, -2.0), np.full(3, 2.0)), "acceleration": (np.array([0.0, 0.0, -3.0]),
                                                                               np.array([1.0, 1.0, 1.0]))}
    dq = v * dt
    rows = ImageRows(np.array(["fov", "separation"]), np.array([[1.0, 0, 0], [0, 1.0, 0]]), np.array([0.1, 0.2]))
    active = active_limits(v, dq, boxes, rows, ("j1", "j2", "j3"), dt)  # the fov row touches, the other is clear
    assert active == ("velocity:j3", "acceleration:j1", "fov")


def test_pbvs_triangulates_once_per_target_and_servos_the_model_tcp() -> None:
    robot = model_at(START_Q)
    law = PBVSLaw(robot, WORLD.cameras, CONFIG)
    target_s = features_at(Q_GOAL, False)
    result = law.command(frame(robot, target_s, False))
    point = law.point_w
    assert point is not None
    assert np.array_equal(point, triangulate(robot, WORLD.cameras, target_s[:2], target_s[2:]))
    goal = model_at(Q_GOAL)
    # true cameras: the goal's TCP, up to the perspective of a mean of two fingertip pixels
    assert np.linalg.norm(point - goal.site_position(goal.spec.tcp_site)) < 2e-3
    # the TCP moves toward the point
    v = result.velocity_rad_s
    assert result.code is StatusCode.SERVOING and v is not None
    tcp = robot.spec.tcp_site
    J_tcp = robot.point_jacobian(tcp, robot.site_position(tcp))[0][:, robot.controlled_dofs]
    assert (J_tcp @ v) @ (point - robot.site_position(tcp)) > 0
    # later frames (the robot moved, the pixels moved) keep the first point
    robot.set_controlled_positions(START_Q + 0.3 * (Q_GOAL - START_Q))
    law.command(frame(robot, target_s + 20.0, False))
    assert law.point_w is point
    law.reset()
    law.command(frame(robot, target_s + 20.0, False))
    assert law.point_w is not None and np.linalg.norm(law.point_w - point) > 0.01


def test_pbvs_refuses_angle_targets() -> None:
    robot = model_at(START_Q)
    with pytest.raises(InvalidInputError, match="points only"):
        PBVSLaw(robot, WORLD.cameras, CONFIG).command(frame(robot, features_at(Q_GOAL, True), True))


@pytest.mark.parametrize("after", list(AfterConvergence))
def test_image_laws_brake_after_convergence_unless_tracking(after: AfterConvergence) -> None:
    config = ControllerConfig(after_convergence=after, settle_frames=2)
    robot = model_at(START_Q)
    for law in (QPLaw(robot, config), PinvLaw(robot, config)):
        target_s = features_at(START_Q, False) + 0.1  # within 0.5 px
        results = [law.command(frame(robot, target_s, False)) for _ in range(2)]
        assert [r.code for r in results] == [StatusCode.SERVOING, StatusCode.CONVERGED]
        assert (results[1].velocity_rad_s is not None) is (after is AfterConvergence.TRACK)
        law.reset()
        assert law.command(frame(robot, target_s, False)).code is StatusCode.SERVOING


def test_a_joint_that_can_no_longer_stop_in_range_brakes_at_the_acceleration_limit() -> None:
    """Moving down fast just above the lower limit's margin, joint 4 can no longer stop in
    range: the braking-position box lies above the acceleration box (they do not meet).
    The command brakes at the acceleration limit (it jumped to the position box's lower
    bound before, past the acceleration limit) and the status names the conflict."""
    robot = RobotModel(WORLD.spec)
    q = START_Q.copy()
    q[3] = robot.q_min[3] + CONFIG.position_margin_rad + 0.01
    world = KinematicWorld(q, WORLD.cameras)
    world.qdot[3] = -2.0  # [rad/s]; braking at 12.5 rad/s^2 needs 0.16 rad, 0.01 rad are left
    controller = Controller(robot, WORLD.cameras, CONFIG)
    controller.set_target(None)
    command, status = controller.step(world.observe())
    a_max_dt = robot.spec.acceleration_limits_rad_s2[3] * DT_S
    assert command.velocity_rad_s[3] == pytest.approx(-2.0 + a_max_dt)
    assert "limit_conflict:" + robot.spec.controlled_joints[3] in status.active_limits
    step = np.abs(command.velocity_rad_s - world.qdot[:7])
    assert np.all(step <= robot.spec.acceleration_limits_rad_s2 * DT_S + 1e-12), "every joint within a_max dt"
