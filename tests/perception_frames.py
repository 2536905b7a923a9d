"""Test helper: rendered frames from the sim's World with per-marker ground truth.

Truth per camera: the projections of the fingertip sites (World.truth) and each
marker's visible fraction = visible pixels of its sphere geom (segmentation render)
/ (pi r^2), r = f R / Z its projected radius (R from the model, Z in the camera's
current world pose, so cameras riding on a moving robot work too).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np

from qpservo.camera import SIDES
from qpservo.geometry import wrap_line_angle
from qpservo.perception.gripper import GripperDetection, feature_from_fingertips
from qpservo_sim.world import World

NOMINAL_Q = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])
SPREAD_Q = np.array([0.45, 0.3, 0.45, 0.3, 0.45, 0.3, 0.5])
"""Uniform sampling half-widths [rad] around the nominal reaching pose."""


@dataclass(frozen=True)
class Frame:
    images: tuple[np.ndarray, np.ndarray]  # left, right rgb8
    fingertips_px: np.ndarray  # (2 cameras, 2 sites, 2) true projections [px]
    visible_fraction: np.ndarray  # (2 cameras, 2 sites)


class FrameSource:
    """Random arm configurations of one scene, rendered with truth (`seed`: the World's)."""

    def __init__(self, scene: str = "ball-1", seed: int = 0) -> None:
        self.world = World(scene, seed)
        m = self.world.model
        self.sites = tuple(self.world.scene.robot.fingertip_sites)
        self.cameras = self.world.camera_models()
        self.marker_geoms = []
        for site in self.sites:
            body = m.site(site).bodyid[0]
            spheres = [g for g in range(m.ngeom) if m.geom_bodyid[g] == body
                       and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE]
            self.marker_geoms.append(spheres[0])
        cam = m.camera(SIDES[0]).id
        w, h = (int(v) for v in m.cam_resolution[cam])
        self.seg = mujoco.Renderer(m, height=h, width=w)
        self.seg.enable_segmentation_rendering()

    def capture(self) -> Frame:
        truth = self.world.truth()["fingertips"]
        tips = np.array([[truth[s]["px"][c] for s in self.sites] for c in SIDES], float)
        vis = np.zeros((2, 2))
        for ci, (c, cam) in enumerate(zip(SIDES, self.cameras, strict=True)):
            self.seg.update_scene(self.world.data, camera=c)
            seg = self.seg.render()
            is_geom = seg[:, :, 1] == int(mujoco.mjtObj.mjOBJ_GEOM)
            T_cam_world = np.linalg.inv(self.world.stereo.T_world_cam(c))
            for si, (site, g) in enumerate(zip(self.sites, self.marker_geoms, strict=True)):
                p = T_cam_world[:3, :3] @ self.world.site_world(site) + T_cam_world[:3, 3]
                r_px = cam.fy * float(self.world.model.geom_size[g][0]) / p[2]
                vis[ci, si] = np.count_nonzero(is_geom & (seg[:, :, 0] == g)) / (np.pi * r_px**2)
        left, right = self.world.render_stereo()
        return Frame((left.copy(), right.copy()), tips, vis)

    def random_frames(self, n: int, seed: int, nominal_q: np.ndarray = NOMINAL_Q,
                      spread_q: np.ndarray = SPREAD_Q) -> Iterator[Frame]:
        """`n` frames, arm joints uniform in `nominal_q +/- spread_q` [rad]."""
        rng = np.random.default_rng(seed)
        for _ in range(n):
            self.world.set_arm_q(nominal_q + rng.uniform(-1.0, 1.0, len(nominal_q)) * spread_q)
            yield self.capture()

    def _object_qpos_adr(self) -> int:
        jnt = self.world.model.body(f"{self.world.object_names[0]}/object").jntadr[0]
        return int(self.world.model.jnt_qposadr[jnt])

    def place_occluder(self, camera: int, site: int, distance_m: float = 0.25) -> None:
        """Put the scene's first object (the ball) between `camera` and fingertip `site`,
        `distance_m` before it; `clear_occluder` puts it back."""
        adr = self._object_qpos_adr()
        self._object_home = self.world.data.qpos[adr : adr + 3].copy()
        eye = self.world.stereo.T_world_cam(SIDES[camera])[:3, 3]
        p = self.world.site_world(self.sites[site])
        ray = (p - eye) / np.linalg.norm(p - eye)
        self.world.data.qpos[adr : adr + 3] = p - distance_m * ray
        mujoco.mj_forward(self.world.model, self.world.data)

    def clear_occluder(self) -> None:
        adr = self._object_qpos_adr()
        self.world.data.qpos[adr : adr + 3] = self._object_home
        mujoco.mj_forward(self.world.model, self.world.data)


@dataclass
class DetectionScores:
    """A detector scored against the truth over views: errors of the views it answered
    (not counting views with a marker < 5 % visible), and how often it answered.

    Attributes:
        centre_px, tip_px, angle_deg: |p* error|, |fingertip error|, |angle error| (mod 180).
        hidden, hidden_found: views with a marker < 5 % visible, and answers on them.
        visible, visible_found: views with both markers > 75 % visible, and answers on them.
    """

    centre_px: np.ndarray
    tip_px: np.ndarray
    angle_deg: np.ndarray
    hidden: int
    hidden_found: int
    visible: int
    visible_found: int


def score_detections(frames: list[Frame], detect: Callable[[np.ndarray], GripperDetection],
                     prepare: Callable[[np.ndarray], np.ndarray] = lambda image: image) -> DetectionScores:
    """Run `detect(prepare(image))` on both views of every frame and score it (see above)."""
    centre, tip, angle = [], [], []
    hidden = hidden_found = visible = visible_found = 0
    for f in frames:
        for cam in range(2):
            det = detect(prepare(f.images[cam]))
            vis = f.visible_fraction[cam]
            if vis.min() < 0.05:
                hidden += 1
                hidden_found += det.found
                continue
            if vis.min() > 0.75:
                visible += 1
                visible_found += det.found
            if det.found:
                assert det.centre_px is not None and det.fingertips_px is not None
                tips, p_star, theta = feature_from_fingertips(f.fingertips_px[cam])
                centre.append(float(np.linalg.norm(det.centre_px - p_star)))
                tip.extend(np.linalg.norm(det.fingertips_px - tips, axis=1))
                angle.append(abs(float(np.degrees(wrap_line_angle((det.angle_rad or 0.0) - theta)))))
    return DetectionScores(np.array(centre), np.array(tip), np.array(angle), hidden, hidden_found,
                           visible, visible_found)
