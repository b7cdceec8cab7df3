"""A pretend third-party distribution ("gazeintent-extras") with one gaze source and one predictor.

Tests install it through a fake entry point (monkeypatching ``importlib.metadata.distributions``),
so it registers exactly the way a real ``pip install gazeintent-extras`` would.
"""

from __future__ import annotations

import time
from threading import Event

from pydantic import Field

from gazeintent import hookimpl
from gazeintent.messages import GazeSample, TaskState
from gazeintent.roles import GazeOutput, GazeSource, PluginParams, Prediction, Predictor
from gazeintent.task import candidates

DISTRIBUTION = "gazeintent-extras"
calls: list[str] = []


class FixedGaze(GazeSource):
    """Gaze resting on one surface point, at a fixed rate."""

    class Params(PluginParams):
        x_mm: float = 100.0
        y_mm: float = 100.0
        rate_hz: float = Field(default=100.0, gt=0)

    def run(self, out: GazeOutput, stop: Event) -> None:
        assert isinstance(self.params, FixedGaze.Params)
        period = 1.0 / self.params.rate_hz
        while not stop.wait(period):
            out.gaze(t_device=time.time(), x_mm=self.params.x_mm, y_mm=self.params.y_mm, valid=True)


class UniformPredictor(Predictor):
    """Every candidate equally likely (a predictor that knows nothing)."""

    def __init__(self, params: PluginParams, context: object) -> None:
        super().__init__(params, context)  # type: ignore[arg-type]
        self.ids: list[str] = []
        self.phase: str = "pick"

    def on_task_state(self, state: TaskState) -> None:
        self.ids = [o.id for o in candidates(state)]
        self.phase = state.phase

    def on_gaze(self, sample: GazeSample) -> Prediction | None:
        if not self.ids or self.phase not in ("pick", "place"):
            return None
        p = 1.0 / len(self.ids)
        return Prediction(
            phase=self.phase, probabilities=dict.fromkeys(self.ids, p), window_end=sample.t_device
        )  # type: ignore[arg-type]


@hookimpl
def gazeintent_gaze_sources() -> dict[str, type[GazeSource]]:
    return {"fixed": FixedGaze}


@hookimpl
def gazeintent_predictors() -> dict[str, type[Predictor]]:
    return {"uniform": UniformPredictor}


@hookimpl
def gazeintent_node_started(node: str, plugin: str) -> None:
    calls.append(f"started {node} {plugin}")


@hookimpl
def gazeintent_node_stopped(node: str, stats: dict[str, object]) -> None:
    calls.append(f"stopped {node}")


@hookimpl
def gazeintent_configured(config: object) -> None:
    calls.append("configured")
