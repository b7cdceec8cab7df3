"""XM430 control-table helpers: rad ↔ ticks, limits, error words."""

from __future__ import annotations

import math

import pytest

from gazeintent.plugins.actuators.xm430 import JointMapping, describe_hardware_error, signed32


def test_middle_is_zero_and_a_turn_is_4096_ticks() -> None:
    m = JointMapping(servo_id=1)
    assert m.to_ticks(0.0) == 2048
    assert m.to_ticks(math.pi) == 4096 and m.to_ticks(-math.pi) == 0
    assert m.to_rad(3072) == pytest.approx(math.pi / 2)


def test_offset_and_direction_round_trip_and_limits_stay_ordered() -> None:
    m = JointMapping(servo_id=2, offset_rad=0.3, direction=-1)
    for q in (-1.2, 0.0, 0.7):
        assert m.to_rad(m.to_ticks(q)) == pytest.approx(q, abs=2 * math.pi / 4096)
    lo, hi = m.limits_ticks(-1.0, 0.5)
    assert lo < hi
    assert {lo, hi} == {m.to_ticks(-1.0), m.to_ticks(0.5)}


def test_error_words_and_signed_registers() -> None:
    assert describe_hardware_error(0x20) == "overload error (0x20)"
    assert describe_hardware_error(0x05) == "input voltage error, overheating error (0x05)"
    assert signed32(0xFFFFFFFF) == -1 and signed32(4095) == 4095
