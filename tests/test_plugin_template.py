"""The plugin template in docs/ works: registered as an installed distribution, its test passes."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from fake_distributions import FakeDist, FakeEntryPoint, install_fake

import gazeintent.messages
import gazeintent.plugin_host  # noqa: F401

TEMPLATE = Path(__file__).parent.parent / "docs" / "plugin-template"


def test_template_plugin_passes_its_own_test(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.syspath_prepend(str(TEMPLATE / "src"))
    install_fake(
        monkeypatch, FakeDist("gazeintent-nearest", [FakeEntryPoint("nearest", "gazeintent_nearest")])
    )
    monkeypatch.setenv("GAZEINTENT_LOAD_PLUGINS", "gazeintent-nearest")
    namespace: dict[str, object] = {}
    code = (TEMPLATE / "tests" / "test_nearest.py").read_text(encoding="utf-8")
    exec(compile(code, "test_nearest.py", "exec"), namespace)
    namespace["test_nearest_is_found_and_predicts"]()  # type: ignore[operator]
    sys.modules.pop("gazeintent_nearest", None)
