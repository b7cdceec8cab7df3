"""``gazeintent topics echo|hz`` against a running system, connected over tcp/127.0.0.1."""

from __future__ import annotations

import json
import threading
from collections.abc import Iterator

import pytest
import thirdparty_plugins
from bus_fixtures import free_port
from fake_distributions import FakeDist, FakeEntryPoint, install_fake
from typer.testing import CliRunner

from gazeintent.cli.main import app
from gazeintent.cli.topics_cmd import hz_report
from gazeintent.config import load_config
from gazeintent.plugin_host import PluginHost
from gazeintent.runtime import Runtime


@pytest.fixture
def running(monkeypatch: pytest.MonkeyPatch) -> Iterator[str]:
    install_fake(
        monkeypatch, FakeDist(thirdparty_plugins.DISTRIBUTION, [FakeEntryPoint("x", "thirdparty_plugins")])
    )
    monkeypatch.setenv("GAZEINTENT_LOAD_PLUGINS", thirdparty_plugins.DISTRIBUTION)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    config = load_config(
        None,
        [
            f'bus.listen=["{endpoint}"]',
            'run.nodes=["gaze", "task"]',
            "gaze.plugin=fixed",
            "gaze.params.rate_hz=100",
        ],
    )
    runtime = Runtime(config, PluginHost())
    runtime.start()
    stop = threading.Event()
    waiter = threading.Thread(target=runtime.wait, kwargs={"duration_s": 30.0, "stop": stop}, daemon=True)
    waiter.start()
    yield endpoint
    stop.set()
    waiter.join(2.0)
    runtime.stop()


def test_hz_measures_rate_and_jitter(running: str) -> None:
    result = CliRunner().invoke(
        app, ["topics", "hz", "gaze", "--connect", running, "--duration", "1.5", "--nominal", "100", "--json"]
    )
    assert result.exit_code == 0, result.output
    report = json.loads(result.output)
    assert report["key"] == "gaze" and report["count"] > 50
    assert 40 < report["rate_hz"] < 130  # 100 Hz nominal, on a shared machine
    assert report["nominal_hz"] == 100 and report["jitter_ms"] >= 0 and report["invalid"] == 0


def test_echo_prints_json_lines(running: str) -> None:
    result = CliRunner().invoke(
        app, ["topics", "echo", "gaze", "--connect", running, "-n", "3", "--duration", "10"]
    )
    assert result.exit_code == 0, result.output
    lines = [json.loads(line) for line in result.output.splitlines()]
    assert len(lines) == 3 and all(m["header"]["schema"] == "gazeintent.GazeSample/1" for m in lines)
    late = CliRunner().invoke(
        app, ["topics", "echo", "task/state", "--connect", running, "-n", "1", "--duration", "10"]
    )
    assert json.loads(late.output)["phase"] == "pick"  # the latched state arrives without a new publication


def test_unknown_topic_is_named() -> None:
    result = CliRunner().invoke(app, ["topics", "hz", "nonsense"])
    assert result.exit_code == 2 and "known topics" in result.output


def test_hz_report_counts_from_arrival_times() -> None:
    report = hz_report([0.0, 0.01, 0.02, 0.04], 100.0, dropped=2, invalid=1)
    assert report["count"] == 4 and report["rate_hz"] == pytest.approx(75.0)
    assert report["interval_p50_ms"] == pytest.approx(10.0)
    assert report["jitter_ms"] == pytest.approx(1e3 * ((0 + 0 + 0.01**2) / 3) ** 0.5)
    assert (report["dropped"], report["invalid"]) == (2, 1)
