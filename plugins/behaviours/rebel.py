"""Behaviour ``rebel``: the robot avoids the predicted intention and goes for the least likely candidate."""

from __future__ import annotations

from typing import ClassVar

from gazeintent.plugins.behaviours.decision import ThresholdBehaviour

__all__ = ["Rebel"]


class Rebel(ThresholdBehaviour):
    """Rebel: move towards the target with the lowest P(chosen)."""

    mode: ClassVar[str] = "rebel"

    def choose(self, probabilities: dict[str, float]) -> str:
        """The least likely candidate (ties: the first in id order)."""
        return min(sorted(probabilities), key=lambda k: probabilities[k])
