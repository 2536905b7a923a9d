"""The scene's stereo cameras: their true models, their poses now, projection and images.

MuJoCo cameras look along -z with y up; the optical frame (x right, y down, z
forward) is that frame turned by pi about x, `R_mjcam_optical = diag(1, -1, -1)`.
Intrinsics from the vertical field of view and the MJCF resolution (w, h):

    fx = fy = (h / 2) / tan(fovy / 2),  cx = (w - 1) / 2,  cy = (h - 1) / 2

(pixel centres at integers, OpenCV). A camera's model is its optical frame in its
parent (`world`, or the body it is mounted on); its pose now is `T_world_cam`.

Images are rendered RGB (H, W, 3) uint8; a `mono8` scene delivers the BT.601 luma
of the render, (H, W) uint8, like a grayscale imager. A perturbed world (`--perturb`)
gives the true lenses a radial distortion `k1` (`qpservo_sim.lens`: the render is
resampled, and true pixels are distorted projections) and degrades the delivered images
(`qpservo_sim.image_noise`).
"""

from __future__ import annotations

import dataclasses
import math

import cv2
import mujoco
import numpy as np

from qpservo.camera import SIDES, PinholeCamera
from qpservo.errors import InvalidCameraError, RobotModelError
from qpservo_sim.image_noise import ImageDegradation
from qpservo_sim.lens import LensDistortion

R_MJCAM_OPTICAL = np.diag([1.0, -1.0, -1.0])
"""Optical frame axes in MuJoCo camera axes (a rotation by pi about x)."""


class StereoRig:
    """The `left` and `right` cameras of a compiled scene.

    Args:
        encoding: what the cameras deliver, `rgb8` or `mono8` (the scene's `[images] encoding`).
        scene: the scene's name, for the errors.
        distortion_k1: the true lenses' radial distortion (0: ideal pinholes).
        degradation: blur and noise of the delivered images (None: none).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, encoding: str, scene: str,
                 distortion_k1: float = 0.0, degradation: ImageDegradation | None = None) -> None:
        for cam in SIDES:
            if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, cam) < 0:
                raise RobotModelError(f"scene {scene} needs cameras {SIDES}")
        self.model, self.data = model, data
        self.encoding = encoding
        self._renderer: mujoco.Renderer | None = None
        self._D = np.array([distortion_k1, 0.0, 0.0, 0.0, 0.0])
        self._models = tuple(self._camera_model(name) for name in SIDES)
        self._lenses = (tuple(LensDistortion(m) for m in self._models) if distortion_k1 != 0.0 else None)
        self._degradation = degradation if degradation is not None and degradation.active else None

    def camera_models(self) -> tuple[PinholeCamera, PinholeCamera]:
        """The TRUE (left, right) cameras: intrinsics, the true lens's distortion and the
        optical-frame pose in the parent."""
        return self._models[0], self._models[1]

    def _camera_model(self, name: str) -> PinholeCamera:
        return dataclasses.replace(mjcf_camera_model(self.model, name), D=self._D)

    def T_world_cam(self, name: str) -> np.ndarray:
        """Pose of camera `name`'s optical frame in the world, now [m]."""
        cam = self.data.camera(name)
        T = np.eye(4)
        T[:3, :3] = cam.xmat.reshape(3, 3) @ R_MJCAM_OPTICAL
        T[:3, 3] = cam.xpos
        return T

    def project(self, p_world: np.ndarray) -> dict[str, list[float]]:
        """True pixels of a world point in each camera that sees it in front (else omitted),
        where the true lens shows it."""
        out = {}
        for name, model in zip(SIDES, self.camera_models(), strict=True):
            T = self.T_world_cam(name)
            p_cam = T[:3, :3].T @ (np.asarray(p_world) - T[:3, 3])
            try:
                out[name] = model.distort_pixels(model.project(p_cam))[0].tolist()
            except InvalidCameraError:
                continue
        return out

    @property
    def image_shape(self) -> tuple[int, ...]:
        """Shape of the delivered images: (H, W, 3) rgb8 or (H, W) mono8."""
        width, height = (int(v) for v in self.model.cam_resolution[self.model.camera(SIDES[0]).id])
        return (height, width, 3) if self.encoding == "rgb8" else (height, width)

    def render(self, camera: str, out: np.ndarray | None = None) -> np.ndarray:
        """RGB image (H, W, 3) uint8 of one camera, written into `out` when given (the
        renderer is made on first use)."""
        if self._renderer is None:
            cam = self.model.camera(SIDES[0]).id
            width, height = (int(v) for v in self.model.cam_resolution[cam])
            self._renderer = mujoco.Renderer(self.model, height=height, width=width)
        self._renderer.update_scene(self.data, camera=camera)
        return np.asarray(self._renderer.render(out=out))

    def render_stereo(self) -> tuple[np.ndarray, np.ndarray]:
        """The (left, right) RGB images, (H, W, 3) uint8."""
        return self.render(SIDES[0]), self.render(SIDES[1])

    def images(self, out: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The (left, right) images as the cameras deliver them: rgb8 (H, W, 3) or mono8 (H, W)
        (BT.601 luma of the render, like a grayscale imager), through the true lens and the
        image degradation; written into `out` (two C-contiguous uint8 arrays of
        `image_shape`) when given."""
        dst = out if out is not None else tuple(np.empty(self.image_shape, np.uint8) for _ in SIDES)
        lensed = self._lenses is not None
        for k, name in enumerate(SIDES):
            if self.encoding == "mono8" or lensed:
                rgb = self.render(name)
                if self.encoding == "mono8":
                    rgb = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
                if self._lenses is not None:
                    self._lenses[k].apply(rgb, dst[k])
                else:
                    dst[k][...] = rgb
            else:
                self.render(name, dst[k])
            if self._degradation is not None:
                self._degradation.apply(dst[k])
        return dst[0], dst[1]

    def close(self) -> None:
        """Free the renderer's GL context."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def mjcf_camera_model(model: mujoco.MjModel, name: str) -> PinholeCamera:
    """The true model of MJCF camera `name`: intrinsics and optical-frame pose in its parent."""
    cam = model.camera(name)
    width, height = (int(v) for v in model.cam_resolution[cam.id])
    fy = (height / 2.0) / math.tan(math.radians(float(cam.fovy[0])) / 2.0)
    K = np.array([[fy, 0.0, (width - 1) / 2.0], [0.0, fy, (height - 1) / 2.0], [0, 0, 1]])
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, cam.quat)
    T = np.eye(4)
    T[:3, :3] = R.reshape(3, 3) @ R_MJCAM_OPTICAL
    T[:3, 3] = cam.pos
    body = int(cam.bodyid[0])
    parent = "world" if body == 0 else model.body(body).name
    return PinholeCamera(width, height, K, parent_frame=parent, T_parent_cam=T)
