"""Helpers for bus tests: free loopback ports, two peers on tcp/127.0.0.1, waiting for a condition."""

from __future__ import annotations

import socket
import time
from collections.abc import Callable

from gazeintent.bus.session import Bus
from gazeintent.config import BusConfig

__all__ = ["free_port", "peer_pair", "wait_for"]


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def peer_pair(namespace: str = "gazeintent/test") -> tuple[Bus, Bus, str]:
    """Two peers, the first listening on a loopback port and the second connected to it.

    Multicast scouting is off, so nothing leaves the machine. Returns (listener, connector, endpoint).
    """
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    a = Bus(BusConfig(namespace=namespace, listen=(endpoint,)))
    b = Bus(BusConfig(namespace=namespace, connect=(endpoint,)))
    return a, b, endpoint


def wait_for(condition: Callable[[], bool], timeout_s: float = 5.0, poll_s: float = 0.01) -> bool:
    """Poll ``condition`` until it is true or ``timeout_s`` passed; returns its last value."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(poll_s)
    return condition()
