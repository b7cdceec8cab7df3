"""The simulated participant: a stand-in for the people of the paper (DESIGN §6).

The headless API (:func:`simulate_trial`, :class:`TrialRecord`) makes whole trials as fast as the
CPU allows, for simulated datasets; the live gaze source ``sim`` (``gazeintent.plugins.gaze.sim``)
runs the same participant model in real time against the task node and the robot's goals.
"""

from gazeintent.sim.params import PRESETS, SimParams
from gazeintent.sim.participant import Episode, Fixation, Participant
from gazeintent.sim.traits import Traits, draw_traits
from gazeintent.sim.trial import TrialRecord, TrialRun, run_trial, simulate_trial

__all__ = [
    "PRESETS",
    "Episode",
    "Fixation",
    "Participant",
    "SimParams",
    "Traits",
    "TrialRecord",
    "TrialRun",
    "draw_traits",
    "run_trial",
    "simulate_trial",
]
