"""The ``tobii`` gaze source: SDK gaze data to surface mm, and a clear message without the SDK."""

from __future__ import annotations

import importlib.util
import math
import threading

import pytest
from gaze_recorder import RecordingOutput

from gazeintent.frames import SurfacePose
from gazeintent.plugins.gaze.tobii import INSTALL_HINT, TobiiGaze, TobiiParams, gaze_from_tobii
from gazeintent.roles import PluginContext

SIZE = (800.0, 400.0)


def _data(left: tuple[float, float] | None, right: tuple[float, float] | None) -> dict[str, object]:
    nan = (math.nan, math.nan)
    return {
        "device_time_stamp": 2_500_000,
        "system_time_stamp": 99,
        "left_gaze_point_on_display_area": left or nan,
        "left_gaze_point_validity": int(left is not None),
        "right_gaze_point_on_display_area": right or nan,
        "right_gaze_point_validity": int(right is not None),
    }


def test_both_eyes_are_averaged_one_eye_is_used_none_is_lost() -> None:
    both = gaze_from_tobii(_data((0.4, 0.5), (0.6, 0.5)), SIZE)
    assert (both["x_mm"], both["y_mm"], both["valid"], both["eye"], both["t_device"]) == (
        400.0,
        200.0,
        True,
        "both",
        2.5,
    )
    left = gaze_from_tobii(_data((0.25, 0.25), None), SIZE)
    assert (left["x_mm"], left["eye"], left["confidence"]) == (200.0, "left", 0.5)
    lost = gaze_from_tobii(_data(None, None), SIZE)
    assert not lost["valid"] and math.isnan(lost["x_mm"])


@pytest.mark.skipif(
    importlib.util.find_spec("tobii_research") is not None, reason="the Tobii SDK is installed"
)
def test_without_the_sdk_the_error_says_how_to_install_it() -> None:
    source = TobiiGaze(TobiiParams(), PluginContext(node="gaze", surface=SurfacePose()))
    with pytest.raises(RuntimeError, match=r"gazeintent\[tobii\]"):
        source.run(RecordingOutput(), threading.Event())
    assert "pip install" in INSTALL_HINT
