"""``dwell``: the no-learning floor — attention summed over the window, normalised over candidates."""

from __future__ import annotations

from typing import Literal

import numpy as np
import numpy.typing as npt
from pydantic import Field

from gazeintent import paper
from gazeintent.learning.features import dwell_probabilities
from gazeintent.plugins.predictors.online import OnlineVapPredictor
from gazeintent.roles import PluginContext, PluginParams
from gazeintent.vap import VapParams

__all__ = ["DwellPredictor"]


class DwellPredictor(OnlineVapPredictor):
    """P(chosen) of a candidate = its attention over the last window / the candidates' total."""

    class Params(PluginParams):
        """Kernel width ``sigma_mm`` (mm), window ``window_s`` (s) and model rate ``rate_hz`` (Hz)."""

        sigma_mm: float = Field(default=paper.SIGMA_MM, gt=0)
        window_s: float = Field(default=paper.WINDOW_S, gt=0)
        rate_hz: float = Field(default=paper.RATE_HZ, gt=0)

    def __init__(self, params: DwellPredictor.Params, context: PluginContext) -> None:
        super().__init__(params, context, VapParams(params.sigma_mm, params.window_s, params.rate_hz))

    def score(self, phase: Literal["pick", "place"]) -> npt.NDArray[np.float64]:
        return dwell_probabilities(self.candidate_windows())
