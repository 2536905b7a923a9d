"""Both camera views of a scene's start pose as PNG files, for a person to look at."""

from __future__ import annotations

from pathlib import Path

import cv2

from qpservo.camera import SIDES
from qpservo_sim.world import World


def save_snapshot(world: World, out_dir: Path) -> list[Path]:
    """Write `{scene}_{left,right}.png` of the world's current state into `out_dir`."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for side, image in zip(SIDES, world.render_stereo(), strict=True):
        path = out_dir / f"{world.scene.name}_{side}.png"
        if not cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR)):
            raise OSError(f"cannot write {path}")
        paths.append(path)
    return paths
