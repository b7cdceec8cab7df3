"""``gazeintent simulate-sessions`` through the real CLI."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from gazeintent.cli.main import app
from gazeintent.sessions import load_dataset

runner = CliRunner()


def test_simulate_sessions_writes_a_loadable_seeded_dataset(tmp_path: Path) -> None:
    opts = ["--participants", "2", "--trials", "1", "--seed", "3", "--json"]
    result = runner.invoke(app, ["simulate-sessions", str(tmp_path / "a"), *opts])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["sessions"] == 2 and summary["preset"] == "lab"
    assert summary["episodes"]["pick"] >= 38  # 19 pieces per trial (plus re-picks after rejects)
    sessions = load_dataset(tmp_path / "a")
    assert sessions[0].extra["source"] == {"simulator": "gazeintent.sim", "preset": "lab", "seed": 3}
    again = runner.invoke(app, ["simulate-sessions", str(tmp_path / "b"), *opts])
    assert again.exit_code == 0  # the same seed gives the same sessions, byte for byte
    a = (tmp_path / "a" / "p01" / "trial1" / "gaze.csv").read_bytes()
    assert a == (tmp_path / "b" / "p01" / "trial1" / "gaze.csv").read_bytes()


def test_other_rate_and_preset(tmp_path: Path) -> None:
    result = runner.invoke(
        app,
        [
            "simulate-sessions",
            str(tmp_path),
            "--participants",
            "1",
            "--trials",
            "1",
            "--preset",
            "realistic",
            "--rate-hz",
            "120",
        ],
    )
    assert result.exit_code == 0, result.output
    assert load_dataset(tmp_path)[0].gaze_rate_hz == 120.0


def test_bad_input_is_a_clean_error(tmp_path: Path) -> None:
    result = runner.invoke(app, ["simulate-sessions", str(tmp_path), "--preset", "moon"])
    assert result.exit_code == 2
    assert "choose lab or realistic" in result.output
    runner.invoke(app, ["simulate-sessions", str(tmp_path / "x"), "--participants", "1", "--trials", "1"])
    again = runner.invoke(
        app, ["simulate-sessions", str(tmp_path / "x"), "--participants", "1", "--trials", "1"]
    )
    assert again.exit_code == 2 and "exists already" in again.output
