"""The Dynamixel XM430 control table (Protocol 2.0) as the driver uses it, and rad ↔ ticks.

Addresses and sizes from the ROBOTIS e-Manual for the XM430-W210/W350. EEPROM (addresses below 64)
can be written only with torque off. Position: 4096 ticks per turn, 2048 ticks at the middle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = [
    "ADDR",
    "BUS_WATCHDOG_TRIPPED",
    "BUS_WATCHDOG_UNIT_MS",
    "HARDWARE_ERROR_BITS",
    "OPERATING_MODE_POSITION",
    "STATUS_BLOCK",
    "TICKS_PER_TURN",
    "TICK_ZERO",
    "JointMapping",
    "describe_hardware_error",
    "signed32",
]

#: register name → (address, size in bytes)
ADDR: dict[str, tuple[int, int]] = {
    "model_number": (0, 2),
    "operating_mode": (11, 1),
    "max_position_limit": (48, 4),
    "min_position_limit": (52, 4),
    "torque_enable": (64, 1),
    "hardware_error_status": (70, 1),
    "bus_watchdog": (98, 1),
    "goal_position": (116, 4),
    "present_position": (132, 4),
}
#: the block read to poll health: Torque Enable (64) … Bus Watchdog (98)
STATUS_BLOCK = (64, 98 - 64 + 1)

OPERATING_MODE_POSITION = 3
TICKS_PER_TURN = 4096
TICK_ZERO = 2048
#: Bus Watchdog register unit, ms
BUS_WATCHDOG_UNIT_MS = 20
#: value the Bus Watchdog register reads after it has tripped (-1 as a signed byte)
BUS_WATCHDOG_TRIPPED = 0xFF

#: Hardware Error Status bit → meaning
HARDWARE_ERROR_BITS: dict[int, str] = {
    0: "input voltage error",
    2: "overheating error",
    3: "motor encoder error",
    4: "electrical shock error",
    5: "overload error",
}


def describe_hardware_error(status: int) -> str:
    """Words for a Hardware Error Status byte, e.g. ``"overload error (0x20)"``."""
    names = [name for bit, name in HARDWARE_ERROR_BITS.items() if status & (1 << bit)]
    return f"{', '.join(names) or 'unknown error'} (0x{status:02X})"


@dataclass(frozen=True)
class JointMapping:
    """How one joint's angle maps to its servo's ticks: ``ticks = 2048 + (direction·q + offset)·4096/2π``.

    :param servo_id: the servo's Dynamixel ID.
    :param offset_rad: servo angle (rad) at joint angle 0, beyond the 2048-tick middle.
    :param direction: +1 or -1 (the servo turns the opposite way to the URDF axis).
    """

    servo_id: int
    offset_rad: float = 0.0
    direction: int = 1

    def to_ticks(self, q_rad: float) -> int:
        """Ticks for a joint angle (rad), rounded."""
        return round(TICK_ZERO + (self.direction * q_rad + self.offset_rad) * TICKS_PER_TURN / (2 * math.pi))

    def to_rad(self, ticks: int) -> float:
        """Joint angle (rad) for a (signed) tick count."""
        return ((ticks - TICK_ZERO) * 2 * math.pi / TICKS_PER_TURN - self.offset_rad) * self.direction

    def limits_ticks(self, lower_rad: float, upper_rad: float) -> tuple[int, int]:
        """(min, max) Position Limit register values for the joint limits (rad)."""
        a, b = self.to_ticks(lower_rad), self.to_ticks(upper_rad)
        return min(a, b), max(a, b)


def signed32(value: int) -> int:
    """A 4-byte register value as a signed integer."""
    return value - (1 << 32) if value & (1 << 31) else value
