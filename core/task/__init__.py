"""The block-copy task of the paper: layout, rules, candidate sets (not a plugin)."""

from gazeintent.task.candidates import candidates, pick_candidates, place_candidates
from gazeintent.task.layout import TaskLayoutParams, generate_layout
from gazeintent.task.rules import BlockCopyTask, RecordedEvent, TaskRuleError

__all__ = [
    "BlockCopyTask",
    "RecordedEvent",
    "TaskLayoutParams",
    "TaskRuleError",
    "candidates",
    "generate_layout",
    "pick_candidates",
    "place_candidates",
]
