"""Hyperparameter choice on training data only, and the trained model's metadata."""

from __future__ import annotations

import numpy as np
from predictor_sessions import make_session

from gazeintent.learning.training import HyperGrid, episode_top1, train_model
from gazeintent.vap import VapParams


def test_episode_top1_counts_the_best_row_per_episode() -> None:
    scores = np.array([0.9, 0.1, 0.2, 0.8, 0.5])
    y = np.array([1, 0, 1, 0, 0])
    ep = np.array([0, 0, 1, 1, 1])
    assert episode_top1(scores, y, ep) == 0.5


def test_train_model_records_choice_and_scores() -> None:
    sessions = [make_session(i, participant=f"p{i % 3}", trial=str(i), n_episodes=5) for i in range(6)]
    grid = HyperGrid(C=(0.1, 1.0), gamma_factor=(1.0,), inner_folds=2)
    model = train_model("stolzenwald", sessions, VapParams(), grid, metadata={"dataset": "synthetic"})
    assert model.pick.n_features_in_ == 600
    assert model.place.n_features_in_ == 300
    meta = model.metadata
    assert meta["dataset"] == "synthetic"
    assert meta["pick"]["C"] in (0.1, 1.0)
    assert set(meta["pick"]["grid_scores"]) == {"C=0.1,gamma×1", "C=1,gamma×1"}
    assert 0.0 <= meta["pick"]["cv_top1"] <= 1.0
    assert meta["participants"] == ["p0", "p1", "p2"]


def test_fixed_grid_skips_the_search() -> None:
    sessions = [make_session(i, participant=f"p{i}", n_episodes=4) for i in range(2)]
    model = train_model("huang", sessions, VapParams(), HyperGrid(C=(1.0,), gamma_factor=(1.0,)))
    assert model.metadata["pick"]["cv_top1"] is None
    assert model.pick.n_features_in_ == 300
