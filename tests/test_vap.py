"""The VAP formula, resampling, windows, and the online/offline agreement."""

from __future__ import annotations

import math

import numpy as np
import pytest
from predictor_sessions import make_session

from gazeintent.vap import OnlineVap, VapParams, attention, end_ticks, profiles, resample, windows


def test_attention_is_the_papers_formula() -> None:
    att = attention(
        np.array([0.0, 60.0]),
        np.array([0.0, 0.0]),
        np.array([True, True]),
        np.array([0.0]),
        np.array([0.0]),
        60.0,
    )
    assert att[0, 0] == 1.0
    assert att[1, 0] == pytest.approx(math.exp(-0.5))


def test_lost_samples_give_zero_attention() -> None:
    att = attention(
        np.array([np.nan, 0.0]),
        np.array([np.nan, 0.0]),
        np.array([False, False]),
        np.array([0.0]),
        np.array([0.0]),
        60.0,
    )
    assert np.all(att == 0.0)


def test_default_window_is_300_samples() -> None:
    assert VapParams().n_window == 300


def test_bad_params_are_refused_by_name() -> None:
    with pytest.raises(ValueError, match="sigma_mm"):
        VapParams(sigma_mm=0.0)


def test_resampling_120hz_to_75hz_holds_the_newest_sample() -> None:
    t = np.arange(0, 1.0, 1 / 120)
    x = t * 100.0
    g = resample(t, x, np.zeros_like(t), np.ones_like(t, dtype=bool), VapParams())
    assert g.n_ticks == math.floor(t[-1] * 75 + 1e-6) + 1
    ticks = g.tick_times_s()
    # held value is from the newest sample at or before the tick
    idx = np.searchsorted(t, ticks + 1e-6, side="right") - 1
    assert np.array_equal(g.x_mm, x[idx])
    assert g.ok.all()


def test_a_gap_longer_than_the_hold_limit_is_lost() -> None:
    t = np.array([0.0, 0.01, 1.0])
    g = resample(t, np.zeros(3), np.zeros(3), np.ones(3, dtype=bool), VapParams(hold_max_s=0.1))
    ticks = g.tick_times_s()
    assert not g.ok[(ticks > 0.12) & (ticks < 0.99)].any()
    assert g.ok[0] and g.ok[-1]


def test_windows_before_the_first_sample_are_zero_padded() -> None:
    prof = np.ones((10, 2))
    w = windows(prof, np.array([-5, 2, 9]), 4)
    assert w.shape == (3, 2, 4)
    assert np.all(w[0] == 0)
    assert np.array_equal(w[1, 0], [0, 1, 1, 1])  # ticks -1, 0, 1, 2: newest last
    assert np.all(w[2] == 1)


@pytest.mark.parametrize("rate_hz", [60.0, 75.0, 120.0])
def test_online_windows_equal_offline_windows(rate_hz: float) -> None:
    s = make_session(3, rate_hz=rate_hz, n_episodes=2)
    params = VapParams()
    xy = np.array([[o.x_mm, o.y_mm] for o in s.objects])
    g = resample(s.gaze_t_s, s.gaze_x_mm, s.gaze_y_mm, s.gaze_valid, params)
    prof = profiles(g, xy, params)
    online = OnlineVap(params, xy)
    checked = 0
    for i in range(s.gaze_t_s.shape[0]):
        online.add(float(s.gaze_t_s[i]), float(s.gaze_x_mm[i]), float(s.gaze_y_mm[i]), bool(s.gaze_valid[i]))
        if i % 7 == 0 and online.ticks > 0:
            end = np.array([online.ticks - 1])
            assert end_ticks(g, np.array([s.gaze_t_s[i]]))[0] == end[0]
            offline = windows(prof, end, params.n_window)[0]
            np.testing.assert_allclose(online.window(), offline, atol=1e-9, rtol=0)
            checked += 1
    assert checked > 20
    assert online.ticks == g.n_ticks


def test_online_survives_a_long_gap_and_keeps_rows_on_object_change() -> None:
    params = VapParams()
    online = OnlineVap(params, np.array([[0.0, 0.0], [100.0, 0.0]]))
    online.add(0.0, 0.0, 0.0, True)
    online.add(100.0, 100.0, 0.0, True)  # 100 s later: the window holds only the new sample
    w = online.window()
    assert w[0, -1] == pytest.approx(math.exp(-(100.0**2) / (2 * 60.0**2)))
    assert np.count_nonzero(w[1]) == 1
    online.set_objects(np.array([[100.0, 0.0]]), [1])
    assert np.array_equal(online.window()[0], w[1])
