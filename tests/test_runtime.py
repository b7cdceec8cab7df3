"""The runtime with a third-party distribution's plugins selected by config, on a real Zenoh session."""

from __future__ import annotations

import threading

import pytest
import thirdparty_plugins
from fake_distributions import FakeDist, FakeEntryPoint, install_fake

from gazeintent.config import load_config
from gazeintent.plugin_host import PluginError, PluginHost
from gazeintent.runtime import Runtime

NODES = '["task", "behaviour", "predictor", "gaze"]'


@pytest.fixture
def extras(monkeypatch: pytest.MonkeyPatch) -> PluginHost:
    install_fake(
        monkeypatch,
        FakeDist(thirdparty_plugins.DISTRIBUTION, [FakeEntryPoint("extras", "thirdparty_plugins")]),
    )
    monkeypatch.setenv("GAZEINTENT_LOAD_PLUGINS", thirdparty_plugins.DISTRIBUTION)
    return PluginHost()


def test_third_party_plugins_run_when_selected_by_config(extras: PluginHost) -> None:
    thirdparty_plugins.calls.clear()
    config = load_config(
        None,
        [f"run.nodes={NODES}", "gaze.plugin=fixed", "gaze.params.rate_hz=200", "predictor.plugin=uniform"],
    )
    runtime = Runtime(config, extras)
    runtime.start()
    try:
        ended = runtime.wait(duration_s=1.0, stop=threading.Event())
    finally:
        runtime.stop()
    summary = runtime.summary(ended)
    assert ended == "duration"
    assert not any(node.running for node in runtime.nodes.values())  # every node thread ended
    assert summary["plugins"] == {
        "task": "block-copy",
        "behaviour": "follow",
        "predictor": "uniform",
        "gaze": "fixed",
    }
    assert summary["samples"] > 50 and summary["intents"] > 50
    # uniform P = 1/n_candidates < threshold: crouch until the 1.3 s decision time (not reached in 1 s)
    assert summary["goals"] >= 1
    assert summary["stats"]["behaviour"]["by_reason"].get("target/threshold", 0) == 0
    assert summary["invalid"] == {} and summary["node_errors"] == {
        "task": 0,
        "behaviour": 0,
        "predictor": 0,
        "gaze": 0,
    }
    assert thirdparty_plugins.calls[0] == "configured"
    assert "started gaze fixed" in thirdparty_plugins.calls and "stopped task" in thirdparty_plugins.calls


def test_unknown_plugin_stops_start_up_before_the_bus_opens(extras: PluginHost) -> None:
    config = load_config(None, [f"run.nodes={NODES}", "gaze.plugin=fixed", "predictor.plugin=psychic"])
    runtime = Runtime(config, extras)
    with pytest.raises(PluginError, match=r"available predictor plugins: .*uniform"):
        runtime.start()
    assert runtime.bus is None


def test_bad_plugin_param_names_the_key_and_leaves_nothing_running(extras: PluginHost) -> None:
    config = load_config(
        None, [f"run.nodes={NODES}", "gaze.plugin=fixed", "gaze.params.rate=5", "predictor.plugin=uniform"]
    )
    runtime = Runtime(config, extras)
    with pytest.raises(PluginError, match=r"\[gaze\] params.*\n  rate: unknown key"):
        runtime.start()
    assert all(not n.running for n in runtime.nodes.values())


def test_a_signal_like_stop_ends_the_wait_before_the_duration(extras: PluginHost) -> None:
    config = load_config(None, ['run.nodes=["gaze", "task"]', "gaze.plugin=fixed"])
    runtime = Runtime(config, extras)
    runtime.start()
    stop = threading.Event()
    threading.Timer(0.3, stop.set).start()
    try:
        assert runtime.wait(duration_s=30.0, stop=stop) == "stopped"
    finally:
        runtime.stop()
    assert not any(node.running for node in runtime.nodes.values())
