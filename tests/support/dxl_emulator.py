"""A Dynamixel Protocol 2.0 bus of emulated XM430 servos on a pseudo-terminal, for driver tests.

The unmodified ``dynamixel_sdk`` opens :attr:`DxlBus.path` (a symlink to the pty's slave, as udev
makes ``/dev/serial/by-id/...``) through pyserial and talks to the emulated servos as to real ones:

* packets: header FF FF FD 00, ID, length, instruction, parameters, CRC-16 (polynomial 0x8005, the
  Protocol 2.0 CRC, computed here bit by bit independently of the SDK's table), byte stuffing
  (FF FF FD → FF FF FD FD) both ways; a bad CRC is answered with the CRC error.
* instructions: ping (unicast and broadcast), read, write (unicast and broadcast), sync read,
  sync write, reboot; anything else gets the instruction error.
* registers (XM430-W350 e-Manual): model number 1020, ID, baud rate, operating mode, Min/Max Position
  Limit, Torque Enable, LED, Hardware Error Status, Bus Watchdog, Goal/Profile velocity, Goal
  Position, Moving, Present Position, Present Temperature ... EEPROM (below 64) refuses writes with
  torque on (Access Error), read-only registers refuse writes (Access Error), a Goal Position outside
  the Min/Max Position Limit is refused (Data Limit Error).
* motion: with torque on, Present Position moves to Goal Position at ``speed_rad_s``.
* Bus Watchdog (unit 20 ms): with torque on and a non-zero value, no packet for that long trips it:
  the register reads 0xFF (-1), Goal Position becomes Present Position (the servo stops) and goal
  writes are refused (Result Fail) until the register is written 0.
* hardware errors (:meth:`DxlBus.inject_hardware_error`): the bits appear in Hardware Error Status,
  torque goes off, every status packet carries the Alert bit, torque cannot be re-enabled until
  a Reboot.

Fault injection: :attr:`EmulatedServo.answering` = False (the servo neither hears nor answers),
:meth:`DxlBus.corrupt_replies` (the next n status packets get a flipped byte), :meth:`DxlBus.unplug`
(the pty closes and the device path vanishes, like a pulled USB cable) and :meth:`DxlBus.replug`.
"""

from __future__ import annotations

import contextlib
import math
import os
import select
import tempfile
import threading
import time
import tty
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["DxlBus", "EmulatedServo", "crc16", "stuff", "unstuff"]

HEADER = bytes([0xFF, 0xFF, 0xFD, 0x00])
BROADCAST = 0xFE
STATUS = 0x55

PING, READ, WRITE, REBOOT, SYNC_READ, SYNC_WRITE = 0x01, 0x02, 0x03, 0x08, 0x82, 0x83

ERR_RESULT_FAIL, ERR_INSTRUCTION, ERR_CRC, ERR_DATA_RANGE, ERR_DATA_LENGTH, ERR_DATA_LIMIT, ERR_ACCESS = (
    range(1, 8)
)
ALERT = 0x80

# XM430 control table addresses used here
MODEL_NUMBER, FIRMWARE, ID, BAUD, OPERATING_MODE = 0, 6, 7, 8, 11
MAX_POSITION_LIMIT, MIN_POSITION_LIMIT = 48, 52
EEPROM_END = 64
TORQUE_ENABLE, LED, STATUS_RETURN_LEVEL, HARDWARE_ERROR = 64, 65, 68, 70
BUS_WATCHDOG = 98
PROFILE_VELOCITY, GOAL_POSITION = 112, 116
MOVING, PRESENT_POSITION, PRESENT_TEMPERATURE = 122, 132, 146
TABLE_SIZE = 147
XM430_W350 = 1020
TICKS_PER_RAD = 4096 / (2 * math.pi)

#: writable byte ranges [start, end): EEPROM configuration and RAM controls (others are read-only)
WRITABLE = ((7, 64), (64, 70), (76, 90), (98, 120))


def crc16(data: bytes) -> int:
    """The Protocol 2.0 CRC-16 (polynomial 0x8005, initial 0, not reflected) of ``data``."""
    crc = 0
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def stuff(payload: bytes) -> bytes:
    """Byte stuffing of instruction+parameters: every FF FF FD gets an extra FD."""
    out = bytearray()
    for b in payload:
        out.append(b)
        if len(out) >= 3 and out[-3:] == b"\xff\xff\xfd":
            out.append(0xFD)
    return bytes(out)


def unstuff(payload: bytes) -> bytes:
    """Undo byte stuffing: FF FF FD FD → FF FF FD."""
    out = bytearray()
    i = 0
    while i < len(payload):
        out.append(payload[i])
        if len(out) >= 3 and out[-3:] == b"\xff\xff\xfd" and i + 1 < len(payload) and payload[i + 1] == 0xFD:
            i += 1
        i += 1
    return bytes(out)


def packet(servo_id: int, payload: bytes) -> bytes:
    """A full packet: header, ID, length, stuffed payload (instruction/status onwards), CRC."""
    body = stuff(payload)
    head = HEADER + bytes([servo_id]) + (len(body) + 2).to_bytes(2, "little")
    crc = crc16(head + body)
    return head + body + crc.to_bytes(2, "little")


@dataclass
class EmulatedServo:
    """One XM430: a 147-byte control table and its behaviour."""

    servo_id: int
    position_ticks: int = 2048
    speed_rad_s: float = 6.0
    answering: bool = True
    table: bytearray = field(default_factory=lambda: bytearray(TABLE_SIZE))
    last_packet_s: float = field(default_factory=time.monotonic)
    #: (time, register address, value) of every accepted write, for the tests
    writes: list[tuple[float, int, int]] = field(default_factory=list)
    _present: float = 0.0

    def __post_init__(self) -> None:
        self._set(MODEL_NUMBER, 2, XM430_W350)
        self._set(FIRMWARE, 1, 48)
        self._set(ID, 1, self.servo_id)
        self._set(BAUD, 1, 3)  # 1 Mbps
        self._set(OPERATING_MODE, 1, 3)
        self._set(MAX_POSITION_LIMIT, 4, 4095)
        self._set(MIN_POSITION_LIMIT, 4, 0)
        self._set(STATUS_RETURN_LEVEL, 1, 2)
        self._set(PROFILE_VELOCITY, 4, 0)
        self._set(PRESENT_TEMPERATURE, 1, 31)
        self._present = float(self.position_ticks)
        self._set(PRESENT_POSITION, 4, self.position_ticks)
        self._set(GOAL_POSITION, 4, self.position_ticks)

    # -- registers --------------------------------------------------------------------------------

    def get(self, addr: int, size: int) -> int:
        """A register's value (unsigned, little-endian)."""
        return int.from_bytes(self.table[addr : addr + size], "little")

    def _set(self, addr: int, size: int, value: int) -> None:
        self.table[addr : addr + size] = (value & ((1 << (8 * size)) - 1)).to_bytes(size, "little")

    @property
    def torque_on(self) -> bool:
        """Torque Enable is 1."""
        return self.table[TORQUE_ENABLE] == 1

    @property
    def goal_ticks(self) -> int:
        """Goal Position (signed)."""
        v = self.get(GOAL_POSITION, 4)
        return v - (1 << 32) if v & (1 << 31) else v

    @property
    def present_ticks(self) -> int:
        """Present Position (signed)."""
        v = self.get(PRESENT_POSITION, 4)
        return v - (1 << 32) if v & (1 << 31) else v

    @property
    def watchdog_tripped(self) -> bool:
        """The Bus Watchdog has tripped (reads 0xFF)."""
        return self.table[BUS_WATCHDOG] == 0xFF

    def error_byte(self, error: int = 0) -> int:
        """Status packet error byte: the error number, plus the Alert bit on a hardware error."""
        return error | (ALERT if self.table[HARDWARE_ERROR] else 0)

    def read(self, addr: int, length: int) -> tuple[int, bytes]:
        """(error, data) for a read of ``length`` bytes from ``addr``."""
        if addr + length > TABLE_SIZE or length == 0:
            return ERR_ACCESS, b""
        return 0, bytes(self.table[addr : addr + length])

    def write(self, addr: int, data: bytes, now_s: float) -> int:
        """Apply a write; returns the error number (0: accepted), as the firmware does."""
        end = addr + len(data)
        if end > TABLE_SIZE or not data:
            return ERR_ACCESS
        if not all(any(lo <= a < hi for lo, hi in WRITABLE) for a in range(addr, end)):
            return ERR_ACCESS
        if addr < EEPROM_END and self.torque_on:
            return ERR_ACCESS
        new = bytearray(self.table)
        new[addr:end] = data
        if addr <= GOAL_POSITION < end or addr < GOAL_POSITION + 4 <= end:
            goal = int.from_bytes(new[GOAL_POSITION : GOAL_POSITION + 4], "little", signed=True)
            if self.watchdog_tripped:
                return ERR_RESULT_FAIL
            lo = int.from_bytes(new[MIN_POSITION_LIMIT : MIN_POSITION_LIMIT + 4], "little", signed=True)
            hi = int.from_bytes(new[MAX_POSITION_LIMIT : MAX_POSITION_LIMIT + 4], "little", signed=True)
            if not lo <= goal <= hi:
                return ERR_DATA_LIMIT
        if addr <= TORQUE_ENABLE < end:
            if new[TORQUE_ENABLE] not in (0, 1):
                return ERR_DATA_RANGE
            if new[TORQUE_ENABLE] == 1 and self.table[HARDWARE_ERROR]:
                return ERR_RESULT_FAIL
        if addr <= BUS_WATCHDOG < end and new[BUS_WATCHDOG] > 127:
            return ERR_DATA_RANGE
        self.table[:] = new
        for a in range(addr, end):
            self.writes.append((now_s, a, self.table[a]))
        if addr <= BUS_WATCHDOG < end:
            self.last_packet_s = now_s
        return 0

    # -- behaviour --------------------------------------------------------------------------------

    def heard(self, now_s: float) -> None:
        """A packet addressed to this servo arrived (it feeds the bus watchdog)."""
        self.last_packet_s = now_s

    def advance(self, dt_s: float, now_s: float) -> None:
        """Move for ``dt_s`` seconds and run the bus watchdog."""
        wd = self.table[BUS_WATCHDOG]
        if self.torque_on and 0 < wd <= 127 and now_s - self.last_packet_s > wd * 0.020:
            self.table[BUS_WATCHDOG] = 0xFF
            self._set(GOAL_POSITION, 4, round(self._present))
        if self.torque_on:
            goal = self.goal_ticks
            step = self.speed_rad_s * TICKS_PER_RAD * dt_s
            delta = goal - self._present
            self._present = goal if abs(delta) <= step else self._present + math.copysign(step, delta)
        self._set(PRESENT_POSITION, 4, round(self._present))
        self.table[MOVING] = int(self.torque_on and round(self._present) != self.goal_ticks)

    def hardware_error(self, bits: int) -> None:
        """Raise a hardware error: the status bits are set and torque goes off."""
        self.table[HARDWARE_ERROR] |= bits
        self.table[TORQUE_ENABLE] = 0

    def reboot(self) -> None:
        """The Reboot instruction: clears hardware errors, torque off, watchdog cleared."""
        self.table[HARDWARE_ERROR] = 0
        self.table[TORQUE_ENABLE] = 0
        self.table[BUS_WATCHDOG] = 0


class DxlBus:
    """Emulated servos on a pty; run it with ``with DxlBus(ids) as bus:`` and open ``bus.path``.

    :param ids: the servos' IDs.
    :param start_ticks: each servo's starting Present Position (default 2048 each).
    :param speed_rad_s: how fast the servos move to their goals.
    :param stale_goal_ticks: a Goal Position left over from an earlier session (default: the start position).
    :param start_torque_on: the servos start with torque on (as a crashed earlier session leaves them).
    :param directory: where the device symlink is made (default: a new temporary folder).
    """

    def __init__(
        self,
        ids: tuple[int, ...] = (1, 2, 3, 4, 5, 6),
        *,
        start_ticks: tuple[int, ...] | None = None,
        speed_rad_s: float = 6.0,
        stale_goal_ticks: int | None = None,
        start_torque_on: bool = False,
        directory: Path | None = None,
    ) -> None:
        ticks = start_ticks or (2048,) * len(ids)
        self.servos: dict[int, EmulatedServo] = {
            i: EmulatedServo(i, position_ticks=t, speed_rad_s=speed_rad_s)
            for i, t in zip(ids, ticks, strict=True)
        }
        for s in self.servos.values():
            if stale_goal_ticks is not None:
                s._set(GOAL_POSITION, 4, stale_goal_ticks)
            s.table[TORQUE_ENABLE] = int(start_torque_on)
        self._dir = Path(directory) if directory else Path(tempfile.mkdtemp(prefix="dxl-emu-"))
        self.path = self._dir / "ttyDXL0"
        self.lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._master = -1
        self._slave = -1
        self._corrupt = 0
        self._buffer = bytearray()
        self.packets = 0
        self.crc_errors = 0
        self.instructions: list[int] = []

    # -- lifetime -----------------------------------------------------------------------------------

    def __enter__(self) -> DxlBus:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def start(self) -> None:
        """Create the pty and the device symlink, and start serving."""
        self._plug()
        self._stop.clear()
        self._thread = threading.Thread(target=self._serve, name="dxl-emulator", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop serving and remove the pty."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
        self._unplug_fds()

    def _plug(self) -> None:
        master, slave = os.openpty()
        tty.setraw(slave)
        self._master, self._slave = master, slave
        os.set_blocking(master, False)
        tmp = self.path.with_suffix(".new")
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        tmp.symlink_to(os.ttyname(slave))
        tmp.replace(self.path)

    def _unplug_fds(self) -> None:
        with self.lock:
            for fd in (self._master, self._slave):
                if fd >= 0:
                    with contextlib.suppress(OSError):
                        os.close(fd)
            self._master = self._slave = -1
            self._buffer.clear()
        with contextlib.suppress(FileNotFoundError):
            self.path.unlink()

    # -- fault injection ----------------------------------------------------------------------------

    def unplug(self) -> None:
        """Pull the cable: the pty closes (the open port fails) and the device path disappears."""
        self._unplug_fds()

    def replug(self) -> None:
        """Plug it back: a new pty behind the same device path (the servos kept their state)."""
        with self.lock:
            self._plug()

    def corrupt_replies(self, n: int) -> None:
        """Flip one byte in each of the next ``n`` status packets."""
        with self.lock:
            self._corrupt += n

    def inject_hardware_error(self, servo_id: int, bits: int = 0x20) -> None:
        """Give a servo a hardware error (default: overload, bit 5)."""
        with self.lock:
            self.servos[servo_id].hardware_error(bits)

    def servo(self, servo_id: int) -> EmulatedServo:
        """The emulated servo with this ID."""
        return self.servos[servo_id]

    # -- serving ------------------------------------------------------------------------------------

    def _serve(self) -> None:
        last = time.monotonic()
        while not self._stop.is_set():
            fd = self._master
            if fd < 0:
                time.sleep(0.002)
                last = self._advance(last)
                continue
            try:
                ready, _, _ = select.select([fd], [], [], 0.002)
            except (OSError, ValueError):
                time.sleep(0.002)
                continue
            data = b""
            if ready:
                try:
                    data = os.read(fd, 4096)
                except (BlockingIOError, OSError):
                    data = b""
            last = self._advance(last)
            if data:
                replies = self._receive(data)
                if replies:
                    with contextlib.suppress(OSError):
                        os.write(fd, replies)

    def _advance(self, last: float) -> float:
        now = time.monotonic()
        with self.lock:
            for s in self.servos.values():
                s.advance(now - last, now)
        return now

    def _receive(self, data: bytes) -> bytes:
        with self.lock:
            self._buffer.extend(data)
            out = bytearray()
            while True:
                start = self._buffer.find(HEADER)
                if start < 0:
                    del self._buffer[: max(len(self._buffer) - 3, 0)]
                    break
                del self._buffer[:start]
                if len(self._buffer) < 7:
                    break
                length = int.from_bytes(self._buffer[5:7], "little")
                total = 7 + length
                if len(self._buffer) < total:
                    break
                raw = bytes(self._buffer[:total])
                del self._buffer[:total]
                out.extend(self._handle(raw))
            return bytes(out)

    def _reply(self, servo: EmulatedServo, error: int, params: bytes = b"") -> bytes:
        pkt = bytearray(packet(servo.servo_id, bytes([STATUS, servo.error_byte(error)]) + params))
        if self._corrupt > 0:
            self._corrupt -= 1
            pkt[-3] ^= 0x5A
        return bytes(pkt)

    def _handle(self, raw: bytes) -> bytes:
        now = time.monotonic()
        self.packets += 1
        target = raw[4]
        crc = int.from_bytes(raw[-2:], "little")
        payload = unstuff(raw[7:-2])
        if not payload:
            return b""
        instruction, params = payload[0], payload[1:]
        self.instructions.append(instruction)
        listening = [s for s in self.servos.values() if s.answering]
        addressed = listening if target == BROADCAST else [s for s in listening if s.servo_id == target]
        if crc16(raw[:-2]) != crc:
            self.crc_errors += 1
            return b"".join(self._reply(s, ERR_CRC) for s in addressed) if target != BROADCAST else b""
        for s in addressed:
            s.heard(now)
        if instruction == PING:
            return b"".join(
                self._reply(s, 0, s.get(MODEL_NUMBER, 2).to_bytes(2, "little") + bytes([s.table[FIRMWARE]]))
                for s in addressed
            )
        if instruction == READ and target != BROADCAST:
            addr, length = int.from_bytes(params[0:2], "little"), int.from_bytes(params[2:4], "little")
            return b"".join(self._reply(s, *s.read(addr, length)) for s in addressed)
        if instruction == WRITE:
            addr = int.from_bytes(params[0:2], "little")
            results = [(s, s.write(addr, bytes(params[2:]), now)) for s in addressed]
            return b"" if target == BROADCAST else b"".join(self._reply(s, err) for s, err in results)
        if instruction == REBOOT and target != BROADCAST:
            for s in addressed:
                s.reboot()
            return b"".join(self._reply(s, 0) for s in addressed)
        if instruction == SYNC_READ and target == BROADCAST:
            addr, length = int.from_bytes(params[0:2], "little"), int.from_bytes(params[2:4], "little")
            out = bytearray()
            for servo_id in params[4:]:
                member = self.servos.get(servo_id)
                if member is not None and member.answering:
                    member.heard(now)
                    out.extend(self._reply(member, *member.read(addr, length)))
            return bytes(out)
        if instruction == SYNC_WRITE and target == BROADCAST:
            addr, length = int.from_bytes(params[0:2], "little"), int.from_bytes(params[2:4], "little")
            body = params[4:]
            for k in range(0, len(body) - length, length + 1):
                member = self.servos.get(body[k])
                if member is not None and member.answering:
                    member.heard(now)
                    member.write(addr, bytes(body[k + 1 : k + 1 + length]), now)
            return b""
        return b"".join(self._reply(s, ERR_INSTRUCTION) for s in addressed) if target != BROADCAST else b""
