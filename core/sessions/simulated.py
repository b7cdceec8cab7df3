"""Simulated studies: the headless simulated participant's trials written as session folders.

The default is the paper's data-collection study (16 participants × 3 trials × 19 pieces = 912
pick-and-place episodes). Each session's ``session.json`` records the simulator, preset and seed
under ``source`` so every evaluation can say what it ran on.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from gazeintent import paper
from gazeintent.sessions.format import Session, SessionEvent, write_session
from gazeintent.sim import SimParams, TrialRecord, simulate_trial

__all__ = ["session_from_record", "simulate_study", "simulated_sessions"]


def session_from_record(record: TrialRecord, *, seed: int) -> Session:
    """The :class:`Session` of one simulated trial (with ``source`` = simulator, preset, seed)."""
    events = tuple(
        SessionEvent(t_s=float(t), action=action, object=obj, piece=piece)  # type: ignore[arg-type]
        for t, action, obj, piece in record.events
    )
    return Session(
        participant=record.participant,
        trial=record.trial,
        surface_mm=(float(record.surface_mm[0]), float(record.surface_mm[1])),
        gaze_rate_hz=float(record.gaze_rate_hz),
        objects=record.objects,
        gaze_t_s=record.gaze_t_s,
        gaze_x_mm=record.gaze_x_mm,
        gaze_y_mm=record.gaze_y_mm,
        gaze_valid=record.gaze_valid,
        events=events,
        extra={"source": {"simulator": "gazeintent.sim", "preset": record.preset, "seed": seed}},
    )


def simulated_sessions(
    params: SimParams,
    *,
    participants: int = paper.N_PARTICIPANTS,
    trials: int = paper.TRIALS_PER_PARTICIPANT,
    seed: int = 0,
    advance: Callable[[], None] | None = None,
) -> list[Session]:
    """Simulate ``participants × trials`` sessions in memory (participants 1.., trials 1..)."""
    out = []
    for p in range(1, participants + 1):
        for t in range(1, trials + 1):
            out.append(
                session_from_record(simulate_trial(params, participant=p, trial=t, seed=seed), seed=seed)
            )
            if advance is not None:
                advance()
    return out


def simulate_study(
    folder: Path,
    params: SimParams,
    *,
    participants: int = paper.N_PARTICIPANTS,
    trials: int = paper.TRIALS_PER_PARTICIPANT,
    seed: int = 0,
    overwrite: bool = False,
    advance: Callable[[], None] | None = None,
) -> list[Path]:
    """Simulate and write a study as ``folder/<participant>/<trial>/``; returns the session folders."""
    written = []
    for p in range(1, participants + 1):
        for t in range(1, trials + 1):
            session = session_from_record(
                simulate_trial(params, participant=p, trial=t, seed=seed), seed=seed
            )
            written.append(
                write_session(
                    session, Path(folder) / session.participant / session.trial, overwrite=overwrite
                )
            )
            if advance is not None:
                advance()
    return written
