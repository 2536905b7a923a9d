"""Ground truth of a World: what evaluation compares against, never what the controller reads.

INTERFACE `sim/truth` without `seq`, at the world's sim time `stamp` [s]:

    q                       every reported joint [rad, m] (`World.joint_names` order)
    tcp_world, tcp_px       the fingertip centre in the world [m] and its true pixels
    objects.{name}          `pos` of the object body, `marker_world`, `marker_px`
    cameras.{side}          the TRUE cameras: `T_world_camera`, the optical frame now
                            (4x4, [m]), `K` (3x3 [px]) and `D` (the true lens, OpenCV's
                            [k1, k2, p1, p2, k3]), whatever the published camera info
                            says; and their `width`, `height` [px]

and the extensions `fingertips.{site}: {world, px}` (the fingertip marker sites),
`joint_offsets_rad.{joint}` (a perturbed world's encoder zero errors, if any) and,
for a scripted body, `body: {phase, walk_end_s, base_pos, base_quat}` (phase
`waiting`, `walking` or `standing`). Pixels `{side: [u, v]}` list only the cameras
that see the point in front, where the true lens shows it (`StereoRig.project`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from qpservo.camera import SIDES
from qpservo_sim.scene import MARKER_SITE, OBJECT_BODY

if TYPE_CHECKING:
    from qpservo_sim.world import World


def ground_truth(world: World) -> dict[str, Any]:
    """The `sim/truth` dict (without `seq`) of `world` now."""
    project = world.stereo.project
    tcp = world.site_world(world.scene.robot.tcp_site)
    fingertips = {}
    for site in world.scene.robot.fingertip_sites:
        p_world = world.site_world(site)
        fingertips[site] = {"world": p_world.tolist(), "px": project(p_world)}
    objects = {}
    for name in world.object_names:
        marker = world.site_world(f"{name}/{MARKER_SITE}")
        objects[name] = {
            "pos": world.data.body(f"{name}/{OBJECT_BODY}").xpos.tolist(),
            "marker_world": marker.tolist(),
            "marker_px": project(marker),
        }
    extra: dict[str, Any] = {}
    if world.joint_offsets_rad.any():  # the encoder zero errors the published joint state carries
        extra["joint_offsets_rad"] = dict(zip(world.arm_joints, world.joint_offsets_rad.tolist(), strict=True))
    pose = world.body_pose()
    if pose is not None and world.motion is not None:
        extra["body"] = {"phase": pose.phase, "walk_end_s": world.motion.spec.walk_end_s,
                         "base_pos": pose.base_pos.tolist(), "base_quat": pose.base_quat.tolist()}
    return {
        **extra,
        "stamp": world.time_s,
        "q": world.joint_state()["position"],
        "tcp_world": tcp.tolist(),
        "tcp_px": project(tcp),
        "fingertips": fingertips,
        "objects": objects,
        "cameras": {name: {"T_world_camera": world.stereo.T_world_cam(name).tolist(), "K": cam.K.tolist(),
                           "D": cam.D.tolist(), "width": cam.width, "height": cam.height}
                    for name, cam in zip(SIDES, world.camera_models(), strict=True)},
    }
