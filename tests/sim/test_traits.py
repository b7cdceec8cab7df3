"""Per-participant traits: stable per person, different between people."""

from __future__ import annotations

import math

from gazeintent.sim import SimParams, draw_traits
from gazeintent.sim.traits import STRATEGIES


def test_traits_depend_on_seed_and_participant_only() -> None:
    params = SimParams()
    assert draw_traits(params, 3, 7) == draw_traits(params, 3, 7)
    assert draw_traits(params, 3, 7) != draw_traits(params, 4, 7)
    assert draw_traits(params, 3, 7) != draw_traits(params, 3, 8)


def test_traits_lie_in_their_ranges() -> None:
    params = SimParams(preset="realistic")
    people = [draw_traits(params, p, 0) for p in range(40)]
    for t in people:
        assert 8.0 <= t.noise_sd_mm <= 20.0
        assert len(t.strategy) == len(STRATEGIES) and math.isclose(sum(t.strategy), 1.0)
        assert 0.5 < t.pace < 2.0
    assert len({round(t.pace, 6) for t in people}) == len(people), "people differ in pace"
