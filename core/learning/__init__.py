"""Learning the intention models: features, the SVM estimator, training, model files, evaluation.

The figure lives in :mod:`gazeintent.learning.plot` (imported on demand: it loads matplotlib).
"""

from gazeintent.learning.estimator import VapSVC
from gazeintent.learning.evaluation import EvalConfig, EvalResult, evaluate, parse_t_prior
from gazeintent.learning.features import FEATURE_SETS, LEARNED, PREDICTORS, f2_windows, session_profile
from gazeintent.learning.model_file import IntentModel, ModelFileError, load_model, save_model
from gazeintent.learning.training import HyperGrid, train_model

__all__ = [
    "FEATURE_SETS",
    "LEARNED",
    "PREDICTORS",
    "EvalConfig",
    "EvalResult",
    "HyperGrid",
    "IntentModel",
    "ModelFileError",
    "VapSVC",
    "evaluate",
    "f2_windows",
    "load_model",
    "parse_t_prior",
    "save_model",
    "session_profile",
    "train_model",
]
