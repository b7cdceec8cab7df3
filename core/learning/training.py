"""Training the intention models: choose C and gamma by cross-validation, fit one SVM per phase.

Hyperparameters are chosen on the training data only (inside each outer fold during evaluation):
an inner :class:`~sklearn.model_selection.GroupKFold` by participant (by episode when there are
too few participants) scores every (C, gamma) of the grid by the *per-episode top-1 accuracy* —
the candidate with the highest decision value must be the chosen one — which is what the model is
used for and is insensitive to the 1:(k−1) class imbalance. The squared distances are computed
once per phase; each gamma is one ``exp`` of them, each fit a precomputed-kernel SVC.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
from sklearn.model_selection import GroupKFold
from sklearn.svm import SVC

from gazeintent.learning.estimator import VapSVC, sq_distances
from gazeintent.learning.features import (
    FEATURE_SETS,
    LEARNED,
    SessionProfile,
    feature_matrix,
    session_profile,
)
from gazeintent.learning.model_file import IntentModel
from gazeintent.sessions import Episode, Session, episodes
from gazeintent.vap import VapParams

__all__ = ["HyperGrid", "PhaseFit", "episode_top1", "fit_phase", "select_hyperparameters", "train_model"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
Phase = Literal["pick", "place"]


@dataclass(frozen=True)
class HyperGrid:
    """The (C, gamma) grid; gamma is given as multiples of the ``"scale"`` value 1/(n_features·var).

    A grid with one C and one factor skips the search (used for the quick default model).
    """

    C: tuple[float, ...] = (0.1, 1.0, 10.0)
    gamma_factor: tuple[float, ...] = (0.25, 1.0, 4.0)
    inner_folds: int = 2

    @property
    def fixed(self) -> bool:
        return len(self.C) == 1 and len(self.gamma_factor) == 1


@dataclass(frozen=True)
class PhaseFit:
    """A fitted phase model and how it was chosen."""

    model: VapSVC
    C: float
    gamma: float
    cv_top1: float | None  # inner-CV top-1 of the chosen (C, gamma); None when the grid is fixed
    grid_scores: dict[str, float] = field(default_factory=dict)  # "C=…,gamma×…" → inner-CV top-1
    n_episodes: int = 0
    n_rows: int = 0


def episode_top1(scores: FloatArray, y: IntArray, episode: IntArray) -> float:
    """Fraction of episodes whose highest-scoring row is the chosen one (ties: first row wins)."""
    order = np.lexsort((-scores, episode))  # by episode, best score first
    ep_sorted = episode[order]
    first = np.ones(order.shape[0], dtype=bool)
    first[1:] = ep_sorted[1:] != ep_sorted[:-1]
    return float(y[order][first].mean()) if first.any() else 0.0


def select_hyperparameters(
    x: FloatArray, y: IntArray, episode: IntArray, groups: IntArray, grid: HyperGrid
) -> tuple[float, float, float | None, dict[str, float]]:
    """Choose (C, gamma) by inner grouped CV on these training rows only.

    Parameters
    ----------
    x : shape (n, d)
    y : shape (n,), 1 = chosen.
    episode : shape (n,), episode index of each row (rows of an episode stay together).
    groups : shape (n,), participant index of each row (inner folds group by it).
    grid : HyperGrid

    Returns
    -------
    (C, gamma, inner-CV top-1 of the choice or None when fixed, score per grid point).
    """
    var = float(x.var())
    scale = 1.0 / (x.shape[1] * var) if var > 0 else 1.0
    if grid.fixed:
        return grid.C[0], grid.gamma_factor[0] * scale, None, {}
    split_groups = groups if np.unique(groups).shape[0] >= grid.inner_folds else episode
    n_splits = min(grid.inner_folds, int(np.unique(split_groups).shape[0]))
    if n_splits < 2:
        return grid.C[0], grid.gamma_factor[0] * scale, None, {}
    folds = list(GroupKFold(n_splits=n_splits).split(x, y, split_groups))
    d2 = sq_distances(x, x)
    per_point: dict[tuple[float, float], list[float]] = {
        (c, f): [] for f in grid.gamma_factor for c in grid.C
    }
    d2 = d2.astype(np.float32)  # the kernels below only rank grid points; the final fit is double
    for train, test in folds:
        if np.unique(y[train]).shape[0] < 2:
            continue
        d_tr = np.take(np.take(d2, train, axis=0), train, axis=1)
        d_te = np.take(np.take(d2, test, axis=0), train, axis=1)
        for factor in grid.gamma_factor:
            g = np.float32(-factor * scale)
            k_tr = np.exp(g * d_tr).astype(np.float64)
            k_te = np.exp(g * d_te).astype(np.float64)
            for c in grid.C:
                svc = SVC(kernel="precomputed", C=c, class_weight="balanced")
                svc.fit(k_tr, y[train])
                dec = svc.decision_function(k_te)
                per_point[(c, factor)].append(episode_top1(dec, y[test], episode[test]))
    scores: dict[str, float] = {}
    best: tuple[float, float, float] | None = None
    for factor in grid.gamma_factor:  # order: smaller gamma, then smaller C win ties
        for c in grid.C:
            values = per_point[(c, factor)]
            score = float(np.mean(values)) if values else 0.0
            scores[f"C={c:g},gamma×{factor:g}"] = score
            if best is None or score > best[0]:
                best = (score, c, factor * scale)
    assert best is not None
    return best[1], best[2], best[0], scores


def fit_phase(
    predictor: str,
    phase: Phase,
    profiles_: Sequence[SessionProfile],
    eps: Sequence[Episode],
    params: VapParams,
    grid: HyperGrid,
    *,
    random_state: int = 0,
) -> PhaseFit:
    """Fit the ``predictor``'s model for ``phase`` on these episodes (t_prior = 0 windows).

    :raises ValueError: when the predictor does not learn or the episodes cannot train a classifier.
    """
    if predictor not in LEARNED:
        raise ValueError(f"predictor {predictor!r} does not learn; the learned ones are {', '.join(LEARNED)}")
    chosen = [e for e in eps if e.phase == phase and e.n_candidates >= 2]
    with_f2 = "F2" in FEATURE_SETS[predictor][phase]
    x, y, ep_idx = feature_matrix(list(profiles_), chosen, params, with_f2=with_f2)
    if x.shape[0] == 0 or np.unique(y).shape[0] < 2:
        raise ValueError(
            f"no {phase} episodes with two or more candidates to train on; record or simulate more sessions"
        )
    participants = {p: i for i, p in enumerate(sorted({e.participant for e in chosen}))}
    groups = np.array([participants[chosen[i].participant] for i in ep_idx], dtype=np.int64)
    c, gamma, cv_top1, table = select_hyperparameters(x, y, ep_idx, groups, grid)
    model = VapSVC(C=c, gamma=gamma, random_state=random_state).fit(x, y)
    return PhaseFit(model, c, gamma, cv_top1, table, len(chosen), int(x.shape[0]))


ProgressFn = Callable[[str], None]


def train_model(
    predictor: str,
    sessions: Sequence[Session],
    params: VapParams,
    grid: HyperGrid,
    *,
    metadata: dict[str, Any] | None = None,
    progress: ProgressFn | None = None,
) -> IntentModel:
    """Train ``predictor`` (pick and place) on all episodes of ``sessions``.

    :param metadata: extra metadata to store (dataset path and hash, preset, ...).
    :param progress: called with a short label before each phase.
    """
    profiles_ = [session_profile(s, params) for s in sessions]
    eps = [e for i, s in enumerate(sessions) for e in episodes(s, i)]
    fits: dict[str, PhaseFit] = {}
    for phase in ("pick", "place"):
        if progress is not None:
            progress(f"{predictor} {phase}")
        fits[phase] = fit_phase(predictor, phase, profiles_, eps, params, grid)
    meta: dict[str, Any] = dict(metadata or {})
    meta.update(
        {
            "n_sessions": len(sessions),
            "participants": sorted({s.participant for s in sessions}),
            "grid": {
                "C": list(grid.C),
                "gamma_factor": list(grid.gamma_factor),
                "inner_folds": grid.inner_folds,
            },
            "class_weight": "balanced",
        }
    )
    for phase, fit in fits.items():
        meta[phase] = {
            "C": fit.C,
            "gamma": fit.gamma,
            "cv_top1": fit.cv_top1,
            "grid_scores": fit.grid_scores,
            "n_episodes": fit.n_episodes,
            "n_rows": fit.n_rows,
            "n_support": int(fit.model.support_vectors_.shape[0]),
        }
    return IntentModel(predictor, fits["pick"].model, fits["place"].model, params, meta)
