"""Built-in gaze sources: the simulated participant (``sim``)."""

from __future__ import annotations

from gazeintent import hookimpl
from gazeintent.plugins.gaze.sim import SimulatedParticipant
from gazeintent.roles import GazeSource

__all__ = ["SimulatedParticipant", "gazeintent_gaze_sources"]


@hookimpl
def gazeintent_gaze_sources() -> dict[str, type[GazeSource]]:
    """The gaze sources that ship with gazeintent."""
    return {"sim": SimulatedParticipant}
