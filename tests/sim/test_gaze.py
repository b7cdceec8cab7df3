"""The tracker model: true gaze along fixations and saccades, noise, offsets, dropouts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gazeintent.sim import Fixation, SimParams, draw_traits
from gazeintent.sim.gaze import GazeSynth

FIXATIONS = [Fixation(0.0, 1.0, 100.0, 100.0, "a"), Fixation(1.1, 2.0, 300.0, 100.0, "b")]


def test_true_gaze_rests_on_fixations_and_moves_along_saccades() -> None:
    x, y = GazeSynth.true_gaze(FIXATIONS, np.array([0.5, 1.05, 1.5, 5.0]))
    assert x.tolist() == pytest.approx([100.0, 200.0, 300.0, 300.0])
    assert y.tolist() == pytest.approx([100.0] * 4)


def _quiet(**overrides: object) -> SimParams:
    base = {
        "noise_sd_mm": (0.0, 0.0),
        "drift_sd_mm": 0.0,
        "calibration_offset_sd_mm": 0.0,
        "blink_rate_hz": 0.0,
    }
    return SimParams.model_validate({**base, "loss_rate_hz": 0.0, **overrides})


def test_samples_on_the_rate_grid_and_exact_without_errors() -> None:
    params = _quiet(rate_hz=100.0)
    synth = GazeSynth(params, draw_traits(params, 1, 0), np.random.default_rng(0))
    t, x, y, valid = synth.render(FIXATIONS, 0.0, 1.0)
    assert t.size == 100 and np.allclose(np.diff(t), 0.01)
    assert valid.all() and np.allclose(x, 100.0) and np.allclose(y, 100.0)
    t2, *_ = synth.render(FIXATIONS, 1.0, 2.0)
    assert t2[0] == pytest.approx(1.0), "successive calls continue the grid"


def test_noise_has_the_participants_sd() -> None:
    params = _quiet(noise_sd_mm=(10.0, 10.0))
    synth = GazeSynth(params, draw_traits(params, 1, 0), np.random.default_rng(1))
    _, x, _, _ = synth.render([Fixation(0.0, 100.0, 0.0, 0.0, None)], 0.0, 100.0)
    assert np.std(x) == pytest.approx(10.0, rel=0.05)


def test_a_session_with_a_calibration_offset() -> None:
    params = _quiet(offset_session_prob=1.0)
    synth = GazeSynth(params, draw_traits(params, 1, 0), np.random.default_rng(2))
    assert 50.0 <= math.hypot(*synth.offset_mm) <= 70.0
    _, x, y, _ = synth.render([Fixation(0.0, 1.0, 0.0, 0.0, None)], 0.0, 1.0)
    assert np.allclose(np.hypot(x, y), math.hypot(*synth.offset_mm))


def test_dropouts_are_nan_and_cover_the_expected_share() -> None:
    params = _quiet(loss_rate_hz=0.8, loss_mean_s=2.5, rate_hz=50.0)
    synth = GazeSynth(params, draw_traits(params, 1, 0), np.random.default_rng(3))
    _, x, y, valid = synth.render([Fixation(0.0, 2000.0, 0.0, 0.0, None)], 0.0, 2000.0)
    assert np.isnan(x[~valid]).all() and np.isnan(y[~valid]).all() and np.isfinite(x[valid]).all()
    assert valid.mean() == pytest.approx(1 / 3, abs=0.05)
