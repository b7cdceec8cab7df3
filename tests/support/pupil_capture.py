"""A stand-in for Pupil Capture's network API on loopback: Pupil Remote (REQ/REP) and its PUB socket.

It speaks the real protocol: ``SUB_PORT`` on the remote socket answers the publisher's port; the
publisher sends two-frame messages, the topic (``surfaces.<name>``) and a msgpack payload.
"""

from __future__ import annotations

import threading
from typing import Any

import msgpack
import zmq

__all__ = ["FakePupilCapture"]


class FakePupilCapture:
    """Pupil Remote on ``remote_port`` and a publisher; ``publish`` sends one surface message."""

    def __init__(self) -> None:
        self.ctx: zmq.Context[Any] = zmq.Context()
        self.pub = self.ctx.socket(zmq.PUB)
        self.pub_port = self.pub.bind_to_random_port("tcp://127.0.0.1")
        self.rep = self.ctx.socket(zmq.REP)
        self.remote_port = self.rep.bind_to_random_port("tcp://127.0.0.1")
        self.requests: list[str] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        poller = zmq.Poller()
        poller.register(self.rep, zmq.POLLIN)
        while not self._stop.is_set():
            if poller.poll(20):
                request = self.rep.recv_string()
                self.requests.append(request)
                self.rep.send_string(str(self.pub_port) if request == "SUB_PORT" else "unknown request")

    def publish(self, surface: str, gaze: list[dict[str, Any]]) -> None:
        payload = {"topic": f"surfaces.{surface}", "name": surface, "gaze_on_surfaces": gaze}
        self.pub.send_multipart([f"surfaces.{surface}".encode(), msgpack.packb(payload)])

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2.0)
        self.pub.close(0)
        self.rep.close(0)
        self.ctx.term()
