"""The paper's experiments as scripted scenarios: which scene, which clicks, what to check.

A step is one click pair a person would make: on an object's tape marker (or a point
`lift_m` above it, to lift what was grasped), optionally with an angle and a gripper
action on arrival. The first step replaces, the others queue.

Angles are the in-image angle of the finger line (DESIGN.md, paper Eq. 9). The paper
quotes the gripper's approach instead, 90 degrees off: its "90 degree" vertical pick is
a horizontal finger line here (0 degrees) and its "0 degree" place a vertical one (90).

A scene whose robot moves by itself first (Atlas's walk) names the `sim/truth` body
phase the user waits for (`wait_for_phase`) and how long after it begins they click.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Step:
    """One target: the marker of truth object `target`, raised by `lift_m` [m]."""

    target: str
    angle_deg: float | None = None
    on_arrival: str | None = None
    lift_m: float = 0.0
    label: str = ""


@dataclass(frozen=True)
class Scenario:
    """A scripted run. `lifted` names an object that must end up `lift_check_m` higher.

    `wait_for_phase`: click only once `sim/truth` `body.phase` is this, and `settle_s` of
    sim time later [s]; `hold_s`: keep the run going this long (sim time) after the last
    target was reached [s], e.g. to measure a steady state.
    """

    name: str
    robot: str
    scene: str
    steps: tuple[Step, ...]
    paper: str
    lifted: str | None = None
    lift_check_m: float = 0.05
    wait_for_phase: str | None = None
    settle_s: float = 0.0
    hold_s: float = 0.0


PRE_GRASP_M = 0.08
"""The Panda's pre-grasp: a click this far above the grasp point first [m], then straight
down. Straight from the start pose, the fingers come in sideways and low and the leading
finger hits the object (ball-3's ball, the pitcher's rim) before the hand is over it."""


PANDA_HOLD_S = 1.0
"""The Panda runs go on this long after the last target [s of sim time]: its true error is
measured over a 1 s hold (`report.HOLD_S`)."""

ATLAS_PRE_GRASP_M = 0.06
"""Atlas's pre-grasp: a click this far above the ball first [m]."""

ATLAS_FINGER_LINE_DEG = 145.0
"""Atlas's approach angle, drawn in both head images: the finger line of the scene's reach
posture (about 20 degrees above the horizontal, across the ball as the head sees it), so the
open hand comes down around the ball. Without it, random starts whose finger line lay near
the image horizontal (165-172 degrees) swept the ball with the unmarked finger B on the way
down (31 mm, measured) and ended 6-18 px off it."""


def _pick_and_lift(obj: str, lift_m: float) -> tuple[Step, ...]:
    return (
        Step(obj, lift_m=PRE_GRASP_M, label="approach"),
        Step(obj, on_arrival="close", label="grasp"),
        Step(obj, lift_m=lift_m, label="lift"),
    )


SCENARIOS: dict[str, Scenario] = {
    **{
        f"panda-ball{suffix}": Scenario(
            f"panda-ball{suffix}", "panda", f"ball-{trial}", _pick_and_lift("ball", 0.15),
            f"Table I, trial {trial}", lifted="ball", hold_s=PANDA_HOLD_S,
        )
        for trial, suffix in ((1, ""), (2, "-2"), (3, "-3"))
    },
    **{
        f"panda-pitcher-{trial}": Scenario(
            f"panda-pitcher-{trial}", "panda", f"pitcher-{trial}", _pick_and_lift("pitcher", 0.07),
            f"Table II, trial {trial}", lifted="pitcher", lift_check_m=0.04, hold_s=PANDA_HOLD_S,
        )
        for trial in (1, 2)
    },
    "panda-keyboard-box": Scenario(
        "panda-keyboard-box", "panda", "keyboard-box",
        # Straight from the pick to the place drags the box through the table; a 0 -> 90 degree
        # turn is ambiguous (a line's angle is modulo 180: the two cameras pick opposite turns);
        # with a vertical finger line the hand reaches ~10 cm below the TCP. Hence: lift, carry
        # at 45 degrees (the turn's direction), release 11 cm above the spot at 90 degrees.
        # The pre-grasp click keeps the hand from knocking the standing box over (seed 2 did).
        (
            Step("keyboard_box", angle_deg=0.0, lift_m=PRE_GRASP_M, label="approach"),
            Step("keyboard_box", angle_deg=0.0, on_arrival="close", label="pick"),
            Step("keyboard_box", angle_deg=0.0, lift_m=0.15, label="lift"),
            Step("place_spot", angle_deg=45.0, lift_m=0.13, label="carry"),
            Step("place_spot", angle_deg=90.0, lift_m=0.11, on_arrival="open", label="place"),
        ),
        "Tables III and IV", hold_s=PANDA_HOLD_S,
    ),
    # Atlas walks five steps to the table (its head cameras move with it), then the user
    # clicks the ball; the arm keeps following it while the body sways (Table V's SSE).
    "atlas-walk": Scenario(
        "atlas-walk", "atlas", "atlas-walk",
        # a pre-grasp click above the ball first: straight from a random start, the hand can
        # sweep the ball off its stand
        (Step("ball", angle_deg=ATLAS_FINGER_LINE_DEG, lift_m=ATLAS_PRE_GRASP_M, label="approach"),
         Step("ball", angle_deg=ATLAS_FINGER_LINE_DEG, label="reach")), "Table V",
        wait_for_phase="standing", settle_s=0.5, hold_s=1.0,
    ),
}
