"""Per-participant traits: people differ in pace, noise, eye-hand lead, attention and strategy.

Traits are drawn once per (seed, participant) so the same simulated person keeps them over
all their trials; the trial seed only changes the layout and the moment-to-moment randomness.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gazeintent.sim.params import SimParams

__all__ = ["STRATEGIES", "Traits", "draw_traits"]

#: How a participant chooses the next pattern location (weights of a mix, per person).
STRATEGIES: tuple[str, ...] = ("reading_order", "nearest", "same_kind", "random")


@dataclass(frozen=True)
class Traits:
    """One simulated person.

    :param participant: index of the participant.
    :param pace: multiplies the mean episode durations (1 = the paper's mean person).
    :param fixation_factor: multiplies the median fixation duration.
    :param lead_factor: multiplies the median eye-hand lead.
    :param noise_sd_mm: the tracker's per-sample noise SD for this person, mm.
    :param attention_factor: multiplies the glances at competitors and neighbours.
    :param strategy: weights of :data:`STRATEGIES`, summing to 1.
    """

    participant: int
    pace: float
    fixation_factor: float
    lead_factor: float
    noise_sd_mm: float
    attention_factor: float
    strategy: tuple[float, ...]


def _lognormal_factor(rng: np.random.Generator, sd: float) -> float:
    """A factor with median 1 and log-SD ``sd``."""
    return float(np.exp(rng.normal(0.0, sd))) if sd > 0 else 1.0


def draw_traits(params: SimParams, participant: int, seed: int) -> Traits:
    """The traits of participant ``participant`` in the study seeded ``seed`` (both >= 0)."""
    rng = np.random.default_rng([seed, participant, 0x7A17])
    low, high = params.noise_sd_mm
    weights = rng.dirichlet(np.full(len(STRATEGIES), params.strategy_concentration))
    return Traits(
        participant=participant,
        pace=_lognormal_factor(rng, params.between_speed_sd),
        fixation_factor=_lognormal_factor(rng, params.fixation_between_sd),
        lead_factor=_lognormal_factor(rng, params.lead_between_sd),
        noise_sd_mm=float(rng.uniform(low, high)),
        attention_factor=_lognormal_factor(rng, params.attention_between_sd),
        strategy=tuple(float(w) for w in weights),
    )
