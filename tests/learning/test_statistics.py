"""The balanced two-way ANOVA agrees with statsmodels; the paired test handles identical models."""

from __future__ import annotations

import numpy as np
import pytest

from gazeintent.learning.statistics import paired_comparison, two_way_anova


def test_anova_matches_statsmodels() -> None:
    pd = pytest.importorskip("pandas")
    smf = pytest.importorskip("statsmodels.formula.api")
    sm = pytest.importorskip("statsmodels.api")
    rng = np.random.default_rng(0)
    a = (rng.random((20, 4)) < np.array([0.9, 0.7, 0.5, 0.3])).astype(float)
    b = (rng.random((20, 4)) < np.array([0.95, 0.8, 0.6, 0.35])).astype(float)
    ours = two_way_anova({"a": a, "b": b})
    rows = [(m, t, v) for m, arr in (("a", a), ("b", b)) for (_, t), v in np.ndenumerate(arr)]
    df = pd.DataFrame(rows, columns=["model", "t", "y"])
    table = sm.stats.anova_lm(smf.ols("y ~ C(t) * C(model)", data=df).fit(), typ=2)
    assert ours["model"]["F"] == pytest.approx(table.loc["C(model)", "F"], rel=1e-9)
    assert ours["t_prior"]["p"] == pytest.approx(table.loc["C(t)", "PR(>F)"], rel=1e-6)
    assert ours["interaction"]["F"] == pytest.approx(table.loc["C(t):C(model)", "F"], rel=1e-9)


def test_paired_comparison() -> None:
    a = np.array([[1.0, 0.0], [0.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    same = paired_comparison(a, a.copy(), names=("x", "y"))
    assert same["paired_t"]["p"] == 1.0 and same["mcnemar_t0"]["p"] == 1.0
    better = paired_comparison(a, np.ones_like(a), names=("x", "y"))
    assert better["paired_t"]["mean_diff"] > 0
    assert better["mcnemar_t0"]["y_only"] == 2
