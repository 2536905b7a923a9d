"""Configuration choices: `ControlMode` and `AfterConvergence` parsed from their strings."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from qpservo.config import (
    AfterConvergence,
    Config,
    ControllerConfig,
    ControlMode,
    GainSchedule,
    ServiceConfig,
    load_config,
)
from qpservo.errors import InvalidConfigError


def test_modes_are_parsed_from_their_strings() -> None:
    assert ControllerConfig().mode is ControlMode.QP
    assert ControllerConfig(mode="pbvs").mode is ControlMode.PBVS
    assert ControllerConfig(after_convergence="track").after_convergence is AfterConvergence.TRACK


def test_an_unknown_mode_lists_the_valid_choices() -> None:
    with pytest.raises(InvalidConfigError, match=r"mode must be one of \['qp', 'pinv', 'pbvs'\], got 'ibvs'"):
        ControllerConfig(mode="ibvs")
    with pytest.raises(InvalidConfigError, match=r"after_convergence must be one of \['brake', 'track'\], got 3"):
        ControllerConfig(after_convergence=3)


def test_toml_values_stay_strings_and_round_trip_through_json(tmp_path: Path) -> None:
    path = tmp_path / "pinv.toml"
    path.write_text('[controller]\nmode = "pinv"\nafter_convergence = "track"\n')
    config = load_config(path)
    assert config.controller.mode is ControlMode.PINV
    assert config.controller.after_convergence is AfterConvergence.TRACK
    plain = json.loads(json.dumps(config.to_dict()))
    assert plain["controller"]["mode"] == "pinv" and plain["controller"]["after_convergence"] == "track"
    assert type(config.to_dict()["controller"]["mode"]) is str
    assert Config().to_dict()["controller"]["mode"] == "qp"


def test_a_bad_mode_in_a_file_names_the_file_and_the_choices(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text('[controller]\nmode = "fast"\n')
    with pytest.raises(InvalidConfigError, match=r"bad.toml: \[controller\].mode must be one of \['qp', 'pinv'"):
        load_config(path)
    path.write_text("[controller]\nmode = 1\n")
    with pytest.raises(InvalidConfigError, match=r"\[controller\].mode must be one of \['qp', 'pinv', 'pbvs'\], got 1"):
        load_config(path)


@pytest.mark.parametrize("value", [0, 4097, 2.5, True, "8"])
def test_max_queue_must_be_a_whole_number_a_status_can_list(value: object) -> None:
    with pytest.raises(InvalidConfigError, match=r"max_queue must be an integer in \[1, 4096\]"):
        ServiceConfig(max_queue=value)  # type: ignore[arg-type]
    assert ServiceConfig().max_queue == 32


def test_the_adaptive_gain_is_configured_in_toml_and_reported_as_strings(tmp_path: Path) -> None:
    path = tmp_path / "adaptive.toml"
    path.write_text('[controller]\ngain_schedule = "adaptive"\nalpha_at_zero = 0.4\nalpha_slope_per_px = 0.03\n'
                    "pinv_damping_px_per_rad = 2\n")
    controller = load_config(path).controller
    assert controller.gain_schedule is GainSchedule.ADAPTIVE
    assert (controller.alpha_at_zero, controller.alpha_slope_per_px, controller.pinv_damping_px_per_rad) == (
        0.4, 0.03, 2.0)
    plain = json.loads(json.dumps(load_config(path).to_dict()))["controller"]  # the `{ns}/config` reply
    assert plain["gain_schedule"] == "adaptive" and plain["alpha_at_zero"] == 0.4
    assert Config().to_dict()["controller"]["gain_schedule"] == "fixed"


@pytest.mark.parametrize(("table", "match"), [
    ('gain_schedule = "adaptive"\nalpha = 0.5\nalpha_at_zero = 0.4', r"alpha_at_zero must be >= alpha \(0.5\)"),
    ("pinv_damping_px_per_rad = 0", r"pinv_damping_px_per_rad must be in \(0.0, inf\]"),
])
def test_bad_gains_in_a_file_are_refused(tmp_path: Path, table: str, match: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(f"[controller]\n{table}\n")
    with pytest.raises(InvalidConfigError, match=match):
        load_config(path)
