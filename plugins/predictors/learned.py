"""What ``huang`` and ``stolzenwald`` share: a trained model file (or the cached default) and its SVMs."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar, Literal

import numpy as np
import numpy.typing as npt

from gazeintent.learning.default_model import ensure_default_model
from gazeintent.learning.features import FEATURE_SETS, f2_windows
from gazeintent.learning.model_file import IntentModel, load_model
from gazeintent.plugins.predictors.online import OnlineVapPredictor
from gazeintent.roles import PluginContext, PluginParams

__all__ = ["LearnedParams", "LearnedPredictor"]


class LearnedParams(PluginParams):
    """Parameters of a learned predictor.

    :param model: a model file from ``gazeintent train`` (None: the cached default in
        ``<data_dir>/models``, trained from simulated sessions on first use).
    :param preset: simulator preset of the default model (``lab`` or ``realistic``).
    :param seed: seed of the default model's simulated study.
    """

    model: Path | None = None
    preset: Literal["lab", "realistic"] = "lab"
    seed: int = 0


class LearnedPredictor(OnlineVapPredictor):
    """An SVM per phase over the features of :data:`gazeintent.learning.features.FEATURE_SETS`."""

    name: ClassVar[str] = ""
    Params = LearnedParams

    def __init__(self, params: LearnedParams, context: PluginContext) -> None:
        if params.model is not None:
            model = load_model(params.model, predictor=self.name)
        else:
            model = ensure_default_model(
                self.name, context.data_dir, preset=params.preset, seed=params.seed, log=context.log
            )
        self.model: IntentModel = model
        super().__init__(params, context, model.vap)

    def features(self, phase: Literal["pick", "place"]) -> npt.NDArray[np.float64]:
        """Rows of the current candidates for ``phase``'s model, shape (k, W) or (k, 2W)."""
        f1 = self.candidate_windows()
        if "F2" not in FEATURE_SETS[self.name][phase]:
            return f1
        tw, kinds = self.open_target_windows()
        return np.concatenate([f1, f2_windows(tw, kinds, self.candidate_kinds)], axis=1)

    def score(self, phase: Literal["pick", "place"]) -> npt.NDArray[np.float64]:
        svm = self.model.pick if phase == "pick" else self.model.place
        decision = svm.raw_decision(np.ascontiguousarray(self.features(phase)))
        proba: npt.NDArray[np.float64] = svm.proba_from_decision(decision)[:, 1]
        return proba
