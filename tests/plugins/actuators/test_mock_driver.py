"""The mock driver: first-order response, recorded commands, and the shared safety behaviour."""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pytest
from actuator_helpers import FakeClock, robot_joints

from gazeintent.plugins.actuators.mock_driver import MockDriver
from gazeintent.roles import PluginContext


def mock(**params: Any) -> tuple[MockDriver, FakeClock]:
    base: dict[str, Any] = {"tick_thread": False, "handle_signals": False, "crouch_on_close": False}
    base.update(params)
    drv = MockDriver(MockDriver.Params(**base), PluginContext(node="actuator"))
    clock = FakeClock()
    drv.clock = clock
    return drv, clock


def test_open_holds_the_start_pose_with_torque_on() -> None:
    drv, _ = mock()
    joints, crouch = robot_joints()
    state = drv.open(joints, crouch)
    assert state.ok and state.torque_on and state.faults == ()
    np.testing.assert_allclose(state.q, crouch)
    drv.close()
    drv.close()  # idempotent
    assert not drv.read().torque_on


def test_first_order_response_and_recorded_commands() -> None:
    drv, clock = mock(time_constant_s=0.1, initial_rad=(0.0,) * 6)
    joints, _ = robot_joints()
    drv.open(joints, np.zeros(6))
    target = np.array([0.04, 0.0, 0.0, 0.0, 0.0, 0.0])  # within one tick at the URDF speed limit
    drv.write(target)  # the goal is sent at this tick
    clock.advance(0.1)  # one time constant later
    drv.write(target)
    assert drv.read().q[0] == pytest.approx(0.04 * (1 - math.exp(-1)), rel=1e-9)
    assert len(drv.commands) == 2
    np.testing.assert_allclose(drv.commands[-1][1], target)
    drv.close()


def test_goals_sent_stay_within_limits_and_velocity() -> None:
    drv, clock = mock(max_velocity_rad_s=2.0, rate_hz=100.0)
    joints, crouch = robot_joints()
    drv.open(joints, crouch)
    upper = np.array([j.upper_rad for j in joints])
    for _ in range(300):
        clock.advance(0.01)
        drv.write(upper + 1.0)
    goals = np.vstack(list(drv.sent_goals))
    assert np.all(goals <= upper + 1e-12)
    assert np.abs(np.diff(goals, axis=0)).max() <= 2.0 / 100.0 + 1e-12
    np.testing.assert_allclose(goals[-1], upper)
    drv.close()


def test_watchdog_crouches_then_torque_off_and_a_command_rearms() -> None:
    drv, clock = mock(watchdog_s=0.2, time_constant_s=0.01)
    joints, crouch = robot_joints()
    drv.open(joints, crouch)
    away = crouch + np.array([0.3, 0.3, -0.3, 0.3, -0.3, 0.3])
    for _ in range(100):
        clock.advance(0.01)
        drv.write(away)
    assert np.allclose(drv.read().q, away, atol=1e-3)
    for _ in range(200):  # silence: the driver ticks (its thread would) but nobody writes
        clock.advance(0.01)
        drv.tick()
        if not drv.read().torque_on:
            break
    state = drv.read()
    assert not state.torque_on and not drv.torque_enabled
    assert np.allclose(state.q, crouch, atol=0.02)
    assert any("watchdog" in f for f in state.faults) and state.ok
    assert drv.stats()["driver_watchdog_trips"] == 1
    clock.advance(0.01)
    drv.write(away)
    assert drv.read().torque_on
    np.testing.assert_allclose(
        drv.sent_goals[-1], drv.read().q, atol=1e-12
    )  # re-armed at the present position
    drv.close()


def test_lost_link_is_reported_torque_off_and_retried() -> None:
    drv, clock = mock(max_failed_ticks=3, retry_s=0.1)
    joints, crouch = robot_joints()
    drv.open(joints, crouch)
    drv.fail_link = True
    for _ in range(3):
        clock.advance(0.01)
        drv.write(crouch)
    state = drv.read()
    assert not state.ok and not state.torque_on and not drv.torque_enabled
    assert any("link is down" in f for f in state.faults)
    drv.fail_link = False
    for _ in range(20):
        clock.advance(0.01)
        drv.write(crouch)
    state = drv.read()
    assert state.ok and state.torque_on
    assert drv.stats()["driver_reconnects"] == 1
    drv.close()


def test_own_tick_thread_runs_the_watchdog_in_real_time() -> None:
    drv = MockDriver(
        MockDriver.Params(watchdog_s=0.05, crouch_timeout_s=0.2, handle_signals=False, rate_hz=200.0),
        PluginContext(node="actuator"),
    )
    joints, crouch = robot_joints()
    drv.open(joints, crouch)
    drv.write(crouch + 0.1)
    deadline = time.monotonic() + 10.0
    while drv.read().torque_on and time.monotonic() < deadline:
        time.sleep(0.01)
    assert not drv.read().torque_on
    assert int(drv.stats()["driver_ticks"]) > 0
    drv.close()


def test_wrong_initial_pose_length_is_refused() -> None:
    drv, _ = mock(initial_rad=(0.0, 0.0))
    joints, crouch = robot_joints()
    with pytest.raises(ValueError, match="initial_rad has 2 angles for 6 joints"):
        drv.open(joints, crouch)


def test_close_goes_to_the_crouch_before_torque_off() -> None:
    drv = MockDriver(
        MockDriver.Params(tick_thread=False, handle_signals=False, time_constant_s=0.005),
        PluginContext(node="actuator"),
    )
    joints, crouch = robot_joints()
    drv.open(joints, crouch)
    away = crouch + 0.2
    for _ in range(60):
        drv.write(away)
        time.sleep(0.002)
    drv.close()
    assert not drv.torque_enabled
    np.testing.assert_allclose(drv.present, crouch, atol=0.03)
