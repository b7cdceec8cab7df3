"""Motor driver ``mock`` (the default): simulated servos with a first-order response, and real safety.

The present angles follow the goal sent on each tick with time constant ``time_constant_s``:
``q += (goal - q) · (1 - exp(-dt / τ))``; with torque off they stay where they are. Every command
goes through the same :class:`~gazeintent.plugins.actuators.driver_safety.SafetyGovernor` as the
Dynamixel driver (limits, per-tick velocity limit, watchdog → crouch → torque off), so tests of the
actuator node mean something without hardware. The commands received are recorded in
:attr:`MockDriver.commands` (the last ``record`` of them) with their clock time.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import numpy.typing as npt
from pydantic import Field

from gazeintent.plugins.actuators.driver_safety import DriverFaultError, GuardedDriver, SafetyParams
from gazeintent.roles import JointSpec, PluginContext, PluginParams

__all__ = ["MockDriver"]

FloatArray = npt.NDArray[np.float64]


class MockDriver(GuardedDriver):
    """Simulated servos: first-order response to the governed goal; records the commands."""

    class Params(SafetyParams):
        """Parameters of the ``mock`` driver (config ``[actuator] params``), beside the safety ones.

        :param time_constant_s: first-order time constant of the simulated servos, s.
        :param initial_rad: where the simulated joints start, rad per joint (None: the crouch).
        :param record: how many of the latest commands to keep in ``commands``.
        """

        time_constant_s: float = Field(default=0.05, gt=0.0)
        initial_rad: tuple[float, ...] | None = None
        record: int = Field(default=10_000, ge=0)

    params: Params

    def __init__(self, params: PluginParams, context: PluginContext) -> None:
        super().__init__(params, context)
        self.commands: deque[tuple[float, FloatArray]] = deque(maxlen=self.params.record)
        self.sent_goals: deque[FloatArray] = deque(maxlen=self.params.record)
        self.present = np.zeros(0)
        self.torque_enabled = False
        self._last_s = math.nan
        self._goal: FloatArray = np.zeros(0)
        #: set true to simulate a lost link (every hardware call then fails)
        self.fail_link = False

    def _configure(self, joints: tuple[JointSpec, ...]) -> None:
        if self.params.initial_rad is not None and len(self.params.initial_rad) != len(joints):
            raise ValueError(
                f"mock driver: initial_rad has {len(self.params.initial_rad)} angles "
                f"for {len(joints)} joints "
                f"{[j.name for j in joints]}; give one per joint or leave it out"
            )

    def write(self, q: FloatArray) -> None:
        """Record the command, then hand it to the governor (see :meth:`GuardedDriver.write`)."""
        self.commands.append((self.clock(), np.array(q, dtype=float)))
        super().write(q)

    # -- hardware hooks -------------------------------------------------------------------------

    def _hw_connect(self) -> FloatArray:
        if self.fail_link:
            raise DriverFaultError("mock link is down (fail_link set)")
        if self.present.size == 0:
            gov = self.governor
            start = self.params.initial_rad
            self.present = np.array(start, dtype=float) if start is not None else gov.crouch_rad.copy()
        self._last_s = self.clock()
        return self.present.copy()

    def _hw_torque(self, on: bool, goal: FloatArray) -> None:
        self._advance(None)
        if on:
            self.sent_goals.append(np.array(goal, dtype=float))
            self._goal = np.array(goal, dtype=float)
        self.torque_enabled = on

    def _hw_exchange(self, goal: FloatArray) -> FloatArray:
        if self.fail_link:
            raise DriverFaultError("mock link is down (fail_link set)")
        self._advance(goal)
        self.sent_goals.append(np.array(goal, dtype=float))
        self._goal = np.array(goal, dtype=float)
        return self.present.copy()

    def _hw_read(self) -> FloatArray:
        if self.fail_link:
            raise DriverFaultError("mock link is down (fail_link set)")
        self._advance(None)
        return self.present.copy()

    def _hw_disconnect(self) -> None:
        self.torque_enabled = False

    def _advance(self, goal: FloatArray | None) -> None:
        """Move the simulated joints for the time since the last call (towards the previous goal)."""
        now = self.clock()
        dt = 0.0 if math.isnan(self._last_s) else max(now - self._last_s, 0.0)
        self._last_s = now
        if self.torque_enabled and self._goal.size and dt > 0:
            alpha = 1.0 - math.exp(-dt / self.params.time_constant_s)
            self.present = self.present + (self._goal - self.present) * alpha
