"""Gaze source ``tobii``: Tobii Pro screen-based trackers through the Tobii Pro SDK (optional extra).

Install with ``pip install 'gazeintent[tobii]'`` (the vendor's ``tobii-research`` package). The
tracker's *display area* must be calibrated to the task screen (Tobii Pro Eye Tracker Manager), so
``gaze_point_on_display_area`` (0..1, origin top-left) maps onto the surface. Both eyes are averaged
when both are valid; ``device_time_stamp`` (µs, the tracker's clock) becomes ``t_device`` in s. A
lost connection is reported through the SDK's notifications and logged; the SDK reconnects.
"""

from __future__ import annotations

import math
from threading import Event
from typing import Any

from gazeintent.plugins.gaze.surface_mapping import to_surface_mm
from gazeintent.roles import GazeOutput, GazeSource, PluginContext, PluginParams

__all__ = ["TobiiGaze", "TobiiParams", "gaze_from_tobii"]

INSTALL_HINT = "the tobii gaze source needs the Tobii Pro SDK: pip install 'gazeintent[tobii]'"


class TobiiParams(PluginParams):
    """Which tracker to use.

    :param address: the tracker's address (e.g. ``tet-tcp://10.0.0.5``); None: the first one found.
    :param serial: pick the tracker with this serial number instead.
    """

    address: str | None = None
    serial: str | None = None


def gaze_from_tobii(data: dict[str, Any], surface_mm: tuple[float, float]) -> dict[str, Any]:
    """Turn one Tobii SDK gaze-data dictionary into GazeSample fields.

    :param data: the SDK's ``as_dictionary=True`` gaze data (``left_gaze_point_on_display_area``,
        ``left_gaze_point_validity``, the same for right, ``device_time_stamp`` in µs).
    :param surface_mm: surface width and height, mm.
    :returns: keyword arguments of :meth:`GazeOutput.gaze`.
    """
    points = []
    eyes = []
    for eye in ("left", "right"):
        if data.get(f"{eye}_gaze_point_validity"):
            px, py = data[f"{eye}_gaze_point_on_display_area"]
            if math.isfinite(px) and math.isfinite(py):
                points.append((px, py))
                eyes.append(eye)
    t_device = float(data["device_time_stamp"]) / 1e6
    if not points:
        return {
            "t_device": t_device,
            "x_mm": math.nan,
            "y_mm": math.nan,
            "valid": False,
            "confidence": 0.0,
            "eye": "both",
        }
    nx = sum(p[0] for p in points) / len(points)
    ny = sum(p[1] for p in points) / len(points)
    x_mm, y_mm = to_surface_mm(nx, ny, units="normalized", surface_mm=surface_mm)
    eye = eyes[0] if len(eyes) == 1 else "both"
    return {
        "t_device": t_device,
        "x_mm": x_mm,
        "y_mm": y_mm,
        "valid": True,
        "confidence": len(points) / 2,
        "eye": eye,
    }


class TobiiGaze(GazeSource):
    """Gaze from a Tobii Pro screen-based eye tracker (needs the optional tobii extra)."""

    Params = TobiiParams

    def __init__(self, params: PluginParams, context: PluginContext) -> None:
        super().__init__(params, context)
        assert isinstance(params, TobiiParams)
        self.p = params
        self.samples = 0
        self.connection_losses = 0

    def _tracker(self, tr: Any) -> Any:
        if self.p.address:
            return tr.EyeTracker(self.p.address)
        trackers = tr.find_all_eyetrackers()
        if self.p.serial:
            trackers = [t for t in trackers if t.serial_number == self.p.serial]
        if not trackers:
            which = f"serial {self.p.serial}" if self.p.serial else "any"
            raise RuntimeError(
                f"no Tobii eye tracker found ({which}); check the cable/network and Eye Tracker Manager"
            )
        return trackers[0]

    def run(self, out: GazeOutput, stop: Event) -> None:
        """Subscribe to the tracker's gaze data until ``stop``; the SDK calls back on its own thread."""
        try:
            import tobii_research as tr
        except ImportError:
            raise RuntimeError(INSTALL_HINT) from None
        tracker = self._tracker(tr)
        surface = self.context.surface.size_mm

        def on_gaze(data: dict[str, Any]) -> None:
            self.samples += 1
            out.gaze(**gaze_from_tobii(data, surface))

        def on_lost(_: Any) -> None:
            self.connection_losses += 1
            self.context.log.warning(
                "Tobii tracker %s: connection lost; the SDK is reconnecting", tracker.serial_number
            )

        tracker.subscribe_to(tr.EYETRACKER_NOTIFICATION_CONNECTION_LOST, on_lost, as_dictionary=True)
        tracker.subscribe_to(tr.EYETRACKER_GAZE_DATA, on_gaze, as_dictionary=True)
        try:
            stop.wait()
        finally:
            tracker.unsubscribe_from(tr.EYETRACKER_GAZE_DATA, on_gaze)
            tracker.unsubscribe_from(tr.EYETRACKER_NOTIFICATION_CONNECTION_LOST, on_lost)

    def stats(self) -> dict[str, float | int | str]:
        return {"samples": self.samples, "connection_losses": self.connection_losses}
