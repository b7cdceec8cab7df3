"""Behaviour ``follow``: the robot goes for the candidate with the highest predicted intention."""

from __future__ import annotations

from typing import ClassVar

from gazeintent.plugins.behaviours.decision import ThresholdBehaviour

__all__ = ["Follow"]


class Follow(ThresholdBehaviour):
    """Follow intention: move towards the target with the highest P(chosen)."""

    mode: ClassVar[str] = "follow"

    def choose(self, probabilities: dict[str, float]) -> str:
        """The most likely candidate (ties: the first in id order)."""
        return max(sorted(probabilities), key=lambda k: probabilities[k])
