"""Gaze source ``lsl``: a gaze stream on Lab Streaming Layer (many trackers and lab tools publish one).

The source resolves a stream by name or type, pulls samples in chunks and publishes them with the
LSL time stamp as ``t_device`` (the stream's own clock, never overwritten). When the stream goes
away (the tracker PC stops, a cable is pulled) it says so in the log, counts the loss, and keeps
trying to resolve it again until it comes back or the node stops.

LSL finds streams by multicast. To keep discovery on one machine (tests, a single-PC rig), point
``LSLAPICFG`` at a config with ``[multicast] ResolveScope = machine``.
"""

from __future__ import annotations

import math
from threading import Event
from typing import Literal

from pydantic import Field, model_validator

from gazeintent.plugins.gaze.surface_mapping import Units, to_surface_mm
from gazeintent.roles import GazeOutput, GazeSource, PluginContext, PluginParams

__all__ = ["LslGaze", "LslParams"]


class LslParams(PluginParams):
    """Which LSL stream to read and how its channels map to gaze.

    :param stream_name: the stream's name (None: any stream of ``stream_type``).
    :param stream_type: the stream's content type (LSL convention: ``"Gaze"``).
    :param x_channel: channel index of the horizontal gaze coordinate.
    :param y_channel: channel index of the vertical gaze coordinate.
    :param valid_channel: channel index of a validity flag (> 0.5: valid); None: valid when finite.
    :param confidence_channel: channel index of a 0..1 confidence; None: 1.
    :param units: units of x and y (see :func:`to_surface_mm`).
    :param screen_px: screen size in pixels when ``units`` is ``px``.
    :param resolve_timeout_s: how long one attempt to find the stream waits (s).
    :param eye: which eye the stream reports.
    """

    stream_name: str | None = None
    stream_type: str = "Gaze"
    x_channel: int = Field(default=0, ge=0)
    y_channel: int = Field(default=1, ge=0)
    valid_channel: int | None = Field(default=None, ge=0)
    confidence_channel: int | None = Field(default=None, ge=0)
    units: Units = "normalized"
    screen_px: tuple[int, int] | None = None
    resolve_timeout_s: float = Field(default=1.0, gt=0)
    eye: Literal["left", "right", "both"] = "both"

    @model_validator(mode="after")
    def _px_needs_screen(self) -> LslParams:
        if self.units == "px" and self.screen_px is None:
            raise ValueError("units 'px' need screen_px = [width, height]")
        return self


class LslGaze(GazeSource):
    """Gaze from a Lab Streaming Layer stream (any tracker with an LSL outlet)."""

    Params = LslParams

    def __init__(self, params: PluginParams, context: PluginContext) -> None:
        super().__init__(params, context)
        assert isinstance(params, LslParams)
        self.p = params
        self.samples = 0
        self.losses = 0
        self.connected = False

    def _resolve(self) -> object | None:
        import pylsl

        prop, value = ("name", self.p.stream_name) if self.p.stream_name else ("type", self.p.stream_type)
        found = pylsl.resolve_byprop(prop, value, timeout=self.p.resolve_timeout_s)
        return found[0] if found else None

    def run(self, out: GazeOutput, stop: Event) -> None:
        """Resolve the stream, pull samples until ``stop``; re-resolve whenever it is lost."""
        import pylsl
        from pylsl.util import LostError, TimeoutError

        wanted = self.p.stream_name or f"type={self.p.stream_type}"
        waiting_logged = False
        while not stop.is_set():
            info = self._resolve()
            if info is None:
                if not waiting_logged:
                    self.context.log.warning("LSL gaze stream %s not found; still looking", wanted)
                    waiting_logged = True
                continue
            inlet = pylsl.StreamInlet(info, max_buflen=2, recover=False)
            try:
                inlet.open_stream(timeout=self.p.resolve_timeout_s)
                self.connected = True
                self.context.log.info("LSL gaze stream %s connected", wanted)
                waiting_logged = False
                while not stop.is_set():
                    chunk, stamps = inlet.pull_chunk(timeout=0.05)
                    for values, stamp in zip(chunk, stamps, strict=True):
                        self._emit(out, values, stamp)
            except (LostError, TimeoutError) as err:
                self.losses += 1
                self.context.log.warning("LSL gaze stream %s lost (%s); trying to find it again", wanted, err)
            finally:
                self.connected = False
                inlet.close_stream()

    def _emit(self, out: GazeOutput, values: list[float], stamp: float) -> None:
        p = self.p
        try:
            x, y = float(values[p.x_channel]), float(values[p.y_channel])
        except IndexError:
            raise ValueError(
                f"LSL sample has {len(values)} channels; "
                f"x_channel={p.x_channel}, y_channel={p.y_channel} do not fit"
            ) from None
        x_mm, y_mm = to_surface_mm(
            x, y, units=p.units, surface_mm=self.context.surface.size_mm, screen_px=p.screen_px
        )
        valid = math.isfinite(x_mm) and math.isfinite(y_mm)
        if p.valid_channel is not None:
            valid = valid and float(values[p.valid_channel]) > 0.5
        confidence = (
            1.0 if p.confidence_channel is None else min(1.0, max(0.0, float(values[p.confidence_channel])))
        )
        if not valid:
            x_mm = y_mm = math.nan
        self.samples += 1
        out.gaze(t_device=stamp, x_mm=x_mm, y_mm=y_mm, valid=valid, confidence=confidence, eye=p.eye)

    def stats(self) -> dict[str, float | int | str]:
        return {"samples": self.samples, "losses": self.losses}
