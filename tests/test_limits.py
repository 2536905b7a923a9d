"""Property: whatever the state, target and solver tolerance, QP commands stay inside
the joint position, velocity, acceleration and field-of-view limits."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from qpservo.config import ControllerConfig
from qpservo.control.controller import Controller, Observation, StereoTarget
from qpservo.control.features import project_fingertips
from qpservo.control.status import StatusCode
from qpservo.robot import RobotModel
from qpservo_sim.kinematic import KinematicWorld, stereo_cameras

WORLD = KinematicWorld()
CONTROLLERS = {
    (solver, eps): Controller(RobotModel(WORLD.spec), WORLD.cameras, ControllerConfig(solver=solver, solver_eps=eps))
    for solver in ("osqp", "qpsolvers-osqp", "daqp")
    for eps in (1e-8, 1e-6, 1e-4, 1e-2)
}
unit = st.floats(0.0, 1.0)


@settings(max_examples=2500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    q_frac=st.lists(unit, min_size=7, max_size=7),
    v_frac=st.lists(unit, min_size=7, max_size=7),
    target=st.tuples(st.floats(0, 639), st.floats(0, 479), st.floats(-30, 30), st.floats(-30, 30)),
    angle=st.one_of(st.none(), st.floats(-np.pi / 2, np.pi / 2)),
    noise_px=st.floats(0.0, 3.0),
    solver=st.sampled_from(sorted(CONTROLLERS)),
)
def test_commands_respect_every_limit(q_frac, v_frac, target, angle, noise_px, solver) -> None:
    controller = CONTROLLERS[solver]
    robot, dt = controller.robot, controller.dt_s
    margin = controller.config.position_margin_rad
    q = robot.q_min + margin + np.array(q_frac) * (robot.q_max - robot.q_min - 2 * margin)
    robot.set_controlled_positions(q)
    # a previous velocity the joint can still stop from (what any earlier command left)
    lo, hi = controller.position_limit.velocity_bounds(robot.configuration, dt)
    v_max = robot.spec.velocity_limits_rad_s
    lo, hi = np.maximum(lo, -v_max), np.minimum(hi, v_max)
    v_prev = lo + np.array(v_frac) * (hi - lo)

    fingertips = []
    for cam in WORLD.cameras:
        px, _ = project_fingertips(robot, cam)
        noisy = px + noise_px * np.array([[0.3, -0.7], [-0.5, 0.9]])
        fingertips.append(noisy if cam.contains(px).all() else None)
    names = robot.spec.controlled_joints + robot.spec.gripper_joints
    q_all, v_all = np.concatenate([q, [0.04, 0.04]]), np.concatenate([v_prev, [0.0, 0.0]])
    obs = Observation(names, q_all, v_all, (fingertips[0], fingertips[1]))
    u, v, du, dv = target
    controller.reset()
    controller.set_target(StereoTarget((u, v), (min(max(u + du, 0), 639), min(max(v + dv, 0), 479)), angle))

    command, status = controller.step(obs)

    vel = command.velocity_rad_s
    tol = 1e-9
    assert np.all(np.abs(vel) <= v_max + tol), "velocity limit"
    assert np.all(np.abs(vel - v_prev) <= robot.spec.acceleration_limits_rad_s2 * dt + tol), "acceleration limit"
    q_next = q + vel * dt
    assert np.all(q_next >= robot.q_min) and np.all(q_next <= robot.q_max), "position limit"
    # and the joint can still stop inside its range from the new state
    robot.set_controlled_positions(q_next)
    lo_next, hi_next = controller.position_limit.velocity_bounds(robot.configuration, dt)
    step = robot.spec.acceleration_limits_rad_s2 * dt
    assert np.all(vel - step <= hi_next + tol) and np.all(vel + step >= lo_next - tol), "braking viability"
    inside_margin = all(
        f is not None and cam.contains(f, controller.config.fov_margin_px).all()
        for cam, f in zip(WORLD.cameras, fingertips, strict=True)
    )
    if status.code is StatusCode.SERVOING and inside_margin:
        for cam in WORLD.cameras:
            px_next, _ = project_fingertips(robot, cam)
            assert cam.contains(px_next).all(), "field of view"


def test_field_of_view_limit_holds_the_gripper_inside_the_images() -> None:
    """A reachable target at the image border: the fingertips stop at the margin, the run stalls."""
    world = KinematicWorld(cameras=stereo_cameras(distance_m=1.0))
    controller = Controller(RobotModel(world.spec), world.cameras)
    margin = controller.config.fov_margin_px
    P = np.array([0.45, -0.57, 0.35])  # 0.73 m from the shoulder: within reach
    px = [cam.project(cam.T_parent_cam[:3, :3].T @ (P - cam.T_parent_cam[:3, 3])) for cam in world.cameras]
    assert 0.0 < px[0][0] < margin  # inside the left image, but inside its margin
    controller.set_target(StereoTarget(tuple(px[0]), tuple(px[1])))
    codes = []
    for _ in range(600):
        obs = world.observe()
        assert all(f is not None for f in obs.fingertips_px)
        for cam, f in zip(world.cameras, obs.fingertips_px, strict=True):
            assert cam.contains(f, margin - 1.0).all()
        command, status = controller.step(obs)
        world.apply(command, controller.dt_s)
        codes.append(status.code)
        if status.code is StatusCode.UNREACHABLE:
            break
    assert codes[-1] is StatusCode.UNREACHABLE
    closest_u = min(float(f[:, 0].min()) for f in world.observe().fingertips_px if f is not None)
    assert closest_u < margin + 3.0, "the gripper went as far as the limit allows"
