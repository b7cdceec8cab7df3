"""The default model: trained from simulated sessions once, then found in the cache."""

from __future__ import annotations

import logging
from pathlib import Path

import pytest

from gazeintent.learning.default_model import default_model_path, ensure_default_model


def test_first_use_trains_and_caches_then_loads(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.INFO, logger="gazeintent")
    model = ensure_default_model("huang", tmp_path, participants=2, trials=1, show_progress=False)
    path = default_model_path(tmp_path, "huang", "lab", 0)
    assert path.is_file()
    assert model.metadata["preset"] == "lab"
    assert "training one from a simulated lab study" in caplog.text
    caplog.clear()
    again = ensure_default_model("huang", tmp_path, participants=2, trials=1, show_progress=False)
    assert "training" not in caplog.text
    assert again.metadata["pick"] == model.metadata["pick"]


def test_an_unusable_cache_is_replaced(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    path = default_model_path(tmp_path, "huang", "lab", 0)
    path.parent.mkdir(parents=True)
    path.write_bytes(b"junk")
    ensure_default_model("huang", tmp_path, participants=2, trials=1, show_progress=False)
    assert "cached default model unusable" in caplog.text
