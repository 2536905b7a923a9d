"""Closed-loop kinematic runs of the controller (no rendering, features from the model)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from qpservo.config import ControllerConfig
from qpservo.control.controller import Controller, ControllerStatus, StereoTarget, bounded_period
from qpservo.control.features import camera_features, pixel_error_norms, project_fingertips
from qpservo.control.status import StatusCode
from qpservo.errors import InvalidInputError, SolverError
from qpservo.robot import RobotModel
from qpservo_sim.kinematic import START_Q, KinematicWorld

RNG = np.random.default_rng(7)


def visible_q(world: KinematicWorld, rng: np.random.Generator, spread: float) -> np.ndarray:
    """A configuration near the start pose with both fingertips well inside both images."""
    model = RobotModel(world.spec)
    while True:
        q = np.clip(START_Q + rng.uniform(-spread, spread, 7), model.q_min + 0.1, model.q_max - 0.1)
        model.set_controlled_positions(q)
        pxs = [project_fingertips(model, cam)[0] for cam in world.cameras]
        inside = all(cam.contains(px, margin_px=40).all() for cam, px in zip(world.cameras, pxs, strict=True))
        if inside and all(abs(px[0, 0] - px[1, 0]) > 8 for px in pxs):
            return q


def target_from(world: KinematicWorld, q_goal: np.ndarray, with_angle: bool, tol_px: float) -> StereoTarget:
    goal = KinematicWorld(q_goal, world.cameras)
    goal.truth.set_joint_positions(goal.names, goal.q)
    feats = [camera_features(project_fingertips(goal.truth, cam)[0], True) for cam in world.cameras]
    angle = float(np.mean([f[2] for f in feats])) if with_angle else None
    return StereoTarget(tuple(feats[0][:2]), tuple(feats[1][:2]), angle, tolerance_px=tol_px)


Run = tuple[list[ControllerStatus], list[np.ndarray], list[np.ndarray]]


def run(world: KinematicWorld, controller: Controller, frames: int) -> Run:
    statuses, qs, vs = [], [], []
    for _ in range(frames):
        command, status = controller.step(world.observe())
        world.apply(command, controller.dt_s)
        statuses.append(status)
        qs.append(world.q[:7].copy())
        vs.append(command.velocity_rad_s.copy())
        if status.code in (StatusCode.CONVERGED, StatusCode.UNREACHABLE) and len(statuses) > 5 and all(
            s.code == status.code for s in statuses[-30:]
        ):
            break
    return statuses, qs, vs


def assert_inside_limits(controller: Controller, qs: list[np.ndarray], vs: list[np.ndarray]) -> None:
    spec, model = controller.robot.spec, controller.robot
    q, v = np.array(qs), np.array(vs)
    assert np.all(q >= model.q_min - 1e-9) and np.all(q <= model.q_max + 1e-9)
    assert np.all(np.abs(v) <= spec.velocity_limits_rad_s + 1e-9)
    dv = np.abs(np.diff(np.vstack([np.zeros(7), v]), axis=0))
    assert np.all(dv <= spec.acceleration_limits_rad_s2 * controller.dt_s + 1e-9)


@pytest.mark.parametrize("with_angle", [False, True], ids=["point", "point+angle"])
def test_converges_from_random_start_target_pairs(with_angle: bool) -> None:
    pairs = 50 if not with_angle else 20
    for i in range(pairs):
        world = KinematicWorld()
        world.q[:7] = visible_q(world, RNG, 0.5)
        target = target_from(world, visible_q(world, RNG, 0.5), with_angle, tol_px=0.5)
        controller = Controller(RobotModel(world.spec), world.cameras)
        controller.set_target(target)
        statuses, qs, vs = run(world, controller, 900)
        final = statuses[-1]
        assert final.code is StatusCode.CONVERGED, (i, final.code, final.error_norm_px)
        norms = [np.hypot(*final.error[k : k + 2]) for k in range(0, len(final.error), 3 if with_angle else 2)]
        assert max(norms) <= 0.5
        if with_angle:
            assert np.all(np.abs(np.degrees(final.error[2::3])) <= 2.0)
        assert_inside_limits(controller, qs, vs)


def test_unreachable_target_stalls_inside_limits_without_oscillating() -> None:
    world = KinematicWorld()
    P_far = np.array([1.6, 0.0, 0.4])  # 1.6 m from the base: beyond the Panda's 0.85 m reach
    px = []
    for cam in world.cameras:
        T = cam.T_parent_cam
        px.append(cam.project(T[:3, :3].T @ (P_far - T[:3, 3])))
    controller = Controller(RobotModel(world.spec), world.cameras)
    controller.set_target(StereoTarget(tuple(px[0]), tuple(px[1])))
    statuses, qs, vs = run(world, controller, 900)
    codes = [s.code for s in statuses]
    assert codes[-1] is StatusCode.UNREACHABLE
    first = codes.index(StatusCode.UNREACHABLE)
    assert all(c is StatusCode.UNREACHABLE for c in codes[first:])
    assert_inside_limits(controller, qs, vs)
    assert np.allclose(vs[-1], 0.0) and np.allclose(qs[-1], qs[-2])
    after = np.array(vs[first:])
    speed = np.linalg.norm(after, axis=1)
    assert np.all(np.diff(speed) <= 1e-12), "braking to a stop must be monotone"
    # the error fell and then stayed still: no oscillation before the stall either
    errs = np.array([s.error_norm_px for s in statuses])
    assert errs[first] < 0.8 * errs[0]
    assert np.ptp(errs[first:]) < 1.0


def test_pinv_baseline_converges_on_easy_cases() -> None:
    rng = np.random.default_rng(3)
    config = ControllerConfig(mode="pinv")
    for _ in range(5):
        world = KinematicWorld()
        world.q[:7] = visible_q(world, rng, 0.2)
        target = target_from(world, visible_q(world, rng, 0.2), False, tol_px=0.5)
        controller = Controller(RobotModel(world.spec), world.cameras, config)
        controller.set_target(target)
        statuses, _, _ = run(world, controller, 900)
        assert statuses[-1].code is StatusCode.CONVERGED


def test_pinv_baseline_and_the_qp_stay_inside_the_joint_range_near_a_limit() -> None:
    """Elbow (joint 4) 0.12 rad from its lower limit. The undamped Eq. 8 drove it through
    (the ~100 rad/s it asked for vertical disparity); damped and clipped to the joint box
    like every law, the baseline converges inside the range, as the QP does."""
    start = np.array([-0.341, -0.915, 0.167, -2.952, -0.052, 2.092, 1.213])
    goal = np.array([-0.473, 0.285, -0.006, -2.004, -0.061, 2.456, 0.465])
    outcome = {}
    for mode in ("pinv", "qp"):
        world = KinematicWorld(start)
        controller = Controller(RobotModel(world.spec), world.cameras, ControllerConfig(mode=mode))
        controller.set_target(target_from(world, goal, False, tol_px=0.5))
        statuses, qs, _ = run(world, controller, 600)
        q = np.array(qs)
        left_range = bool(np.any(q > controller.robot.q_max) or np.any(q < controller.robot.q_min))
        outcome[mode] = (left_range, statuses[-1].code)
    assert outcome["pinv"] == (False, StatusCode.CONVERGED)
    assert outcome["qp"] == (False, StatusCode.CONVERGED)


def test_bad_observations_and_targets_are_refused() -> None:
    world = KinematicWorld()
    controller = Controller(RobotModel(world.spec), world.cameras)
    obs = world.observe()
    with pytest.raises(InvalidInputError, match="one position and one velocity per name"):
        controller.step(dataclasses.replace(obs, q=obs.q[:5]))
    with pytest.raises(InvalidInputError, match="lacks controlled joints"):
        controller.step(dataclasses.replace(obs, joint_names=("a",) * len(obs.q)))
    with pytest.raises(InvalidInputError, match="finite"):
        controller.step(dataclasses.replace(obs, q=np.full_like(obs.q, np.nan)))
    with pytest.raises(InvalidInputError, match="finite pixels"):
        StereoTarget((np.nan, 1.0), (1.0, 1.0))
    with pytest.raises(InvalidInputError, match="outside the 640x480 image"):
        controller.set_target(StereoTarget((700.0, 10.0), (10.0, 10.0)))
    controller.set_target(StereoTarget((320.0, 240.0), (320.0, 240.0)))
    with pytest.raises(InvalidInputError, match=r"shape \(2, 2\)"):
        controller.step(dataclasses.replace(obs, fingertips_px=(np.zeros(3), obs.fingertips_px[1])))
    with pytest.raises(SolverError, match="expected one of"):
        Controller(controller.robot, world.cameras, ControllerConfig(solver="nope"))


def test_lost_fingertip_brakes_and_reports_feature_lost() -> None:
    world = KinematicWorld()
    controller = Controller(RobotModel(world.spec), world.cameras)
    target = target_from(world, visible_q(world, np.random.default_rng(5), 0.4), False, 2.0)
    controller.set_target(target)
    for _ in range(10):
        command, _ = controller.step(world.observe())
        world.apply(command, controller.dt_s)
    moving = np.linalg.norm(command.velocity_rad_s)
    obs = world.observe()
    command, status = controller.step(dataclasses.replace(obs, fingertips_px=(None, obs.fingertips_px[1])))
    assert status.code is StatusCode.FEATURE_LOST
    assert 0.0 <= np.linalg.norm(command.velocity_rad_s) < moving
    assert math.isfinite(status.initial_error_norm_px)


def test_pbvs_baseline_reaches_the_triangulated_point_and_misses_with_a_wrong_calibration() -> None:
    """PBVS trusts the calibration: exact with true cameras, off by the error with wrong ones;
    stereo IBVS closes the loop on pixels and reaches the target either way."""
    goal = visible_q(KinematicWorld(), np.random.default_rng(11), 0.4)
    true_world = KinematicWorld()
    target = target_from(true_world, goal, False, tol_px=0.5)
    shifted = []
    for cam in true_world.cameras:
        T = cam.T_parent_cam.copy()
        T[:3, 3] += [0.0, 0.02, 0.0]  # 2 cm calibration error
        shifted.append(dataclasses.replace(cam, T_parent_cam=T))
    outcomes = {}
    for mode, cams in (("pbvs", true_world.cameras), ("pbvs-wrong", tuple(shifted)), ("qp-wrong", tuple(shifted))):
        world = KinematicWorld()  # measures with the TRUE cameras
        controller = Controller(RobotModel(world.spec), cams, ControllerConfig(mode=mode.split("-")[0]))
        controller.set_target(target)
        statuses, _, _ = run(world, controller, 900)
        outcomes[mode] = (statuses[-1].code, max(pixel_error_norms(statuses[-1].error, False)))
    assert outcomes["pbvs"][0] is StatusCode.CONVERGED and outcomes["pbvs"][1] < 1.0
    assert outcomes["pbvs-wrong"][0] is StatusCode.CONVERGED and outcomes["pbvs-wrong"][1] > 5.0
    assert outcomes["qp-wrong"][0] is StatusCode.CONVERGED and outcomes["qp-wrong"][1] <= 0.5


def test_fingertips_measured_nearly_on_the_line_of_sight_servo_the_points_and_say_so() -> None:
    """A point+angle target; the right image measures the fingertips 3 px apart (the finger
    line pointing nearly at that camera, where the angle Jacobian grows as 1 / |D|): the
    points alone are servoed (4-entry error, its norm over both cameras' points), reported
    as ANGLE_DROPPED, never counted as converged; the angle comes back with the fingertips."""
    world = KinematicWorld()
    target = target_from(world, START_Q + np.array([0.03, 0.02, 0.0, 0.03, 0.0, -0.02, 0.0]), True, tol_px=1.0)
    controller = Controller(RobotModel(world.spec), world.cameras)
    controller.set_target(target)
    obs = world.observe()
    right = obs.fingertips_px[1]
    assert right is not None
    centre = right.mean(axis=0)
    half = np.array([1.5, 0.0])
    squeezed = np.array([centre - half, centre + half])
    command, status = controller.step(dataclasses.replace(obs, fingertips_px=(obs.fingertips_px[0], squeezed)))
    assert status.code is StatusCode.ANGLE_DROPPED and status.code.is_moving_to_target
    assert status.error.shape == (4,)
    points = [camera_features(px, False) for px in (obs.fingertips_px[0], squeezed)]
    expected = np.concatenate(points) - np.array([*target.left_px, *target.right_px])
    assert np.allclose(status.error, expected)
    assert status.error_norm_px == pytest.approx(float(np.linalg.norm(pixel_error_norms(expected, False))))
    assert np.linalg.norm(command.velocity_rad_s) > 1e-3  # still servoing the points
    command, status = controller.step(world.observe())
    assert status.code is StatusCode.SERVOING and status.error.shape == (6,)


def test_a_target_whose_angle_cannot_be_measured_is_never_converged() -> None:
    world = KinematicWorld()
    target = target_from(world, START_Q, True, tol_px=1.0)  # where the robot already is
    controller = Controller(RobotModel(world.spec), world.cameras, ControllerConfig(settle_frames=2))
    controller.set_target(target)
    obs = world.observe()
    assert obs.fingertips_px[0] is not None and obs.fingertips_px[1] is not None
    centre = obs.fingertips_px[0].mean(axis=0)
    half = np.array([0.5, 0.0])
    squeezed = dataclasses.replace(obs, fingertips_px=(np.array([centre - half, centre + half]),
                                                       obs.fingertips_px[1]))
    codes = [controller.step(squeezed)[1].code for _ in range(4)]
    assert codes == [StatusCode.ANGLE_DROPPED] * 4
    codes = [controller.step(obs)[1].code for _ in range(2)]
    assert codes[-1] is StatusCode.CONVERGED


def test_a_measured_period_is_held_within_half_and_three_nominal_periods() -> None:
    nominal = 1.0 / 30.0
    assert bounded_period(None, nominal) == nominal
    assert bounded_period(2 * nominal, nominal) == pytest.approx(2 * nominal)
    assert bounded_period(10 * nominal, nominal) == pytest.approx(3 * nominal)
    assert bounded_period(0.1 * nominal, nominal) == pytest.approx(0.5 * nominal)
    for nonsense in (0.0, -nominal, math.nan, math.inf):
        assert bounded_period(nonsense, nominal) == nominal


def frames_to_converge(config: ControllerConfig, q_goal: np.ndarray) -> int:
    world = KinematicWorld()
    controller = Controller(RobotModel(world.spec), world.cameras, config)
    controller.set_target(target_from(world, q_goal, True, tol_px=0.5))
    statuses, _, _ = run(world, controller, 600)
    assert statuses[-1].code is StatusCode.CONVERGED
    return next(i for i, s in enumerate(statuses) if s.code is StatusCode.CONVERGED)


def test_the_adaptive_gain_converges_in_fewer_frames() -> None:
    q_goal = START_Q + np.array([0.05, 0.04, -0.03, 0.05, 0.02, -0.04, 0.03])
    fixed = frames_to_converge(ControllerConfig(), q_goal)
    adaptive = frames_to_converge(ControllerConfig(gain_schedule="adaptive"), q_goal)
    assert adaptive < 0.8 * fixed, (adaptive, fixed)
