"""Helpers for bus tests: free loopback ports, two peers on tcp/127.0.0.1, waiting for a condition."""

from __future__ import annotations

import socket
import time
from collections.abc import Callable

from gazeintent.bus.session import Bus, Inbox
from gazeintent.config import BusConfig

__all__ = ["drain_until", "free_port", "peer_pair", "repeat_until", "wait_for"]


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


def drain_until(inbox: Inbox, condition: Callable[[], bool], timeout_s: float = 5.0) -> bool:
    """Drain ``inbox`` (dispatching to its handlers) until ``condition`` holds or ``timeout_s`` passed."""
    return wait_for(lambda: inbox.drain(0.02) >= 0 and condition(), timeout_s)


def repeat_until(action: Callable[[], object], condition: Callable[[], bool], timeout_s: float = 5.0) -> bool:
    """Do ``action`` then check ``condition``, again and again (e.g. until a new link carries traffic)."""

    def step() -> bool:
        action()
        return condition()

    return wait_for(step, timeout_s)
