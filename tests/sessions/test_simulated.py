"""Simulated studies become valid session folders that record their source."""

from __future__ import annotations

from pathlib import Path

from gazeintent.sessions import episodes, load_session
from gazeintent.sessions.simulated import simulate_study
from gazeintent.sim import SimParams


def test_simulated_trial_is_a_valid_session_with_19_placements(tmp_path: Path) -> None:
    folders = simulate_study(tmp_path, SimParams(preset="lab"), participants=1, trials=1, seed=4)
    s = load_session(folders[0])
    assert s.extra["source"]["preset"] == "lab"
    places = [e for e in episodes(s) if e.outcome == "place"]
    assert len(places) == 19
