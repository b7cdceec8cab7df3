"""Candidate sets over time and pick/place episodes, derived from a session's start state and events.

The rules (DESIGN §6, §9): a stock piece is a pick candidate while it is ``available``; a pick
makes it held; a ``place`` puts it on an open target of the same kind (target ``done``, piece
``used``); a ``reject`` (a mismatched placement) sends it back to the stock (``available``). Place
candidates are the open targets whose kind matches the held piece.

An *episode* is one action with the candidate set just before it and the object chosen: every
pick is a pick episode; every place and every reject is a place episode (the user meant that
target — the reject only says the orientation was wrong). A reject on a target of another kind
is not among the candidates and yields no episode.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Literal

from gazeintent.messages import TaskObject
from gazeintent.sessions.format import Session, SessionEvent
from gazeintent.task.candidates import pick_candidates, place_candidates

__all__ = [
    "CandidateSpan",
    "Episode",
    "ReplayStep",
    "TaskRuleError",
    "candidate_timeline",
    "episodes",
    "replay",
]

Phase = Literal["pick", "place"]


class TaskRuleError(ValueError):
    """An event that cannot happen in the state it meets (``index`` into the events, ``column``)."""

    def __init__(self, index: int, column: str, message: str) -> None:
        super().__init__(message)
        self.index = index
        self.column = column
        self.message = message


@dataclass(frozen=True)
class ReplayStep:
    """The state just before event ``index``: objects, held piece, and the event itself."""

    index: int
    objects: tuple[TaskObject, ...]
    held: str | None
    event: SessionEvent


def replay(objects: Sequence[TaskObject], events: Sequence[SessionEvent]) -> Iterator[ReplayStep]:
    """Walk the events over the start state, yielding the state before each; enforce the rules.

    :raises TaskRuleError: for an unknown object, an action on an object in the wrong state, a place
        on a target of another kind, or a pick/place that does not fit what is held.
    """
    state = {o.id: o for o in objects}
    held: str | None = None
    for i, ev in enumerate(events):
        yield ReplayStep(i, tuple(state.values()), held, ev)
        obj = state.get(ev.object)
        if obj is None:
            raise TaskRuleError(i, "object", f"names unknown object {ev.object!r} (not in objects.csv)")
        if ev.action == "pick":
            if obj.role != "stock":
                raise TaskRuleError(i, "object", f"picks {ev.object!r}, which is a target, not a stock piece")
            if held is not None:
                raise TaskRuleError(i, "object", f"picks {ev.object!r} while {held!r} is still held")
            if obj.state != "available":
                raise TaskRuleError(i, "object", f"picks {ev.object!r}, which is {obj.state}, not available")
            if ev.piece != ev.object:
                raise TaskRuleError(i, "piece", f"a pick's piece must equal its object ({ev.object!r})")
            state[obj.id] = obj.model_copy(update={"state": "held"})
            held = obj.id
            continue
        # place / reject
        if obj.role != "target":
            raise TaskRuleError(
                i, "object", f"{ev.action}s on {ev.object!r}, which is a stock piece, not a target"
            )
        if obj.state != "open":
            raise TaskRuleError(i, "object", f"{ev.action}s on target {ev.object!r}, which is already done")
        if held is None or ev.piece != held:
            what = "nothing is held" if held is None else f"the held piece is {held!r}"
            raise TaskRuleError(i, "piece", f"{ev.action}s piece {ev.piece!r} but {what}")
        piece = state[held]
        if ev.action == "place":
            if piece.kind != obj.kind:
                raise TaskRuleError(
                    i,
                    "object",
                    f"places piece {held!r} of kind {piece.kind} on target {ev.object!r} of another kind "
                    f"({obj.kind}); a mismatch is a 'reject'",
                )
            state[obj.id] = obj.model_copy(update={"state": "done"})
            state[held] = piece.model_copy(update={"state": "used"})
        else:
            state[held] = piece.model_copy(update={"state": "available"})
        held = None


@dataclass(frozen=True)
class Episode:
    """One pick or place decision.

    :param session: index of the session in its dataset list.
    :param participant: the session's participant (for grouped folds).
    :param phase: ``pick`` or ``place``.
    :param t_action_s: time of the action (gaze clock), s.
    :param t_start_s: time of the previous action (or the first gaze sample), s.
    :param candidates: candidate object ids just before the action, in objects.csv order.
    :param chosen: the object acted on (one of ``candidates``).
    :param held: for place: the held piece (its kind selects the candidates); for pick: None.
    :param outcome: the event's action (``pick``, ``place`` or ``reject``).
    :param open_targets: ids of the targets open just before the action (F2 looks among them).
    """

    session: int
    participant: str
    phase: Phase
    t_action_s: float
    t_start_s: float
    candidates: tuple[str, ...]
    chosen: str
    held: str | None
    outcome: str
    open_targets: tuple[str, ...] = ()

    @property
    def n_candidates(self) -> int:
        return len(self.candidates)


def episodes(session: Session, index: int = 0) -> list[Episode]:
    """Every pick/place episode of a (validated) session, in time order."""
    out: list[Episode] = []
    t_prev = float(session.gaze_t_s[0]) if session.gaze_t_s.shape[0] else 0.0
    for step in replay(session.objects, session.events):
        ev = step.event
        if ev.action == "pick":
            cands = [o.id for o in pick_candidates(step.objects)]
            phase: Phase = "pick"
            held = None
        else:
            by_id = {o.id: o for o in step.objects}
            kind = by_id[ev.piece].kind
            cands = [o.id for o in place_candidates(step.objects, kind)]
            phase = "place"
            held = ev.piece
        if ev.object in cands:
            open_t = tuple(o.id for o in step.objects if o.role == "target" and o.state == "open")
            out.append(
                Episode(
                    index,
                    session.participant,
                    phase,
                    ev.t_s,
                    t_prev,
                    tuple(cands),
                    ev.object,
                    held,
                    ev.action,
                    open_t,
                )
            )
        t_prev = ev.t_s
    return out


@dataclass(frozen=True)
class CandidateSpan:
    """From ``t_from_s`` up to ``t_to_s`` (s) the phase and candidates were these."""

    t_from_s: float
    t_to_s: float
    phase: Literal["pick", "place", "done"]
    held: str | None
    candidates: tuple[str, ...]


def candidate_timeline(session: Session) -> list[CandidateSpan]:
    """The candidate sets over the whole session: one span per interval between events."""
    spans: list[CandidateSpan] = []
    t_prev = float(session.gaze_t_s[0]) if session.gaze_t_s.shape[0] else 0.0
    objects: tuple[TaskObject, ...] = session.objects
    held: str | None = None

    def span(t_to: float) -> CandidateSpan:
        by_id = {o.id: o for o in objects}
        if held is not None:
            ids = tuple(o.id for o in place_candidates(objects, by_id[held].kind))
            return CandidateSpan(t_prev, t_to, "place", held, ids)
        ids = tuple(o.id for o in pick_candidates(objects))
        return CandidateSpan(t_prev, t_to, "pick" if ids else "done", None, ids)

    for step in replay(session.objects, (*session.events, _SENTINEL)):
        objects, held = step.objects, step.held
        if step.event is _SENTINEL:  # the state after the last real event
            t_end = float(session.gaze_t_s[-1]) if session.gaze_t_s.shape[0] else t_prev
            spans.append(span(max(t_end, t_prev)))
            break
        spans.append(span(step.event.t_s))
        t_prev = step.event.t_s
    return spans


# an event that is never applied: replay yields the state before it, i.e. after the real last event
_SENTINEL = SessionEvent(t_s=float("inf"), action="pick", object="\0end", piece="\0end")
