"""A fake GazeOutput for gaze-source tests that also plays the task node.

Events go through a real :class:`gazeintent.task.BlockCopyTask`, and every applied event is
answered with the new TaskState through the source's ``on_task_state`` — what the task node does
on the bus.
"""

from __future__ import annotations

from typing import Any

from gazeintent.roles import GazeSource
from gazeintent.task import BlockCopyTask, TaskRuleError


class TaskNodeOutput:
    """Collects gaze, events and poses; applies events to ``task`` and reports the state back.

    With ``applies=False`` it plays a task node that drops every event.
    """

    def __init__(
        self, task: BlockCopyTask, source: GazeSource | None = None, *, applies: bool = True
    ) -> None:
        self.task = task
        self.applies = applies
        self.source = source
        self.gazes: list[dict[str, Any]] = []
        self.events: list[dict[str, Any]] = []
        self.poses: list[dict[str, Any]] = []
        self.refused: list[str] = []
        self.seq = 0

    def gaze(self, **sample: Any) -> None:
        self.gazes.append(sample)

    def handle_pose(self, **pose: Any) -> None:
        self.poses.append(pose)

    def task_event(self, **event: Any) -> None:
        self.events.append(event)
        if not self.applies:  # a task node that ignores the events: its state never moves
            return
        try:
            self.task.apply(event["t"], event["action"], event.get("object"), event.get("piece"))
        except TaskRuleError as err:
            self.refused.append(str(err))
            return
        self.seq += 1
        if self.source is not None:
            self.source.on_task_state(self.task.state_message(event["t"], seq=self.seq))
