"""The one robot-description loader, `RobotSpec.load`: what it reads from the robot TOML
(the gripper's set-points included), the errors it gives, and the scene loader built on it."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import pytest

from qpservo.errors import InvalidConfigError, RobotModelError
from qpservo.robot import ROBOTS_DIR, GripperSpec, RobotSpec
from qpservo_sim.scene import SCENES_DIR, load_scene


def test_the_grippers_are_typed_in_their_fingers_units() -> None:
    panda, atlas = RobotSpec.load("panda"), RobotSpec.load("atlas")
    assert panda.gripper == GripperSpec(open_position=0.04, closed_position=0.0, speed_per_s=0.05, unit="m")
    assert atlas.gripper == GripperSpec(open_position=0.0, closed_position=1.2, speed_per_s=1.0, unit="rad")
    assert (panda.gripper.position("open"), panda.gripper.position("close")) == (0.04, 0.0)
    assert "gripper_open_m" not in panda.extra and "perception" in atlas.extra


def test_the_scene_uses_the_robot_description() -> None:
    scene = load_scene("ball-1")
    assert isinstance(scene.robot, RobotSpec) and scene.robot.gripper == RobotSpec.load("panda").gripper
    assert scene.gripper_actuator == "gripper"
    assert load_scene("atlas-walk").robot.controlled_joints == RobotSpec.load("atlas").controlled_joints


def write_robot(tmp_path: Path, drop: tuple[str, ...] = (), **changes: Any) -> Path:
    """panda.toml with keys dropped or changed (values written as TOML literals)."""
    lines = [line for line in (ROBOTS_DIR / "panda.toml").read_text().splitlines()
             if not any(line.startswith(f"{key} =") for key in (*drop, *changes))]
    top = [f"{key} = {value}" for key, value in changes.items()]
    path = tmp_path / "robot.toml"
    path.write_text("\n".join([*top, *lines]) + "\n")
    tomllib.loads(path.read_text())  # the test wrote valid TOML
    return path


@pytest.mark.parametrize(
    ("drop", "changes", "reason"),
    [
        ((), {"gripper_speed_m_s": "0.0"}, "gripper_speed_m_s must be positive"),
        ((), {"gripper_speed_m_s": "-1.0"}, "gripper_speed_m_s must be positive"),
        ((), {"gripper_open_m": '"wide"'}, "gripper_open_m must be a finite number"),
        ((), {"gripper_closed_m": "true"}, "gripper_closed_m must be a finite number"),
        ((), {"gripper_open_m": "nan"}, "gripper_open_m must be a finite number"),
        (("gripper_closed_m",), {}, "the gripper needs all of"),
        (("gripper_speed_m_s",), {"gripper_speed_rad_s": "1.0"}, "mix units"),
        (("gripper_open_m", "gripper_closed_m", "gripper_speed_m_s"), {}, "gripper_joints need the hand's set-points"),
        (("tcp_site",), {}, "missing or malformed field"),
        ((), {"fingertip_sites": '["only_one"]'}, "missing or malformed field"),
    ],
)
def test_a_bad_robot_description_says_what_is_wrong(tmp_path: Path, drop: tuple[str, ...], changes: dict[str, str],
                                                    reason: str) -> None:
    with pytest.raises(RobotModelError) as info:
        RobotSpec.load(write_robot(tmp_path, drop, **changes))
    assert reason in str(info.value) and "robot.toml" in str(info.value)


def test_a_robot_without_fingers_has_no_gripper(tmp_path: Path) -> None:
    path = write_robot(tmp_path, ("gripper_joints", "gripper_open_m", "gripper_closed_m", "gripper_speed_m_s"))
    assert RobotSpec.load(path).gripper is None


def test_unknown_robots_and_broken_files_are_named(tmp_path: Path) -> None:
    with pytest.raises(RobotModelError, match=r"unknown robot 'r2d2'.*'atlas', 'panda'"):
        RobotSpec.load("r2d2")
    broken = tmp_path / "broken.toml"
    broken.write_text("name = \n")
    with pytest.raises(RobotModelError, match=r"broken\.toml: invalid TOML"):
        RobotSpec.load(broken)


def write_scene(tmp_path: Path, robot_section: str) -> Path:
    text = (SCENES_DIR / "ball-1.toml").read_text()
    start, end = text.index("[robot]"), text.index("[physics]")
    path = tmp_path / "scene.toml"
    path.write_text(text[:start] + robot_section + "\n\n" + text[end:])
    return path


def test_scene_errors_name_the_scene_and_the_robot(tmp_path: Path) -> None:
    with pytest.raises(InvalidConfigError, match=r"scene .*scene\.toml: unknown robot 'r2d2'"):
        load_scene(write_scene(tmp_path, '[robot]\nname = "r2d2"'))
    with pytest.raises(InvalidConfigError, match="must be a robot name"):
        load_scene(write_scene(tmp_path, f'[robot]\nname = "{ROBOTS_DIR / "panda.toml"}"'))
    assert load_scene(write_scene(tmp_path, '[robot]\nname = "panda"')).gripper_actuator == ""


def test_a_scene_cannot_drive_a_gripper_the_robot_lacks(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    robots = tmp_path / "robots"
    robots.mkdir()
    write_robot(robots, ("gripper_joints", "gripper_open_m", "gripper_closed_m", "gripper_speed_m_s")).rename(
        robots / "handless.toml")
    monkeypatch.setattr("qpservo.robot.ROBOTS_DIR", robots)  # the robot library, a folder of real files
    with pytest.raises(InvalidConfigError, match="gripper_actuator 'gripper' but robot handless has no gripper"):
        load_scene(write_scene(tmp_path, '[robot]\nname = "handless"\ngripper_actuator = "gripper"'))
