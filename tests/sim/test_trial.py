"""Headless trials: the record's shape, the rules respected, reproducibility, speed-independent rates."""

from __future__ import annotations

import itertools
from collections import Counter

import numpy as np
import pytest

from gazeintent import paper
from gazeintent.sim import SimParams, TrialRecord, run_trial, simulate_trial
from gazeintent.task import BlockCopyTask


@pytest.fixture(scope="module")
def record() -> TrialRecord:
    return simulate_trial(SimParams(), participant=2, trial=1, seed=42)


def test_the_record_is_a_session(record: TrialRecord) -> None:
    assert (record.participant, record.trial, record.preset) == ("p02", "trial1", "lab")
    assert record.surface_mm == paper.SURFACE_MM and record.gaze_rate_hz == 75.0
    n = record.gaze_t_s.shape[0]
    assert record.gaze_x_mm.shape == record.gaze_y_mm.shape == record.gaze_valid.shape == (n,)
    assert record.gaze_valid.dtype == np.bool_
    assert np.all(np.diff(record.gaze_t_s) > 0)
    assert np.isnan(record.gaze_x_mm[~record.gaze_valid]).all()
    assert np.isfinite(record.gaze_x_mm[record.gaze_valid]).all()
    assert record.gaze_t_s[-1] > record.events[-1][0]


def test_the_events_replay_under_the_rules_and_finish_the_task(record: TrialRecord) -> None:
    task = BlockCopyTask(record.objects, t0_s=0.0, gripper_s=0.0)
    actions = Counter(action for _, action, _, _ in record.events)
    assert set(actions) <= {"pick", "place", "reject"}
    assert actions["place"] == paper.TO_COMPLETE
    assert actions["pick"] == actions["place"] + actions["reject"]
    times = [t for t, *_ in record.events]
    assert all(b - a >= paper.GRIPPER_S for a, b in itertools.pairwise(times)), "the gripper's 1.3 s"
    for t, action, obj, piece in record.events:
        if action == "pick":
            assert obj == piece
            task.apply(t, "pick", obj)
        else:
            target, held = task.object(obj), task.object(piece)
            want = action == "place"
            while held.kind == target.kind and (task.held_orientation == target.orientation) != want:
                task.apply(t, "rotate")
            assert task.apply(t, "place", obj, piece)[0].action == action
    assert task.done


def test_same_arguments_same_trial_bit_for_bit() -> None:
    a = simulate_trial(SimParams(preset="realistic"), participant=1, trial=2, seed=5)
    b = simulate_trial(SimParams(preset="realistic"), participant=1, trial=2, seed=5)
    assert a.events == b.events and a.objects == b.objects
    for name in ("gaze_t_s", "gaze_x_mm", "gaze_y_mm", "gaze_valid"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    c = simulate_trial(SimParams(preset="realistic"), participant=1, trial=3, seed=5)
    assert c.events != a.events and c.objects != a.objects


def test_other_rates() -> None:
    slow = run_trial(SimParams(rate_hz=75), participant=1, trial=1, seed=0)
    fast = run_trial(SimParams(rate_hz=1200), participant=1, trial=1, seed=0)
    assert fast.record.events == slow.record.events, "the rate changes the tracker, not the person"
    duration = fast.record.gaze_t_s[-1] - fast.record.gaze_t_s[0]
    assert fast.record.gaze_t_s.size == pytest.approx(duration * 1200, rel=0.01)


def test_bad_indices_are_refused() -> None:
    with pytest.raises(ValueError, match=">= 0"):
        simulate_trial(SimParams(), participant=-1, trial=1, seed=0)
