"""Behaviour ``random``: the robot goes for a uniformly random candidate.

The choice is drawn once per episode and kept while it stays a candidate, so the tip does not
jump between targets at the predictor's rate.
"""

from __future__ import annotations

from typing import ClassVar

from gazeintent.plugins.behaviours.decision import ThresholdBehaviour

__all__ = ["RandomChoice"]


class RandomChoice(ThresholdBehaviour):
    """Random: move towards a uniformly random candidate (seeded by the run's seed)."""

    mode: ClassVar[str] = "random"
    _pick: str | None = None

    def choose(self, probabilities: dict[str, float]) -> str:
        """The episode's random candidate; redrawn when it is no longer among the candidates."""
        if self._pick not in probabilities:
            options = sorted(probabilities)
            self._pick = options[int(self.rng.integers(len(options)))]
        assert self._pick is not None
        return self._pick
