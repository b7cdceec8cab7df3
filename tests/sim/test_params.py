"""Simulator parameters: presets, overrides, validation, and a documented source for every number."""

from __future__ import annotations

from pathlib import Path

import pytest
from pydantic import ValidationError

from gazeintent.sim import PRESETS, SimParams


def test_lab_is_the_default_and_realistic_changes_what_design_6_says() -> None:
    lab, real = SimParams(), SimParams(preset="realistic")
    assert lab.preset == "lab" and lab.rate_hz == 75.0 and lab.gaze_lead_median_s == 0.6
    assert real.fixation_median_s == 0.29 and real.gaze_lead_median_s == 0.76
    assert real.offset_range_mm == (50.0, 70.0) and real.offset_session_prob > 0
    valid_estimate = 1.0 / (1.0 + real.loss_rate_hz * real.loss_mean_s)
    assert 0.28 < valid_estimate < 0.38, "about a third of the time valid"


def test_explicit_values_win_over_the_preset() -> None:
    params = SimParams(preset="realistic", fixation_median_s=0.5, rate_hz=1200)
    assert params.fixation_median_s == 0.5 and params.rate_hz == 1200
    assert params.gaze_lead_median_s == 0.76


@pytest.mark.parametrize(
    "bad",
    [
        {"rate_hz": 2000},
        {"preset": "field"},
        {"noise_sd_mm": (9.0, 3.0)},
        {"adapt_to_goal_prob": 1.5},
        {"speed": 2.0},
    ],
)
def test_bad_values_are_refused(bad: dict[str, object]) -> None:
    with pytest.raises(ValidationError):
        SimParams.model_validate(bad)


def test_every_parameter_says_where_its_number_comes_from() -> None:
    for name, info in SimParams.model_fields.items():
        assert info.description, f"SimParams.{name} has no description"
    for preset, values in PRESETS.items():
        assert set(values) <= set(SimParams.model_fields), preset


def test_the_simulator_page_lists_every_parameter() -> None:
    page = (Path(__file__).parents[2] / "docs" / "simulator.md").read_text(encoding="utf-8")
    missing = [name for name in SimParams.model_fields if name != "layout" and f"`{name}`" not in page]
    assert not missing, f"docs/simulator.md does not describe {missing}"
