"""VapSVC: scikit-learn's estimator checks, and the fast path equals the calibrated classifier's own."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.utils.estimator_checks import check_estimator

from gazeintent.learning.estimator import VapSVC, rbf_kernel, sq_distances


def test_check_estimator_passes() -> None:
    results = check_estimator(VapSVC(), on_fail=None, on_skip=None)
    failed = [(r["check_name"], str(r["exception"])[:200]) for r in results if r["status"] == "failed"]
    assert failed == []


def _data(n: int = 240, d: int = 30) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    x = rng.random((n, d))
    y = (x[:, :3].sum(axis=1) + 0.3 * rng.random(n) > 1.9).astype(int)
    return x, y


def test_fast_probabilities_equal_the_calibrated_classifier() -> None:
    x, y = _data()
    model = VapSVC(C=1.0).fit(x, y)
    np.testing.assert_allclose(model.predict_proba(x), model.reference_predict_proba(x), atol=1e-9, rtol=0)


def test_single_precision_decisions_are_close() -> None:
    x, y = _data()
    model = VapSVC().fit(x, y)
    np.testing.assert_allclose(model.raw_decision(x, single=True), model.raw_decision(x), atol=1e-4)


def test_predict_follows_the_margin() -> None:
    x, y = _data()
    model = VapSVC().fit(x, y)
    assert np.array_equal(model.predict(x), (model.decision_function(x) > 0).astype(int))
    assert model.score(x, y) > 0.8


def test_kernel_matches_the_definition() -> None:
    rng = np.random.default_rng(1)
    a, b = rng.random((5, 4)), rng.random((3, 4))
    expected = np.exp(-0.5 * ((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=2))
    np.testing.assert_allclose(rbf_kernel(a, b, 0.5), expected, atol=1e-12)
    assert (sq_distances(a, a) >= 0).all()


def test_multiclass_and_tiny_classes_are_refused_clearly() -> None:
    x, _ = _data(30)
    with pytest.raises(ValueError, match="Only binary classification"):
        VapSVC().fit(x, np.arange(30) % 3)
    y = np.zeros(30, dtype=int)
    y[0] = 1
    with pytest.raises(ValueError, match="at least 2 rows of each class"):
        VapSVC().fit(x, y)
