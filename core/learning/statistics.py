"""Statistics of the evaluation: the paper's two-factor ANOVA and a paired test between two models.

The paper applies "a two-factorial ANOVA [...] where the prediction time t relative to the action
and the model were set as the independent factors and the performance as dependent variable". We
do the same on per-episode correctness: every (t_prior, model) cell holds the same episodes, so the
design is balanced and the sums of squares follow from cell means (no 600 000-row design matrix).
Like the paper, it treats the cells as independent samples although the same episodes recur in
every cell (a repeated-measures design); the paired test below respects the pairing.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import stats

__all__ = ["paired_comparison", "two_way_anova"]

FloatArray = npt.NDArray[np.float64]


def two_way_anova(correct: dict[str, FloatArray]) -> dict[str, Any]:
    """Balanced two-way ANOVA with replication: factors t_prior and model, response correctness.

    Parameters
    ----------
    correct : model name → shape (n_episodes, n_t_prior)
        Correctness (0..1) of each episode at each t_prior; same episodes for every model.

    Returns
    -------
    ``{"models", "n_episodes", "n_t_prior", "t_prior": {...}, "model": {...}, "interaction": {...},
    "residual": {...}}`` with ``df``, ``sum_sq`` and (for the factors) ``F`` and ``p`` per effect.
    """
    names = list(correct)
    if len(names) < 2:
        raise ValueError("the ANOVA needs at least two models")
    data = np.stack([np.asarray(correct[m], dtype=float) for m in names])  # (b, n, a)
    b, n, a = data.shape
    if n < 2:
        raise ValueError("the ANOVA needs at least two episodes per cell")
    grand = data.mean()
    mean_model = data.mean(axis=(1, 2))  # (b,)
    mean_t = data.mean(axis=(0, 1))  # (a,)
    mean_cell = data.mean(axis=1)  # (b, a)
    ss_model = a * n * float(((mean_model - grand) ** 2).sum())
    ss_t = b * n * float(((mean_t - grand) ** 2).sum())
    inter = mean_cell - mean_model[:, None] - mean_t[None, :] + grand
    ss_inter = n * float((inter**2).sum())
    ss_res = float(((data - mean_cell[:, None, :]) ** 2).sum())
    df_model, df_t = b - 1, a - 1
    df_inter, df_res = df_model * df_t, a * b * (n - 1)
    ms_res = ss_res / df_res if df_res > 0 else float("nan")

    def effect(ss: float, df: int) -> dict[str, float]:
        if df == 0:
            return {"df": 0, "sum_sq": ss, "F": float("nan"), "p": float("nan")}
        if not ms_res > 0:
            return {"df": df, "sum_sq": ss, "F": float("nan"), "p": float("nan")}
        f = (ss / df) / ms_res
        return {"df": df, "sum_sq": ss, "F": float(f), "p": float(stats.f.sf(f, df, df_res))}

    return {
        "models": names,
        "n_episodes": n,
        "n_t_prior": a,
        "t_prior": effect(ss_t, df_t),
        "model": effect(ss_model, df_model),
        "interaction": effect(ss_inter, df_inter),
        "residual": {"df": df_res, "sum_sq": ss_res},
        "mean_correct": {m: float(v) for m, v in zip(names, mean_model, strict=True)},
    }


def paired_comparison(a: FloatArray, b: FloatArray, *, names: tuple[str, str]) -> dict[str, Any]:
    """Compare two models on the same episodes.

    Parameters
    ----------
    a, b : shape (n_episodes, n_t_prior)
        Correctness of each model; column 0 must be t_prior = 0.
    names : the two models' names.

    Returns
    -------
    A paired t-test on each episode's mean correctness over the sweep (``t``, ``p``, ``mean_diff`` =
    b − a) and an exact McNemar test at t_prior = 0 (``b_only`` / ``a_only`` counts, ``p``).
    """
    ma, mb = a.mean(axis=1), b.mean(axis=1)
    diff = mb - ma
    if diff.shape[0] < 2 or np.allclose(diff, diff[0]):
        t_stat, p_t = (0.0, 1.0) if np.allclose(diff, 0) else (float("inf") * np.sign(diff[0]), 0.0)
    else:
        res = stats.ttest_rel(mb, ma)
        t_stat, p_t = float(res.statistic), float(res.pvalue)
    ra, rb = a[:, 0] > 0.5, b[:, 0] > 0.5
    a_only, b_only = int(np.sum(ra & ~rb)), int(np.sum(rb & ~ra))
    p_mc = (
        float(stats.binomtest(min(a_only, b_only), a_only + b_only, 0.5).pvalue) if a_only + b_only else 1.0
    )
    return {
        "models": list(names),
        "paired_t": {
            "t": t_stat,
            "p": p_t,
            "mean_diff": float(diff.mean()),
            "n_episodes": int(diff.shape[0]),
        },
        "mcnemar_t0": {f"{names[0]}_only": a_only, f"{names[1]}_only": b_only, "p": p_mc},
    }
