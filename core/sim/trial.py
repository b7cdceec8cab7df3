"""Headless trials: a simulated participant solves one block-copy task as fast as the CPU allows.

:func:`simulate_trial` is what ``gazeintent simulate-sessions`` and the default model's training
use; :func:`run_trial` also returns the ground truth (episodes with their fixations and
intentions) for the simulator's own statistics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from gazeintent.messages import TaskObject
from gazeintent.sim.gaze import GazeSynth
from gazeintent.sim.params import SimParams
from gazeintent.sim.participant import Episode, Fixation, Participant
from gazeintent.sim.traits import Traits, draw_traits
from gazeintent.task.layout import generate_layout
from gazeintent.task.rules import BlockCopyTask

__all__ = ["TrialRecord", "TrialRun", "participant_name", "run_trial", "simulate_trial", "trial_name"]

#: A trial that has not finished after this many episodes is a bug in the participant model.
MAX_EPISODES = 400
#: The recording continues this long after the last action, s.
TAIL_S = 0.5


@dataclass(frozen=True)
class TrialRecord:
    """One simulated trial in the shape of a session (DESIGN §9).

    :param participant: participant name (``p01``…); ``trial`` the trial's name (``trial1``…).
    :param preset: the simulator preset the trial was made with.
    :param surface_mm: screen width and height, mm.
    :param gaze_rate_hz: sample rate of the gaze arrays.
    :param objects: the start state.
    :param gaze_t_s: sample times, s from the trial start, shape (n,), increasing.
    :param gaze_x_mm: gaze x in the surface frame, mm, shape (n,); NaN where not valid.
    :param gaze_y_mm: gaze y, mm, shape (n,); NaN where not valid.
    :param gaze_valid: validity, bool, shape (n,).
    :param events: (t_s, action, object, piece) with action ``pick``, ``place`` or ``reject``.
    """

    participant: str
    trial: str
    preset: str
    surface_mm: tuple[float, float]
    gaze_rate_hz: float
    objects: tuple[TaskObject, ...]
    gaze_t_s: npt.NDArray[np.float64]
    gaze_x_mm: npt.NDArray[np.float64]
    gaze_y_mm: npt.NDArray[np.float64]
    gaze_valid: npt.NDArray[np.bool_]
    events: tuple[tuple[float, str, str, str], ...]


@dataclass(frozen=True)
class TrialRun:
    """A trial with its ground truth: the record, the person, and every planned episode."""

    record: TrialRecord
    traits: Traits
    episodes: tuple[Episode, ...]
    fixations: tuple[Fixation, ...]
    offset_mm: tuple[float, float]


def participant_name(participant: int) -> str:
    """``p01`` for participant 1."""
    return f"p{participant:02d}"


def trial_name(trial: int) -> str:
    """``trial1`` for trial 1."""
    return f"trial{trial}"


def run_trial(params: SimParams, *, participant: int, trial: int, seed: int) -> TrialRun:
    """Simulate one trial and keep the ground truth.

    Parameters
    ----------
    params
        The participant model (preset, rate, layout, ...).
    participant, trial
        Indices (>= 0); the person's traits depend on ``(seed, participant)`` only, the layout
        and the moment-to-moment choices on ``(seed, participant, trial)`` too.
    seed
        The study's seed (>= 0); the same arguments give the same trial, bit for bit.
    """
    if min(participant, trial, seed) < 0:
        raise ValueError(f"participant, trial and seed must be >= 0 (got {participant}, {trial}, {seed})")
    traits = draw_traits(params, participant, seed)
    objects = generate_layout(params.layout, np.random.default_rng([seed, participant, trial, 1]))
    task = BlockCopyTask(objects, t0_s=0.0, gripper_s=params.gripper_s)
    person = Participant(params, traits, np.random.default_rng([seed, participant, trial, 2]))
    episodes: list[Episode] = []
    events: list[tuple[float, str, str, str]] = []
    t = 0.0
    while not task.done:
        if len(episodes) >= MAX_EPISODES:
            raise RuntimeError(
                f"the simulated participant did not finish within {MAX_EPISODES} episodes "
                f"(participant {participant}, trial {trial}, seed {seed}); this is a bug in gazeintent.sim"
            )
        ep = person.plan(task, t)
        for t_rot in ep.rotations_s:
            task.apply(t_rot, "rotate", piece=ep.piece)
        for rec in task.apply(ep.t_action_s, ep.action, ep.object, ep.piece):
            if rec.action != "rotate" and rec.object is not None:
                events.append((rec.t_s, rec.action, rec.object, rec.piece))
        episodes.append(ep)
        t = ep.t_action_s
    fixations = [f for ep in episodes for f in ep.fixations]
    last = fixations[-1]
    fixations.append(Fixation(last.t_end_s, t + TAIL_S + 1.0, last.x_mm, last.y_mm, last.object))
    synth = GazeSynth(params, traits, np.random.default_rng([seed, participant, trial, 3]), t0_s=0.0)
    gaze_t, gaze_x, gaze_y, valid = synth.render(fixations, 0.0, t + TAIL_S)
    record = TrialRecord(
        participant=participant_name(participant),
        trial=trial_name(trial),
        preset=params.preset,
        surface_mm=params.layout.surface_mm,
        gaze_rate_hz=params.rate_hz,
        objects=objects,
        gaze_t_s=gaze_t,
        gaze_x_mm=gaze_x,
        gaze_y_mm=gaze_y,
        gaze_valid=valid,
        events=tuple(events),
    )
    offset = (float(synth.offset_mm[0]), float(synth.offset_mm[1]))
    return TrialRun(record, traits, tuple(episodes), tuple(fixations), offset)


def simulate_trial(params: SimParams, *, participant: int, trial: int, seed: int) -> TrialRecord:
    """Simulate one trial of the block-copy task; see :func:`run_trial` for the arguments."""
    return run_trial(params, participant=participant, trial=trial, seed=seed).record
