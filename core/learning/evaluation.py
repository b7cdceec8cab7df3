"""The paper's evaluation: top-1 accuracy against time before the action, for each predictor.

For each fold, the learned predictors are trained (C, gamma chosen on the training folds only) on
t_prior = 0 windows of the training episodes; every test episode is then scored at every t_prior
of the sweep: the window of ``n_window`` ticks ending ``t_prior`` before the action, cut from the
session's attention profile, which is computed once per session (no VAP is recomputed per shift).

Top-1 counts the episode as correct when the chosen object has the highest probability; a tie
(e.g. no attention at all for ``dwell``) earns ``1 / n_tied`` when the chosen one is among the
tied, the expected score of breaking it at random. Hard cases follow the paper: ≥ 4 pick
candidates; 4 to 6 place candidates. Chance is the mean of 1 / k over the episodes.

Folds: grouped by participant by default (no participant in both train and test); ``group_by
"none"`` is the paper's plain k-fold over episodes (one person's episodes in both).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
from sklearn.model_selection import GroupKFold, KFold

from gazeintent import paper
from gazeintent.learning.features import (
    FEATURE_SETS,
    LEARNED,
    PREDICTORS,
    SessionProfile,
    dwell_probabilities,
    episode_windows,
    session_profile,
)
from gazeintent.learning.model_file import IntentModel
from gazeintent.learning.statistics import paired_comparison, two_way_anova
from gazeintent.learning.training import HyperGrid, fit_phase
from gazeintent.sessions import Episode, Session, episodes
from gazeintent.vap import VapParams

__all__ = [
    "EvalConfig",
    "EvalResult",
    "PhaseScores",
    "evaluate",
    "is_hard",
    "parse_t_prior",
]

FloatArray = npt.NDArray[np.float64]
Phase = Literal["pick", "place"]
PHASES: tuple[Phase, Phase] = ("pick", "place")
#: Episodes per block when building sweep features (bounds memory to ~100 MB).
_EPISODE_BLOCK = 24


def parse_t_prior(spec: str, rate_hz: float = paper.RATE_HZ) -> FloatArray:
    """Parse ``start:stop:step`` (s; ``step`` may be ``frame`` = 1 / rate_hz) into an inclusive sweep.

    :raises ValueError: with the expected form when ``spec`` does not parse.
    """
    parts = spec.split(":")
    try:
        if len(parts) == 1:
            return np.array([float(parts[0])])
        if len(parts) != 3:
            raise ValueError
        start, stop = float(parts[0]), float(parts[1])
        step = 1.0 / rate_hz if parts[2].strip() == "frame" else float(parts[2])
    except ValueError:
        raise ValueError(
            f"--t-prior {spec!r}: expected START:STOP:STEP in seconds, e.g. 0:3:0.0133 or 0:3:frame"
        ) from None
    if not (math.isfinite(start) and math.isfinite(stop) and step > 0 and stop >= start >= 0):
        raise ValueError(f"--t-prior {spec!r}: need 0 ≤ START ≤ STOP and STEP > 0")
    n = math.floor((stop - start) / step + 1e-9) + 1
    return np.asarray(start + step * np.arange(n), dtype=np.float64)


def is_hard(phase: Phase, n_candidates: int) -> bool:
    """The paper's low-chance cases: ≥ 4 pick candidates; 4–6 place candidates."""
    if phase == "pick":
        return n_candidates >= paper.HARD_CASE_PICK_CANDIDATES
    lo, hi = paper.HARD_CASE_PLACE_CANDIDATES
    return lo <= n_candidates <= hi


@dataclass(frozen=True)
class EvalConfig:
    """What to evaluate and how.

    :param predictors: names among ``huang``, ``stolzenwald``, ``dwell``.
    :param folds: outer folds.
    :param group_by: ``participant`` (grouped folds) or ``none`` (plain k-fold over episodes).
    :param t_prior_s: the sweep, s, shape (s,); the first value should be 0 for the paired test.
    :param grid: hyperparameter grid for the learned predictors.
    :param vap: VAP parameters (a given model's own are used for it).
    :param models: predictor → an already trained model to score without refitting.
    :param seed: seed of the plain k-fold shuffle and the calibration folds.
    """

    predictors: tuple[str, ...] = PREDICTORS
    folds: int = 5
    group_by: Literal["participant", "none"] = "participant"
    t_prior_s: FloatArray = field(default_factory=lambda: parse_t_prior("0:3:frame"))
    grid: HyperGrid = field(default_factory=HyperGrid)
    vap: VapParams = field(default_factory=VapParams)
    models: dict[str, IntentModel] = field(default_factory=dict)
    seed: int = 0


@dataclass
class PhaseScores:
    """One predictor's results for one phase.

    ``correct`` has shape (n_episodes, n_t_prior) in the order of ``EvalResult.episodes[phase]``;
    ``object_correct`` is the per-object (per candidate row) label accuracy at each t_prior.
    """

    correct: FloatArray
    object_correct: FloatArray
    folds: list[dict[str, Any]] = field(default_factory=list)


@dataclass
class EvalResult:
    """Everything :func:`evaluate` found; :meth:`to_json` gives the CLI's JSON."""

    config: EvalConfig
    episodes: dict[str, list[Episode]]
    scores: dict[str, dict[str, PhaseScores]]  # phase → predictor → scores
    n_sessions: int
    n_participants: int
    anova: dict[str, Any] = field(default_factory=dict)
    paired: dict[str, Any] = field(default_factory=dict)

    def hard_mask(self, phase: Phase) -> npt.NDArray[np.bool_]:
        return np.array([is_hard(phase, e.n_candidates) for e in self.episodes[phase]], dtype=bool)

    def chance(self, phase: Phase, *, hard: bool = False) -> float:
        eps = self.episodes[phase]
        k = np.array([e.n_candidates for e in eps], dtype=float)
        if hard:
            k = k[self.hard_mask(phase)]
        return float(np.mean(1.0 / k)) if k.size else float("nan")

    def curve(self, phase: Phase, predictor: str, *, hard: bool = False) -> FloatArray:
        c = self.scores[phase][predictor].correct
        if hard:
            c = c[self.hard_mask(phase)]
        return c.mean(axis=0) if c.shape[0] else np.full(c.shape[1], np.nan)

    def to_json(self) -> dict[str, Any]:
        """``{"pick": {pred: {t_prior, top1, top1_hard, n, n_hard, chance, chance_hard, object_accuracy}},
        "place": {...}, "anova": {...}, "paired": {...}, "meta": {...}}``."""
        out: dict[str, Any] = {}
        t = [round(float(v), 6) for v in self.config.t_prior_s]
        for phase in PHASES:
            n = len(self.episodes[phase])
            n_hard = int(self.hard_mask(phase).sum())
            out[phase] = {}
            for pred, sc in self.scores[phase].items():
                out[phase][pred] = {
                    "t_prior": t,
                    "top1": _floats(self.curve(phase, pred)),
                    "top1_hard": _floats(self.curve(phase, pred, hard=True)),
                    "n": [n] * len(t),
                    "n_hard": [n_hard] * len(t),
                    "chance": [self.chance(phase)] * len(t),
                    "chance_hard": [self.chance(phase, hard=True)] * len(t),
                    "object_accuracy": _floats(sc.object_correct),
                    "folds": sc.folds,
                }
        out["anova"] = self.anova
        out["paired"] = self.paired
        out["meta"] = {
            "folds": self.config.folds,
            "group_by": self.config.group_by,
            "predictors": list(self.config.predictors),
            "n_sessions": self.n_sessions,
            "n_participants": self.n_participants,
            "vap": {
                "sigma_mm": self.config.vap.sigma_mm,
                "window_s": self.config.vap.window_s,
                "rate_hz": self.config.vap.rate_hz,
            },
            "pretrained": sorted(self.config.models),
            "hard_cases": {
                "pick_min": paper.HARD_CASE_PICK_CANDIDATES,
                "place": list(paper.HARD_CASE_PLACE_CANDIDATES),
            },
        }
        return out


def _floats(a: FloatArray) -> list[float | None]:
    return [None if not math.isfinite(float(v)) else round(float(v), 6) for v in a]


def _top1_credit(proba: FloatArray, chosen: int) -> FloatArray:
    """Per shift: 1/n_tied if the chosen candidate ties for the highest probability, else 0.

    :param proba: shape (s, k). :returns: shape (s,).
    """
    best = proba.max(axis=1, keepdims=True)
    tied = np.isclose(proba, best, rtol=0, atol=1e-12)
    return np.where(tied[:, chosen], 1.0 / tied.sum(axis=1), 0.0)


def _fold_ids(eps: Sequence[Episode], cfg: EvalConfig) -> npt.NDArray[np.int64]:
    n = len(eps)
    fold = np.zeros(n, dtype=np.int64)
    if cfg.group_by == "participant":
        parts = sorted({e.participant for e in eps})
        if len(parts) < 2:
            raise ValueError(
                f"grouped folds need at least 2 participants, the dataset has {len(parts)}; "
                "use --group-by none"
            )
        groups = np.array([parts.index(e.participant) for e in eps])
        splitter = GroupKFold(n_splits=min(cfg.folds, len(parts)))
        for f, (_, test) in enumerate(splitter.split(np.zeros(n), groups=groups)):
            fold[test] = f
    else:
        if n < cfg.folds:
            raise ValueError(f"{n} episodes cannot fill {cfg.folds} folds; use fewer --folds")
        splitter2 = KFold(n_splits=cfg.folds, shuffle=True, random_state=cfg.seed)
        for f, (_, test) in enumerate(splitter2.split(np.zeros(n))):
            fold[test] = f
    return fold


Progress = Callable[[int], None]


def evaluate(sessions: Sequence[Session], cfg: EvalConfig, *, advance: Progress | None = None) -> EvalResult:
    """Run the evaluation (see the module docstring).

    :param sessions: the dataset.
    :param cfg: what to evaluate.
    :param advance: called with a count of finished work units (``work_units`` of them in total).
    :raises ValueError: for an unknown predictor or a dataset too small for the folds.
    """
    unknown = [p for p in cfg.predictors if p not in PREDICTORS]
    if unknown:
        raise ValueError(f"unknown predictor(s) {', '.join(unknown)}; choose from {', '.join(PREDICTORS)}")
    tick = advance or (lambda _n: None)
    # one profile per session per VAP parameter set (a pretrained model may bring its own)
    vap_of = {p: (cfg.models[p].vap if p in cfg.models else cfg.vap) for p in cfg.predictors}
    profile_cache: dict[VapParams, list[SessionProfile]] = {}
    for v in set(vap_of.values()):
        profile_cache[v] = [session_profile(s, v) for s in sessions]
    all_eps = [e for i, s in enumerate(sessions) for e in episodes(s, i)]
    eps_by_phase: dict[str, list[Episode]] = {ph: [e for e in all_eps if e.phase == ph] for ph in PHASES}
    scores: dict[str, dict[str, PhaseScores]] = {ph: {} for ph in PHASES}
    t_prior = np.asarray(cfg.t_prior_s, dtype=float)
    for phase in PHASES:
        eps = eps_by_phase[phase]
        if not eps:
            raise ValueError(f"the dataset has no {phase} episodes")
        fold = _fold_ids(eps, cfg)
        for pred in cfg.predictors:
            scores[phase][pred] = PhaseScores(
                correct=np.zeros((len(eps), t_prior.shape[0])), object_correct=np.zeros(t_prior.shape[0])
            )
        rows_total = 0
        for f in range(int(fold.max()) + 1):
            train = [e for e, ff in zip(eps, fold, strict=True) if ff != f]
            test_idx = np.flatnonzero(fold == f)
            models: dict[str, Any] = {}
            for pred in cfg.predictors:
                if pred in cfg.models:
                    models[pred] = getattr(cfg.models[pred], phase)
                elif pred in LEARNED:
                    fit = fit_phase(
                        pred,
                        phase,
                        profile_cache[vap_of[pred]],
                        train,
                        vap_of[pred],
                        cfg.grid,
                        random_state=cfg.seed,
                    )
                    models[pred] = fit.model
                    scores[phase][pred].folds.append(
                        {
                            "fold": f,
                            "C": fit.C,
                            "gamma": fit.gamma,
                            "inner_cv_top1": fit.cv_top1,
                            "n_train_episodes": fit.n_episodes,
                        }
                    )
                tick(1)
            rows_total += _score_fold(
                phase,
                [eps[i] for i in test_idx],
                test_idx,
                models,
                profile_cache,
                vap_of,
                t_prior,
                scores[phase],
                cfg,
            )
        for pred in cfg.predictors:
            scores[phase][pred].object_correct /= max(rows_total, 1)
    result = EvalResult(cfg, eps_by_phase, scores, len(sessions), len({s.participant for s in sessions}))
    _add_statistics(result)
    return result


def work_units(cfg: EvalConfig, n_folds: int) -> int:
    """How many ``advance`` units :func:`evaluate` reports (phases × folds × predictors)."""
    return 2 * n_folds * len(cfg.predictors)


def _score_fold(
    phase: Phase,
    test: list[Episode],
    test_idx: npt.NDArray[np.int64],
    models: dict[str, Any],
    profile_cache: dict[VapParams, list[SessionProfile]],
    vap_of: dict[str, VapParams],
    t_prior: FloatArray,
    out: dict[str, PhaseScores],
    cfg: EvalConfig,
) -> int:
    """Score the test episodes of one fold at every t_prior; returns the number of candidate rows."""
    n_rows = 0
    by_vap: dict[VapParams, list[str]] = {}
    for pred in cfg.predictors:
        by_vap.setdefault(vap_of[pred], []).append(pred)
    for v, preds in by_vap.items():
        need_f2 = any("F2" in FEATURE_SETS[p][phase] for p in preds)
        w = v.n_window
        rows_here = 0
        for start in range(0, len(test), _EPISODE_BLOCK):
            block = test[start : start + _EPISODE_BLOCK]
            feats = [
                episode_windows(profile_cache[v][e.session], e, t_prior, v, with_f2=need_f2) for e in block
            ]
            shapes = [f.shape[:2] for f in feats]  # (s, k)
            flat = np.concatenate([f.reshape(-1, f.shape[-1]) for f in feats])
            labels = np.concatenate(
                [np.tile(np.array([c == e.chosen for c in e.candidates]), t_prior.shape[0]) for e in block]
            )
            rows_here += int(labels.shape[0])
            for pred in preds:
                x = flat if "F2" in FEATURE_SETS[pred][phase] else flat[:, :w]
                if pred == "dwell":
                    proba_rows = np.concatenate([dwell_probabilities(f[..., :w]).reshape(-1) for f in feats])
                    label_pred = proba_rows >= 0.5
                else:
                    model = models[pred]
                    dec = model.raw_decision(x)
                    proba_rows = model.proba_from_decision(dec)[:, 1]
                    label_pred = dec > 0
                # per-object accuracy per t_prior: rows are (episode, shift, candidate) in C order
                ok = (label_pred == labels).astype(float)
                pos = 0
                for (s, k), e, gi in zip(shapes, block, test_idx[start : start + len(block)], strict=True):
                    p = proba_rows[pos : pos + s * k].reshape(s, k)
                    out[pred].object_correct += ok[pos : pos + s * k].reshape(s, k).sum(axis=1)
                    out[pred].correct[gi] = _top1_credit(p, e.candidates.index(e.chosen))
                    pos += s * k
        n_rows = max(n_rows, rows_here)
    # rows counted per shift: the per-t object accuracy divides by rows per shift
    return int(n_rows // max(int(t_prior.shape[0]), 1))


def _add_statistics(result: EvalResult) -> None:
    preds = list(result.config.predictors)
    svms = [p for p in ("huang", "stolzenwald") if p in preds]
    anova_models = svms if len(svms) == 2 else preds
    for phase in PHASES:
        hard = result.hard_mask(phase)
        subset = "hard" if hard.sum() >= 2 else "all"
        mask = hard if subset == "hard" else np.ones_like(hard)
        if len(anova_models) >= 2 and mask.sum() >= 2:
            data = {p: result.scores[phase][p].correct[mask] for p in anova_models}
            result.anova[phase] = {"subset": subset, **two_way_anova(data)}
        if len(svms) == 2 and mask.sum() >= 1:
            a = result.scores[phase]["huang"].correct[mask]
            b = result.scores[phase]["stolzenwald"].correct[mask]
            result.paired[phase] = {
                "subset": subset,
                **paired_comparison(a, b, names=("huang", "stolzenwald")),
            }
