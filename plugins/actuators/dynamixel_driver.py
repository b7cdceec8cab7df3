"""Motor driver ``dynamixel``: XM430-class servos over Protocol 2.0 with the real ``dynamixel_sdk``.

At ``open`` (and after every reconnection) the driver opens ``port`` at ``baudrate``, pings each
servo of ``ids`` (one per joint, URDF order), and with torque off writes the EEPROM: Operating Mode
= position, Min/Max Position Limit = the URDF limits in ticks (the servos' own backstop). It clears
the Bus Watchdog, reads the present positions, writes them as the goals, enables torque, and sets
the Bus Watchdog to ``bus_watchdog_ms`` (the servos stop by themselves if the host goes silent).

The driver runs its own tick thread at ``rate_hz`` (see :mod:`.driver_safety`): each tick one
GroupSyncWrite of Goal Position and one GroupSyncRead of Present Position; every ``poll_every`` ticks
a GroupSyncRead of the block Torque Enable … Bus Watchdog polls Hardware Error Status, the torque
state and a tripped bus watchdog, each reported in ``DriverState.faults`` (and torque goes off).
A silent servo or a lost port fails the tick; ``max_failed_ticks`` in a row and the link counts as
lost: broadcast torque off, close, reopen every ``retry_s``. ``write`` only stores the command.

Angles: ``ticks = 2048 + (direction·q + offset)·4096/2π`` per joint (``offsets_rad``, ``directions``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
from pydantic import Field, field_validator

from gazeintent.plugins.actuators.driver_safety import DriverFaultError, GuardedDriver, SafetyParams
from gazeintent.plugins.actuators.xm430 import (
    ADDR,
    BUS_WATCHDOG_TRIPPED,
    BUS_WATCHDOG_UNIT_MS,
    OPERATING_MODE_POSITION,
    STATUS_BLOCK,
    JointMapping,
    describe_hardware_error,
    signed32,
)
from gazeintent.roles import JointSpec, PluginContext, PluginParams

__all__ = ["DynamixelDriver"]

FloatArray = npt.NDArray[np.float64]

#: baud rates the SDK's PortHandler accepts
SDK_BAUDRATES = (
    9600,
    19200,
    38400,
    57600,
    115200,
    230400,
    460800,
    500000,
    576000,
    921600,
    1000000,
    1152000,
    2000000,
    2500000,
    3000000,
    3500000,
    4000000,
)
BROADCAST_ID = 0xFE
#: status packet error byte: a hardware error is present (see Hardware Error Status)
ALERT_BIT = 0x80


class DynamixelDriver(GuardedDriver):
    """Dynamixel Protocol 2.0 servos (XM430 control table), one per joint, with the shared safety."""

    class Params(SafetyParams):
        """Parameters of the ``dynamixel`` driver (config ``[actuator] params``), beside the safety ones.

        :param port: serial device of the U2D2 (or any Protocol 2.0 bus), e.g. ``/dev/ttyUSB0``.
        :param baudrate: bus baud rate (the servos' Baud Rate register must match).
        :param ids: Dynamixel ID of each joint's servo, URDF joint order.
        :param offsets_rad: per joint, the servo angle (rad) at joint angle 0 beyond tick 2048 (None: 0).
        :param directions: per joint, +1 or -1 when the servo turns against the URDF axis (None: +1).
        :param bus_watchdog_ms: the servos' Bus Watchdog: no packet for this long stops them, ms
            (a multiple of 20, 20 … 2540).
        :param poll_every: poll hardware error status, torque and bus watchdog every this many ticks.
        :param write_position_limits: write the URDF limits into Min/Max Position Limit at start.
        """

        port: str = "/dev/ttyUSB0"
        baudrate: int = 1_000_000
        ids: tuple[int, ...] = (1, 2, 3, 4, 5, 6)
        offsets_rad: tuple[float, ...] | None = None
        directions: tuple[int, ...] | None = None
        bus_watchdog_ms: int = Field(default=100, ge=20, le=2540)
        poll_every: int = Field(default=10, ge=1)
        write_position_limits: bool = True

        @field_validator("baudrate")
        @classmethod
        def _known_baud(cls, v: int) -> int:
            if v not in SDK_BAUDRATES:
                raise ValueError(f"baudrate {v} is not one the Dynamixel SDK supports: {SDK_BAUDRATES}")
            return v

        @field_validator("ids")
        @classmethod
        def _valid_ids(cls, v: tuple[int, ...]) -> tuple[int, ...]:
            if len(set(v)) != len(v) or any(not 0 <= i <= 252 for i in v):
                raise ValueError(f"ids {v} must be distinct Dynamixel IDs in 0 … 252")
            return v

        @field_validator("directions")
        @classmethod
        def _unit_directions(cls, v: tuple[int, ...] | None) -> tuple[int, ...] | None:
            if v is not None and any(d not in (1, -1) for d in v):
                raise ValueError(f"directions {v} must each be +1 or -1")
            return v

        @field_validator("bus_watchdog_ms")
        @classmethod
        def _watchdog_unit(cls, v: int) -> int:
            if v % BUS_WATCHDOG_UNIT_MS:
                raise ValueError(f"bus_watchdog_ms {v} must be a multiple of {BUS_WATCHDOG_UNIT_MS} ms")
            return v

    params: Params

    def __init__(self, params: PluginParams, context: PluginContext) -> None:
        super().__init__(params, context)
        self._mappings: tuple[JointMapping, ...] = ()
        self._names: dict[int, str] = {}
        self._port: Any = None
        self._ph: Any = None
        self._sync_write: Any = None
        self._sync_read: Any = None
        self._status_read: Any = None

    def _configure(self, joints: tuple[JointSpec, ...]) -> None:
        p = self.params
        n = len(joints)
        names = [j.name for j in joints]
        for key, value in (("ids", p.ids), ("offsets_rad", p.offsets_rad), ("directions", p.directions)):
            if value is not None and len(value) != n:
                raise ValueError(
                    f"dynamixel driver: {key} has {len(value)} entries for {n} joints {names}; "
                    f"set actuator.params.{key} to one per joint in URDF order"
                )
        offsets = p.offsets_rad or (0.0,) * n
        directions = p.directions or (1,) * n
        self._mappings = tuple(
            JointMapping(servo_id=i, offset_rad=o, direction=d)
            for i, o, d in zip(p.ids, offsets, directions, strict=True)
        )
        self._names = {m.servo_id: name for m, name in zip(self._mappings, names, strict=True)}

    def _poll_due(self) -> bool:
        return self.ticks % self.params.poll_every == 0

    def _who(self, servo_id: int) -> str:
        return f"servo {servo_id} ({self._names.get(servo_id, '?')})"

    # -- hardware hooks -------------------------------------------------------------------------

    def _hw_connect(self) -> FloatArray:
        import dynamixel_sdk as dxl

        p = self.params
        port = dxl.PortHandler(p.port)
        try:
            opened = port.openPort() and port.setBaudRate(p.baudrate)
        except Exception as exc:
            raise DriverFaultError(
                f"cannot open {p.port} ({exc}); check the cable and set actuator.params.port "
                "to the U2D2's device"
            ) from exc
        if not opened:
            self._close_port(port)
            raise DriverFaultError(f"cannot open {p.port} at {p.baudrate} baud")
        self._port, self._ph = port, dxl.PacketHandler(2.0)
        try:
            silent = [m.servo_id for m in self._mappings if not self._ping(m.servo_id)]
            if silent:
                raise DriverFaultError(
                    f"{', '.join(self._who(i) for i in silent)} did not answer a ping "
                    f"on {p.port} at {p.baudrate} "
                    "baud; check power, wiring, IDs (actuator.params.ids) and the baud rate"
                )
            lo = [j.lower_rad + p.limit_margin_rad for j in self._joints]
            hi = [j.upper_rad - p.limit_margin_rad for j in self._joints]
            for m, low, high in zip(self._mappings, lo, hi, strict=True):
                self._write(m.servo_id, "torque_enable", 0)
                self._write(m.servo_id, "bus_watchdog", 0)
                self._write(m.servo_id, "operating_mode", OPERATING_MODE_POSITION)
                if p.write_position_limits:
                    t_min, t_max = m.limits_ticks(low, high)
                    self._write(m.servo_id, "min_position_limit", t_min)
                    self._write(m.servo_id, "max_position_limit", t_max)
            self._sync_write = dxl.GroupSyncWrite(port, self._ph, *ADDR["goal_position"])
            self._sync_read = dxl.GroupSyncRead(port, self._ph, *ADDR["present_position"])
            self._status_read = dxl.GroupSyncRead(port, self._ph, *STATUS_BLOCK)
            for m in self._mappings:
                self._sync_write.addParam(m.servo_id, [0, 0, 0, 0])
                self._sync_read.addParam(m.servo_id)
                self._status_read.addParam(m.servo_id)
            return self._hw_read()
        except BaseException:
            self._hw_disconnect()
            raise

    def _hw_torque(self, on: bool, goal: FloatArray) -> None:
        if on:
            for m in self._mappings:
                self._write(m.servo_id, "bus_watchdog", 0)
            self._send_goals(goal)
            for m in self._mappings:
                self._write(m.servo_id, "torque_enable", 1)
            units = self.params.bus_watchdog_ms // BUS_WATCHDOG_UNIT_MS
            for m in self._mappings:
                self._write(m.servo_id, "bus_watchdog", units)
        else:
            for m in self._mappings:
                self._write(m.servo_id, "torque_enable", 0)
            for m in self._mappings:
                self._write(m.servo_id, "bus_watchdog", 0)

    def _hw_emergency_off(self) -> None:
        if self._port is None or self._ph is None:
            return
        try:  # one broadcast packet first: it needs no answer and reaches every servo at once
            self._port.is_using = False
            self._ph.write1ByteTxOnly(self._port, BROADCAST_ID, ADDR["torque_enable"][0], 0)
        except Exception:
            self.log.warning("driver: broadcast torque off failed on %s", self.params.port)
        for m in self._mappings:
            try:
                self._port.is_using = False
                self._ph.write1ByteTxRx(self._port, m.servo_id, ADDR["torque_enable"][0], 0)
            except Exception:
                self.log.warning("driver: torque off failed for %s", self._who(m.servo_id))

    def _hw_exchange(self, goal: FloatArray) -> FloatArray:
        self._send_goals(goal)
        return self._hw_read()

    def _hw_read(self) -> FloatArray:
        import dynamixel_sdk as dxl

        result = self._call(self._sync_read.txRxPacket)
        if result != dxl.COMM_SUCCESS:
            raise DriverFaultError(self._diagnose("present position sync read", result))
        addr, size = ADDR["present_position"]
        q = np.empty(len(self._mappings))
        for k, m in enumerate(self._mappings):
            if not self._sync_read.isAvailable(m.servo_id, addr, size):
                raise DriverFaultError(f"{self._who(m.servo_id)}: no present position in the sync read reply")
            q[k] = m.to_rad(signed32(self._sync_read.getData(m.servo_id, addr, size)))
        return q

    def _hw_poll(self) -> tuple[tuple[str, ...], bool]:
        import dynamixel_sdk as dxl

        result = self._call(self._status_read.txRxPacket)
        if result != dxl.COMM_SUCCESS:
            raise DriverFaultError(self._diagnose("status sync read", result))
        faults: list[str] = []
        latch = False
        for m in self._mappings:
            i = m.servo_id
            torque = self._status_read.getData(i, *ADDR["torque_enable"])
            error = self._status_read.getData(i, *ADDR["hardware_error_status"])
            watchdog = self._status_read.getData(i, *ADDR["bus_watchdog"])
            if error:
                latch = True  # the servo needs a reboot; re-arming would only toggle torque
                faults.append(
                    f"{self._who(i)}: hardware error: {describe_hardware_error(error)}; "
                    "the servo turned its torque off; fix the cause and reboot it "
                    "(power cycle or the Reboot instruction)"
                )
            if watchdog == BUS_WATCHDOG_TRIPPED:
                faults.append(
                    f"{self._who(i)}: bus watchdog tripped (no packet for {self.params.bus_watchdog_ms} ms)"
                )
                self._write(i, "bus_watchdog", 0)  # clear it so the servo takes goals again after re-arming
            if self._torque and not torque and not error:
                faults.append(f"{self._who(i)}: torque went off by itself")
        return tuple(faults), latch

    def _hw_disconnect(self) -> None:
        if self._port is not None:
            self._close_port(self._port)
        self._port = self._ph = None
        self._sync_write = self._sync_read = self._status_read = None

    # -- helpers --------------------------------------------------------------------------------

    @staticmethod
    def _close_port(port: Any) -> None:
        try:
            if port.ser is not None:
                port.closePort()
        except Exception:
            pass

    def _call(self, fn: Any, *args: Any) -> Any:
        """Run one SDK call, turning port exceptions (a vanished device) into a DriverFaultError."""
        if self._port is None:
            raise DriverFaultError(f"port {self.params.port} is not open")
        try:
            return fn(*args)
        except Exception as exc:
            self._port.is_using = False
            raise DriverFaultError(f"port {self.params.port} failed: {exc!r}") from exc

    def _ping(self, servo_id: int) -> bool:
        import dynamixel_sdk as dxl

        _, result, _ = self._call(self._ph.ping, self._port, servo_id)
        return bool(result == dxl.COMM_SUCCESS)

    def _write(self, servo_id: int, register: str, value: int) -> None:
        import dynamixel_sdk as dxl

        addr, size = ADDR[register]
        fn = {1: self._ph.write1ByteTxRx, 2: self._ph.write2ByteTxRx, 4: self._ph.write4ByteTxRx}[size]
        result, error = self._call(fn, self._port, servo_id, addr, value & ((1 << (8 * size)) - 1))
        if result != dxl.COMM_SUCCESS:
            raise DriverFaultError(
                f"{self._who(servo_id)}: writing {register} failed: {self._ph.getTxRxResult(result)}"
            )
        if error & ~ALERT_BIT:  # the Alert bit alone reports a hardware error (polled); the write took effect
            raise DriverFaultError(
                f"{self._who(servo_id)}: writing {register}={value} refused: "
                f"{self._ph.getRxPacketError(error)}"
            )

    def _send_goals(self, goal: FloatArray) -> None:
        import dynamixel_sdk as dxl

        for m, q in zip(self._mappings, goal, strict=True):
            t = m.to_ticks(float(q)) & 0xFFFFFFFF
            self._sync_write.changeParam(
                m.servo_id, [t & 0xFF, (t >> 8) & 0xFF, (t >> 16) & 0xFF, (t >> 24) & 0xFF]
            )
        result = self._call(self._sync_write.txPacket)
        if result != dxl.COMM_SUCCESS:
            raise DriverFaultError(
                f"goal position sync write failed on {self.params.port}: {self._ph.getTxRxResult(result)}"
            )

    def _diagnose(self, what: str, result: int) -> str:
        """Say which servos stop answering after a failed group read (pings each one)."""
        silent = [m.servo_id for m in self._mappings if not self._ping(m.servo_id)]
        cause = self._ph.getTxRxResult(result)
        if silent:
            return f"{what} failed ({cause}): {', '.join(self._who(i) for i in silent)} not answering"
        return f"{what} failed ({cause}); every servo answers a ping (a corrupted reply?)"
