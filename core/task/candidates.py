"""Candidate sets of the block-copy task (DESIGN §6).

Pick candidates are the stock pieces still available; place candidates are the open pattern
locations whose kind matches the held piece.
"""

from __future__ import annotations

from collections.abc import Iterable

from gazeintent.messages import TaskObject, TaskState

__all__ = ["candidates", "pick_candidates", "place_candidates"]


def pick_candidates(objects: Iterable[TaskObject]) -> list[TaskObject]:
    """Stock pieces that can be picked now (state ``available``), in input order."""
    return [o for o in objects if o.role == "stock" and o.state == "available"]


def place_candidates(objects: Iterable[TaskObject], held_kind: int) -> list[TaskObject]:
    """Open targets of kind ``held_kind``, in input order."""
    return [o for o in objects if o.role == "target" and o.state == "open" and o.kind == held_kind]


def candidates(state: TaskState) -> list[TaskObject]:
    """The candidates of the state's phase: pick → available stock, place → matching open targets."""
    if state.phase == "pick":
        return pick_candidates(state.objects)
    if state.phase == "place" and state.held is not None:
        by_id = {o.id: o for o in state.objects}
        held = by_id.get(state.held)
        return [] if held is None else place_candidates(state.objects, held.kind)
    return []
