"""Gaze source ``pupil``: Pupil Labs' Pupil Capture, through its network API (Pupil Remote).

Pupil Capture maps gaze onto a marker-tracked *surface* (define one named like ``surface_name``
around the task screen). The source asks Pupil Remote (a ZeroMQ REQ socket, default port 50020)
for its SUB port, subscribes to ``surfaces.<surface_name>`` and publishes every
``gaze_on_surfaces`` entry: ``norm_pos`` (0..1, origin bottom-left) becomes surface mm, the
entry's ``timestamp`` (Pupil time, s) becomes ``t_device``. Gaze off the surface or below
``min_confidence`` is published as lost. When Pupil Capture goes quiet for ``timeout_s`` the
source says so and reconnects.
"""

from __future__ import annotations

import math
from threading import Event
from typing import Any

import msgpack
import zmq
from pydantic import Field

from gazeintent.plugins.gaze.surface_mapping import to_surface_mm
from gazeintent.roles import GazeOutput, GazeSource, PluginContext, PluginParams

__all__ = ["PupilGaze", "PupilParams"]


class PupilParams(PluginParams):
    """Where Pupil Capture runs and which surface to read.

    :param host: the Pupil Capture machine.
    :param port: Pupil Remote's port.
    :param surface_name: the surface defined around the task screen in Pupil Capture.
    :param min_confidence: gaze below this confidence (0..1) is published as lost.
    :param timeout_s: silence after which the source reconnects (s).
    """

    host: str = "127.0.0.1"
    port: int = Field(default=50020, gt=0, lt=65536)
    surface_name: str = "task"
    min_confidence: float = Field(default=0.6, ge=0.0, le=1.0)
    timeout_s: float = Field(default=2.0, gt=0)


class PupilGaze(GazeSource):
    """Gaze on a surface from Pupil Labs' Pupil Capture (network API)."""

    Params = PupilParams

    def __init__(self, params: PluginParams, context: PluginContext) -> None:
        super().__init__(params, context)
        assert isinstance(params, PupilParams)
        self.p = params
        self.samples = 0
        self.reconnects = 0

    def _sub_port(self, ctx: zmq.Context[Any]) -> str | None:
        remote = ctx.socket(zmq.REQ)
        remote.setsockopt(zmq.LINGER, 0)
        remote.setsockopt(zmq.RCVTIMEO, int(self.p.timeout_s * 1000))
        try:
            remote.connect(f"tcp://{self.p.host}:{self.p.port}")
            remote.send_string("SUB_PORT")
            return str(remote.recv_string())
        except zmq.Again:
            return None
        finally:
            remote.close()

    def run(self, out: GazeOutput, stop: Event) -> None:
        """Connect to Pupil Remote, then publish surface gaze until ``stop``; reconnect on silence."""
        ctx: zmq.Context[Any] = zmq.Context.instance()
        where = f"{self.p.host}:{self.p.port}"
        while not stop.is_set():
            port = self._sub_port(ctx)
            if port is None:
                self.context.log.warning(
                    "Pupil Remote at %s does not answer; is Pupil Capture running? retrying", where
                )
                continue
            sub = ctx.socket(zmq.SUB)
            sub.setsockopt(zmq.LINGER, 0)
            sub.connect(f"tcp://{self.p.host}:{port}")
            sub.subscribe(f"surfaces.{self.p.surface_name}")
            poller = zmq.Poller()
            poller.register(sub, zmq.POLLIN)
            silent_ms = 0.0
            try:
                while not stop.is_set():
                    if not poller.poll(50):
                        silent_ms += 50
                        if silent_ms >= self.p.timeout_s * 1000:
                            self.reconnects += 1
                            self.context.log.warning(
                                "no surface gaze from Pupil Capture at %s for %.1f s; reconnecting",
                                where,
                                self.p.timeout_s,
                            )
                            break
                        continue
                    silent_ms = 0.0
                    _topic, payload, *_frames = sub.recv_multipart()
                    self.emit(out, msgpack.unpackb(payload))
            finally:
                sub.close()

    def emit(self, out: GazeOutput, message: dict[str, Any]) -> int:
        """Publish the ``gaze_on_surfaces`` entries of one surface message; returns how many."""
        sent = 0
        for g in message.get("gaze_on_surfaces", ()):
            norm = g.get("norm_pos") or (math.nan, math.nan)
            confidence = float(g.get("confidence", 0.0))
            valid = bool(g.get("on_surf", False)) and confidence >= self.p.min_confidence
            x_mm, y_mm = to_surface_mm(
                float(norm[0]),
                float(norm[1]),
                units="normalized_y_up",
                surface_mm=self.context.surface.size_mm,
            )
            valid = valid and math.isfinite(x_mm)
            if not valid:
                x_mm = y_mm = math.nan
            out.gaze(
                t_device=float(g["timestamp"]),
                x_mm=x_mm,
                y_mm=y_mm,
                valid=valid,
                confidence=min(1.0, max(0.0, confidence)),
                eye="both",
            )
            sent += 1
        self.samples += sent
        return sent

    def stats(self) -> dict[str, float | int | str]:
        return {"samples": self.samples, "reconnects": self.reconnects}
