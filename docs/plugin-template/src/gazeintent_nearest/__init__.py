"""A template gazeintent plugin: predictor ``nearest`` (P(chosen) falls off with gaze distance).

Copy this folder, rename the package and the entry point, and replace the logic.
"""

from __future__ import annotations

import math

from pydantic import Field

from gazeintent import hookimpl
from gazeintent.messages import GazeSample, TaskState
from gazeintent.roles import PluginContext, PluginParams, Prediction, Predictor
from gazeintent.task import candidates


class NearestParams(PluginParams):
    """:param scale_mm: distance at which a candidate's weight falls to 1/e (mm)."""

    scale_mm: float = Field(default=80.0, gt=0)


class Nearest(Predictor):
    """The candidate nearest to the latest valid gaze point is the most likely."""

    Params = NearestParams

    def __init__(self, params: PluginParams, context: PluginContext) -> None:
        super().__init__(params, context)
        assert isinstance(params, NearestParams)
        self.scale_mm = params.scale_mm
        self.state: TaskState | None = None

    def on_task_state(self, state: TaskState) -> None:
        self.state = state

    def on_gaze(self, sample: GazeSample) -> Prediction | None:
        if self.state is None or self.state.phase == "done" or not sample.valid:
            return None
        objects = candidates(self.state)
        if not objects:
            return None
        weights = {
            o.id: math.exp(-math.hypot(o.x_mm - sample.x_mm, o.y_mm - sample.y_mm) / self.scale_mm)
            for o in objects
        }
        total = sum(weights.values()) or 1.0
        probabilities = {k: v / total for k, v in weights.items()}
        return Prediction(phase=self.state.phase, probabilities=probabilities, window_end=sample.t_device)


@hookimpl
def gazeintent_predictors() -> dict[str, type[Predictor]]:
    """Provide the ``nearest`` predictor."""
    return {"nearest": Nearest}
