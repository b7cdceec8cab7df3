"""``gazeintent bench chain`` runs both chains and prints their latencies (no timing is asserted)."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from gazeintent.bench_chain import tail_verdict
from gazeintent.cli.main import app


def test_typed_and_raw_chains_are_measured_side_by_side() -> None:
    result = CliRunner().invoke(
        app,
        [
            "bench",
            "chain",
            "--rates",
            "200",
            "--duration",
            "0.5",
            "--hops",
            "2",
            "--p99-target-us",
            "1000",
            "--json",
        ],
    )
    assert result.exit_code == 0, result.output
    report = json.loads(result.output)
    assert report["hops"] == 2 and report["payload_bytes"] > 100
    (run,) = report["runs"]
    for kind in ("typed", "raw"):
        assert run[kind]["sent"] == 100 and 0 < run[kind]["received"] <= 100
        assert run[kind]["p50_us"] <= run[kind]["p99_us"] <= run[kind]["max_us"]
    assert run["p99_met_by"] in {"figure", "within 1.5x reference", "not met"}


def test_bad_rates_are_refused() -> None:
    result = CliRunner().invoke(app, ["bench", "chain", "--rates", "fast"])
    assert result.exit_code == 2 and "--rates" in result.output


def test_tail_verdict_follows_the_design_rule() -> None:
    assert tail_verdict(800.0, 100.0, 1000.0) == "figure"
    assert tail_verdict(1400.0, 1000.0, 1000.0) == "within 1.5x reference"
    assert tail_verdict(1600.0, 1000.0, 1000.0) == "not met"
    assert tail_verdict(None, 1000.0, 1000.0) == "not met"
