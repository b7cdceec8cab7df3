"""What every node shares: a thread, an inbox on the bus, a liveliness token and counters.

A node's thread drains its inbox (messages decoded and dispatched to its handlers) and calls
:meth:`Node.tick` at least every ``tick_s``. Handlers and ticks run on that thread only, so a
node's state needs no locks; Zenoh's own threads only enqueue.
"""

from __future__ import annotations

import logging
import threading
import time
from typing import Any

from gazeintent.bus.session import Bus, Inbox

__all__ = ["Node"]


class Node:
    """Base of the five node kinds.

    :param kind: the node kind (``gaze``, ``task``, ``predictor``, ``behaviour``, ``actuator``); also
        the node id used as message ``source`` and in ``health/<kind>``.
    :param bus: the bus this node talks on.
    :param tick_s: longest wait between two calls of :meth:`tick` (s).
    """

    kind = "node"

    def __init__(self, bus: Bus, *, tick_s: float = 0.05) -> None:
        self.bus = bus
        self.inbox = Inbox(bus)
        self.tick_s = tick_s
        self.log = logging.getLogger(f"gazeintent.nodes.{self.kind}")
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.errors = 0
        self.plugin_name = ""

    # -- lifecycle ------------------------------------------------------------------------------

    def setup(self) -> None:
        """Declare publishers and subscriptions (called on the caller's thread, before start)."""

    def tick(self, now: float) -> None:
        """Periodic work (s, wall clock), on the node's thread."""

    def teardown(self) -> None:
        """Last work on the node's thread after it was asked to stop (e.g. crouch, close a driver)."""

    def start(self) -> None:
        """Set up, declare the liveliness token and start the node's thread."""
        self.setup()
        self.bus.declare_health(self.kind)
        self._thread = threading.Thread(target=self._loop, name=f"gazeintent-{self.kind}", daemon=True)
        self._thread.start()

    def request_stop(self) -> None:
        """Ask the node's thread to finish (returns at once)."""
        self._stop.set()
        self.inbox.wake()

    def join(self, timeout_s: float) -> bool:
        """Wait for the thread; True when it ended within ``timeout_s``."""
        if self._thread is None:
            return True
        self._thread.join(timeout_s)
        return not self._thread.is_alive()

    @property
    def running(self) -> bool:
        """True while the node's thread runs."""
        return self._thread is not None and self._thread.is_alive()

    def _loop(self) -> None:
        next_tick = time.time()
        while not self._stop.is_set():
            try:
                self.inbox.drain(max(0.0, min(self.tick_s, next_tick - time.time())))
                now = time.time()
                if now >= next_tick:
                    next_tick = now + self.tick_s
                    self.tick(now)
            except Exception:
                # a handler's bug must not take the node down; it is counted and logged
                self.errors += 1
                self.log.exception("%s node: error while handling a message or tick; going on", self.kind)
                time.sleep(0.01)
        try:
            self.teardown()
        except Exception:
            self.errors += 1
            self.log.exception("%s node: error during shutdown", self.kind)

    # -- reporting ------------------------------------------------------------------------------

    def stats(self) -> dict[str, Any]:
        """The node's counters for the end-of-run summary."""
        return {"errors": self.errors}
