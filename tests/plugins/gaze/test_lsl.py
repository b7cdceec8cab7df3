"""The ``lsl`` gaze source against a real LSL outlet on this machine (liblsl, machine-only discovery)."""

from __future__ import annotations

import math
import uuid

import pylsl
import pytest
from bus_fixtures import wait_for
from gaze_recorder import run_source
from pydantic import ValidationError

from gazeintent.frames import SurfacePose
from gazeintent.plugins.gaze.lsl import LslGaze, LslParams
from gazeintent.roles import PluginContext


def _outlet(name: str) -> pylsl.StreamOutlet:
    info = pylsl.StreamInfo(name, "Gaze", 3, 120, pylsl.cf_double64, f"test-{name}")
    return pylsl.StreamOutlet(info)


def test_samples_arrive_in_surface_mm_with_the_stream_clock_and_loss_is_survived() -> None:
    name = f"gaze-{uuid.uuid4().hex[:8]}"
    outlet = _outlet(name)
    params = LslParams(stream_name=name, valid_channel=2, resolve_timeout_s=0.3)
    source = LslGaze(params, PluginContext(node="gaze", surface=SurfacePose(size_mm=(800.0, 400.0))))
    out, stop, thread = run_source(source)
    try:
        assert wait_for(lambda: source.connected, 10.0)
        stamp = pylsl.local_clock()
        outlet.push_sample([0.5, 0.25, 1.0], stamp)
        outlet.push_sample([0.1, 0.1, 0.0], stamp + 0.01)
        assert wait_for(lambda: len(out.samples) >= 2, 10.0)
        first, lost = out.samples[0], out.samples[1]
        assert (first["x_mm"], first["y_mm"], first["valid"]) == (400.0, 100.0, True)
        assert first["t_device"] == pytest.approx(stamp, abs=1e-6)
        assert not lost["valid"] and math.isnan(lost["x_mm"])
        # the tracker disappears: the source says so, and picks the stream up again when it returns
        del outlet
        assert wait_for(lambda: source.losses >= 1, 15.0)
        outlet2 = _outlet(name)
        assert wait_for(lambda: source.connected, 15.0)
        outlet2.push_sample([0.0, 1.0, 1.0])
        assert wait_for(lambda: len(out.samples) >= 3, 10.0)
        assert out.samples[-1]["y_mm"] == 400.0
    finally:
        stop.set()
        thread.join(5.0)
    assert not thread.is_alive()


def test_px_units_need_the_screen_size() -> None:
    with pytest.raises(ValidationError, match="screen_px"):
        LslParams(units="px")
