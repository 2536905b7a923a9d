"""The seed paper's reported Panda results (section IV B-D, Tables I-IV), for side-by-side tables.

Each row: steady-state error (SSE) per image and that SSE as a percentage of the starting
error, in pixels (Tables I-III) or degrees (Table IV), as printed in the paper.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PaperRow:
    """One printed row: `table`, the scenario it maps to, which of its targets, and the numbers."""

    table: str
    trial: str
    scenario: str
    target_label: str
    left_sse: float
    right_sse: float
    left_pct: float
    right_pct: float
    unit: str = "px"


PAPER_ROWS: tuple[PaperRow, ...] = (
    PaperRow("I", "1", "panda-ball", "grasp", 2.0, 2.0, 1.0, 0.9),
    PaperRow("I", "2", "panda-ball-2", "grasp", 3.0, 0.0, 1.3, 0.0),
    PaperRow("I", "3", "panda-ball-3", "grasp", 2.0, 2.0, 0.8, 0.8),
    PaperRow("II", "1", "panda-pitcher-1", "grasp", 2.0, 2.0, 1.1, 1.1),
    PaperRow("II", "2", "panda-pitcher-2", "grasp", 2.0, 2.0, 1.2, 1.1),
    PaperRow("III", "Pick", "panda-keyboard-box", "pick", 3.0, 2.0, 1.6, 1.0),
    PaperRow("III", "Place", "panda-keyboard-box", "place", 2.2, 1.0, 1.0, 0.4),
    PaperRow("IV", "Pick", "panda-keyboard-box", "pick", 5.7, 0.0, 0.2, 0.0, "deg"),
    PaperRow("IV", "Place", "panda-keyboard-box", "place", 3.3, 1.8, 1.0, 0.0, "deg"),
)

TABLE_TITLES = {
    "I": "Table I: grasping a ball at three depths, SSE [px]",
    "II": "Table II: grasping a pitcher handle, SSE [px]",
    "III": "Table III: pick and place, position SSE [px]",
    "IV": "Table IV: pick and place, orientation SSE [deg]",
}
