"""The ``pupil`` gaze source against Pupil Capture's network protocol on loopback."""

from __future__ import annotations

import math

from bus_fixtures import wait_for
from gaze_recorder import run_source
from pupil_capture import FakePupilCapture

from gazeintent.frames import SurfacePose
from gazeintent.plugins.gaze.pupil import PupilGaze, PupilParams
from gazeintent.roles import PluginContext


def test_surface_gaze_becomes_surface_mm_and_silence_reconnects() -> None:
    capture = FakePupilCapture()
    params = PupilParams(port=capture.remote_port, surface_name="task", timeout_s=0.5)
    source = PupilGaze(params, PluginContext(node="gaze", surface=SurfacePose(size_mm=(800.0, 400.0))))
    out, stop, thread = run_source(source)
    try:
        good = {"norm_pos": [0.5, 0.75], "confidence": 0.9, "on_surf": True, "timestamp": 1234.5}
        off = {"norm_pos": [1.4, 0.2], "confidence": 0.95, "on_surf": False, "timestamp": 1234.6}
        unsure = {"norm_pos": [0.5, 0.5], "confidence": 0.2, "on_surf": True, "timestamp": 1234.7}

        def send() -> bool:
            capture.publish("task", [good, off, unsure])
            capture.publish("other", [good])  # another surface: not subscribed
            return len(out.samples) >= 3

        assert wait_for(send, 10.0, poll_s=0.05)
        first, second, third = out.samples[:3]
        assert (first["x_mm"], first["y_mm"], first["valid"], first["t_device"]) == (
            400.0,
            100.0,
            True,
            1234.5,
        )
        assert not second["valid"] and math.isnan(second["x_mm"])
        assert not third["valid"] and third["confidence"] == 0.2
        assert len(out.samples) % 3 == 0  # surface "other" never arrives
        assert capture.requests and capture.requests[0] == "SUB_PORT"
        # Pupil Capture goes quiet: the source reconnects through Pupil Remote
        assert wait_for(lambda: source.reconnects >= 1, 5.0)
        assert wait_for(lambda: len(capture.requests) >= 2, 5.0)
    finally:
        stop.set()
        thread.join(5.0)
        capture.close()
    assert not thread.is_alive()


def test_unreachable_capture_keeps_trying_and_stops_on_request() -> None:
    from bus_fixtures import free_port

    source = PupilGaze(PupilParams(port=free_port(), timeout_s=0.2), PluginContext(node="gaze"))
    out, stop, thread = run_source(source)
    stop.set()
    thread.join(3.0)
    assert not thread.is_alive() and out.samples == []
