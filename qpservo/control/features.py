"""Stereo gripper features (paper Eq. 1, 2, 9): values, errors and Jacobians.

Per camera, from the two fingertip pixels `a`, `b`:

    p*    = (a + b) / 2                        centre between the fingertips [px]
    theta = atan2(D_v, D_u),  D = f - p*       image angle of the line to the fingertip
                                               `f` on the image's +u side [rad]

Stacked left over right: `s = [u_L, v_L, (theta_L), u_R, v_R, (theta_R)]`, and the
error `e = s - s*` with angle errors wrapped to [-pi/2, pi/2): theta is the angle of
a line, so it is defined modulo pi, and taken in [-pi/2, pi/2) (`geometry.line_angle`:
a vertical finger line is -pi/2, whichever fingertip is the +u one).

Jacobians come from the model. A fingertip at world point `P` seen by a camera at
`(p_c, R_wc)` on frame `F` has optical coordinates `P_c = R_wc^T (P - p_c)` and

    dP_c/dq = R_wc^T (J_P - J_c,lin + [P - p_c]_x J_c,ang)

(the point's velocity relative to the moving camera, `J_c` the Jacobians of the
camera origin on `F`; zero for a camera fixed in the world), so
`d(u, v)/dq = d(u, v)/dP_c dP_c/dq`; the centre's is the mean of the two, and

    d theta = (D_u dD_v - D_v dD_u) / (D_u^2 + D_v^2),   dD = (J_f - J_other) / 2.

The angle Jacobian grows as `1 / |D|`: the angle is servoed only while the fingertips
are at least `MIN_ANGLE_SEPARATION_RATIO` of their parallel-pose separation `f L / Z`
apart, in the image measured and in the model's (`angle_defined`); otherwise the points
alone are servoed that frame (4-entry error).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from qpservo.camera import MIN_DEPTH_M, PinholeCamera
from qpservo.errors import DegenerateFeatureError, InvalidCameraError, InvalidInputError
from qpservo.geometry import line_angle, wrap_line_angle
from qpservo.robot import WORLD_FRAME, RobotModel

MIN_FINGERTIP_SEPARATION_PX = 1.0
"""Below this image distance between the fingertips the angle is undefined."""

MIN_ANGLE_SEPARATION_RATIO = 0.25
"""The angle feature is used while the fingertips are at least this fraction of the
separation they would have with the finger line parallel to the image plane (`f L / Z`):
the line at least asin(0.25) = 14.5 deg off the camera's line of sight, its angle Jacobian
at most 4x (and its sensitivity to pixel noise at most 4x) that of the parallel pose.
The QP's separation limit keeps the ratio above `min_fingertip_separation_ratio` (0.5,
the Panda 0.85); below 0.25 the line points nearly at the camera and a fingertip marker
starts to hide behind the other finger."""


def features_per_camera(with_angle: bool) -> int:
    return 3 if with_angle else 2


def check_fingertips(fingertips_px: np.ndarray) -> np.ndarray:
    """The two fingertip pixels as a finite (2, 2) float array, or InvalidInputError."""
    px = np.asarray(fingertips_px, dtype=float)
    if px.shape != (2, 2):
        raise InvalidInputError(f"fingertip pixels must have shape (2, 2), got {px.shape}")
    if not np.isfinite(px).all():
        raise InvalidInputError(f"fingertip pixels must be finite, got {px.tolist()}")
    return px


def _plus_u_order(px: np.ndarray) -> tuple[int, int]:
    """Indices (f, other): `f` is the fingertip on the image's +u side."""
    return (0, 1) if px[0, 0] >= px[1, 0] else (1, 0)


def camera_features(fingertips_px: np.ndarray, with_angle: bool) -> np.ndarray:
    """Feature of one camera from its two fingertip pixels: `[u, v]` or `[u, v, theta]`."""
    px = check_fingertips(fingertips_px)
    centre = px.mean(axis=0)
    if not with_angle:
        return centre
    f, other = _plus_u_order(px)
    D = (px[f] - px[other]) / 2.0
    if np.hypot(*D) * 2.0 < MIN_FINGERTIP_SEPARATION_PX:
        raise DegenerateFeatureError(
            f"fingertips {px.tolist()} coincide in the image: the angle feature needs them "
            f"at least {MIN_FINGERTIP_SEPARATION_PX} px apart"
        )
    return np.array([centre[0], centre[1], line_angle(D[0], D[1])])


def camera_feature_jacobian(
    fingertips_px: np.ndarray, fingertip_jacobians: np.ndarray, with_angle: bool
) -> np.ndarray:
    """Jacobian (2 or 3, nv) of one camera's feature, given d(u, v)/dq of each fingertip (2, 2, nv)."""
    px = check_fingertips(fingertips_px)
    J_centre = fingertip_jacobians.mean(axis=0)
    if not with_angle:
        return J_centre
    f, other = _plus_u_order(px)
    D = (px[f] - px[other]) / 2.0
    dD = (fingertip_jacobians[f] - fingertip_jacobians[other]) / 2.0
    norm2 = float(D @ D)
    if 4.0 * norm2 < MIN_FINGERTIP_SEPARATION_PX**2:
        raise DegenerateFeatureError("fingertips coincide in the image: the angle Jacobian is undefined")
    J_theta = (D[0] * dD[1] - D[1] * dD[0]) / norm2
    return np.vstack([J_centre, J_theta])


def camera_pose_world(robot: RobotModel, camera: PinholeCamera) -> tuple[np.ndarray, np.ndarray]:
    """World position and rotation of the camera's optical frame at the robot's configuration."""
    p_wf, R_wf = robot.frame_pose(camera.parent_frame)
    T = camera.T_parent_cam
    return p_wf + R_wf @ T[:3, 3], R_wf @ T[:3, :3]


def project_fingertips(robot: RobotModel, camera: PinholeCamera) -> tuple[np.ndarray, np.ndarray]:
    """Model pixels (2, 2) of the fingertip sites and their Jacobians d(u, v)/dq (2, 2, nv)."""
    view = StereoView(robot, (camera,))
    view.update()
    return view.views[0].px, view.views[0].J


@dataclass(frozen=True)
class CameraView:
    """The model's fingertips in one camera: pixels (2, 2), Jacobians (2, 2, nv), optical points (2, 3)."""

    camera: PinholeCamera
    px: np.ndarray
    J: np.ndarray
    P_cam: np.ndarray

    @property
    def parallel_separation_px(self) -> float:
        """`f L / Z`: the fingertips' image distance with the finger line parallel to the image plane."""
        length_m = float(np.linalg.norm(self.P_cam[0] - self.P_cam[1]))
        return 0.5 * (self.camera.fx + self.camera.fy) * length_m / float(np.mean(self.P_cam[:, 2]))

    def angle_defined(self, fingertips_px: np.ndarray) -> bool:
        """Whether the angle of fingertips `fingertips_px` (2, 2) [ideal px] in this camera is
        servoed: at least `MIN_ANGLE_SEPARATION_RATIO` of `f L / Z` (and 1 px) apart."""
        required = max(MIN_ANGLE_SEPARATION_RATIO * self.parallel_separation_px, MIN_FINGERTIP_SEPARATION_PX)
        return float(np.linalg.norm(fingertips_px[0] - fingertips_px[1])) >= required


class _Mount:
    """Where a camera's optical frame sits: the parent's (kind, id) and `T_parent_cam` split,
    looked up once (None: the world)."""

    def __init__(self, robot: RobotModel, camera: PinholeCamera) -> None:
        self.frame = None if camera.parent_frame == WORLD_FRAME else robot.frame_id(camera.parent_frame)
        self.body = -1
        if self.frame is not None:
            kind, idx = self.frame
            self.body = int(robot.model.site_bodyid[idx]) if kind == "site" else idx
        self.R_parent_cam = camera.T_parent_cam[:3, :3].copy()
        self.p_parent_cam = camera.T_parent_cam[:3, 3].copy()


@dataclass(frozen=True)
class ModelView:
    """The model's fingertips in every camera, stacked: pixels `px` (c, 2, 2), pixel Jacobians
    `J` (c, 2, 2, nv), optical-frame points `P_cam` (c, 2, 3); the cameras' `image_size`
    (c, 2) and mean focal lengths `focal_px` (c,) [px]."""

    px: np.ndarray
    J: np.ndarray
    P_cam: np.ndarray
    image_size: np.ndarray
    focal_px: np.ndarray


class StereoView:
    """The model's fingertips in every camera at the robot's configuration, computed once
    per control period (`update`) and shared by the image task and the image limits.

    Site and body ids are looked up once; every Jacobian is written by `mujoco.mj_jac` into
    arrays kept from frame to frame: the fingertips' (shared by the cameras) and, per moving
    camera, the fingertips' as points carried by the camera's mount body, whose difference
    is their velocity relative to the camera (module docstring: `J_P - J_c,lin + [P - p_c]_x
    J_c,ang` is `J_P` less the Jacobian of the point `P` fixed to the mount body). Pixels and
    pixel Jacobians then follow for every camera and fingertip at once,

        d(u, v)/dq = (F R_cw[:2] - (u - c_u, v - c_v) R_cw[2]) / Z  dP/dq,

    `F = diag(fx, fy)`, `R_cw = R_wc^T` (the projection's derivative, module docstring).
    Each update makes a new `model` (earlier ones stay valid)."""

    def __init__(self, robot: RobotModel, cameras: Sequence[PinholeCamera]) -> None:
        self.robot = robot
        self.cameras = tuple(cameras)
        self.model: ModelView | None = None
        m, n_cameras = robot.model, len(self.cameras)
        self._sites = np.array([robot.frame_id(site)[1] for site in robot.spec.fingertip_sites])
        self._site_bodies = [int(m.site_bodyid[s]) for s in self._sites]
        mounts = [_Mount(robot, camera) for camera in self.cameras]
        self._image_size = np.array([[c.width, c.height] for c in self.cameras], dtype=float)
        self._focal_px = np.array([0.5 * (c.fx + c.fy) for c in self.cameras])
        self._focal = np.array([[c.fx, c.fy] for c in self.cameras])
        self._centre = np.array([[c.cx, c.cy] for c in self.cameras])
        self._J_tips = np.zeros((2, 3, m.nv))
        self._J_carried = np.zeros((3, m.nv))
        # the mount frames' poses in the world, (c, 3) and (c, 3, 3): world mounts set once
        # to the camera pose (T_parent_cam is the world pose), the others each frame
        self._p_wf = np.array([mount.p_parent_cam if mount.frame is None else np.zeros(3) for mount in mounts])
        self._R_wf = np.array([mount.R_parent_cam if mount.frame is None else np.eye(3) for mount in mounts])
        self._p_fc = np.array([np.zeros(3) if mount.frame is None else mount.p_parent_cam for mount in mounts])
        self._R_fc = np.array([np.eye(3) if mount.frame is None else mount.R_parent_cam for mount in mounts])
        self._moving = [(i, mount.frame[0] == "site", mount.frame[1], mount.body)
                        for i, mount in enumerate(mounts) if mount.frame is not None]
        moving = {i for i, *_ in self._moving}
        self._world_cameras = [i for i in range(n_cameras) if i not in moving]
        if self._moving:
            self._dP_w = np.zeros((n_cameras, 2, 3, m.nv))  # per camera: the fingertips' relative velocities
        else:  # every camera fixed: the poses and the fingertip Jacobians as they are
            self._dP_w = self._J_tips[None]
            self._set_poses(self._R_wf, self._p_wf)

    def _set_poses(self, R_wc: np.ndarray, p_wc: np.ndarray) -> None:
        """The cameras' optical frames in the world (c, 3, 3), (c, 3), and what the pixel
        Jacobians take from them: `R_wc`, `p_wc`, `F R_cw[:2]` (c, 2, 3), `R_cw[2]` (c, 3)."""
        self._R_wc, self._p_wc = R_wc, p_wc
        self._FR = self._focal[:, :, None] * np.swapaxes(R_wc[:, :, :2], 1, 2)
        self._r3 = R_wc[:, :, 2]

    @property
    def views(self) -> tuple[CameraView, ...]:
        """The model view per camera (empty before the first `update`)."""
        if self.model is None:
            return ()
        v = self.model
        return tuple(CameraView(cam, v.px[i], v.J[i], v.P_cam[i]) for i, cam in enumerate(self.cameras))

    def update(self) -> None:
        """Recompute after the robot's configuration changed.

        Raises:
            InvalidCameraError: the model puts a fingertip at or behind a camera's image plane.
        """
        m, d = self.robot.model, self.robot.data
        P_w = d.site_xpos[self._sites]
        for k in range(2):
            mujoco.mj_jac(m, d, self._J_tips[k], None, P_w[k], self._site_bodies[k])
        if self._moving:
            self._move_cameras(P_w)
        P_cam = (P_w[None] - self._p_wc[:, None]) @ self._R_wc  # (c, 2, 3): R_wc^T (P - p_c) per camera
        Z = P_cam[..., 2:]
        if not (Z > MIN_DEPTH_M).all():
            raise InvalidCameraError(
                f"points must be in front of the camera (Z > {MIN_DEPTH_M} m), got Z = {Z.ravel().tolist()}"
            )
        uv = self._focal[:, None] * P_cam[..., :2] / Z  # (c, 2, 2): pixels less the principal point
        M = (self._FR[:, None] - uv[..., None] * self._r3[:, None, None]) / Z[..., None]  # (c, 2, 2, 3)
        self.model = ModelView(uv + self._centre[:, None], M @ self._dP_w, P_cam, self._image_size, self._focal_px)

    def _move_cameras(self, P_w: np.ndarray) -> None:
        """The moving cameras' poses, and the fingertips' velocities relative to each camera
        (`_dP_w`), from this frame's kinematics."""
        m, d = self.robot.model, self.robot.data
        for i, is_site, idx, body in self._moving:
            self._p_wf[i] = d.site_xpos[idx] if is_site else d.xpos[idx]
            self._R_wf[i] = (d.site_xmat[idx] if is_site else d.xmat[idx]).reshape(3, 3)
            for k in range(2):
                mujoco.mj_jac(m, d, self._J_carried, None, P_w[k], body)
                np.subtract(self._J_tips[k], self._J_carried, out=self._dP_w[i, k])
        for i in self._world_cameras:  # the fingertips' own velocities
            self._dP_w[i] = self._J_tips
        self._set_poses(self._R_wf @ self._R_fc, self._p_wf + (self._R_wf @ self._p_fc[..., None])[..., 0])

    def angle_defined(self, measured_px: Sequence[np.ndarray] | np.ndarray) -> bool:
        """Whether the angle is servoed this frame: in every camera both the measured
        fingertips `measured_px` (per camera (2, 2), ideal px) and the model's are far enough apart."""
        if not self.views:
            raise InvalidInputError("StereoView has not been updated at this configuration")
        return all(v.angle_defined(v.px) and v.angle_defined(px)
                   for v, px in zip(self.views, measured_px, strict=True))

    def features(self, with_angle: bool) -> tuple[np.ndarray, np.ndarray]:
        """Model features `s` (k,) and their Jacobian `ds/dq` (k, nv)."""
        v = self._updated()
        if not with_angle:
            return centres(v.px).ravel(), self.jacobian(with_angle)
        return np.concatenate([camera_features(px, with_angle) for px in v.px]), self.jacobian(with_angle)

    def jacobian(self, with_angle: bool) -> np.ndarray:
        """The model features' Jacobian `ds/dq` (k, nv) alone (what the image task takes)."""
        v = self._updated()
        if not with_angle:
            return centres(v.J).reshape(-1, v.J.shape[-1])
        return np.vstack([camera_feature_jacobian(px, J, with_angle) for px, J in zip(v.px, v.J, strict=True)])

    def _updated(self) -> ModelView:
        if self.model is None:
            raise InvalidInputError("StereoView has not been updated at this configuration")
        return self.model


def model_stereo_features(
    robot: RobotModel, cameras: Sequence[PinholeCamera], with_angle: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Model features `s` (k,) and Jacobian `ds/dq` (k, nv) at the robot's configuration."""
    view = StereoView(robot, cameras)
    view.update()
    return view.features(with_angle)


def centres(fingertips_px: np.ndarray) -> np.ndarray:
    """Every camera's centre feature `(a + b) / 2` (`camera_features` without angle) at once:
    fingertips (c, 2, ...) -> (c, ...), for pixels (c, 2, 2) or their Jacobians (c, 2, 2, nv)."""
    return np.asarray(0.5 * (fingertips_px[:, 0] + fingertips_px[:, 1]))


def measured_stereo_features(fingertips_px: Sequence[np.ndarray] | np.ndarray, with_angle: bool) -> np.ndarray:
    """Measured features `s` (k,) from each camera's two fingertip pixels."""
    if not with_angle:
        return centres(np.asarray(fingertips_px)).ravel()
    return np.concatenate([camera_features(px, with_angle) for px in fingertips_px])


def stereo_error(s: np.ndarray, s_target: np.ndarray, with_angle: bool) -> np.ndarray:
    """`e = s - s*` with angle entries wrapped to [-pi/2, pi/2)."""
    e = np.asarray(s, dtype=float) - np.asarray(s_target, dtype=float)
    if with_angle:
        e[2::3] = wrap_line_angle(e[2::3])
    return e


def point_rows(s: np.ndarray) -> np.ndarray:
    """The point entries (4) of stereo features or errors, with or without the angles."""
    return np.delete(s, [2, 5]) if len(s) == 6 else np.asarray(s)


def pixel_error_norms(e: np.ndarray, with_angle: bool) -> np.ndarray:
    """Image-point error norm of each camera [px] (angles excluded)."""
    per = features_per_camera(with_angle)
    return np.asarray(np.hypot(e[0::per], e[1::per]))
