"""Fake installed distributions with entry points, as pluggy's own tests do it."""

from __future__ import annotations

import importlib.metadata
from dataclasses import dataclass, field
from typing import Any

import pytest

__all__ = ["FakeDist", "FakeEntryPoint", "install_fake"]


@dataclass
class FakeEntryPoint:
    name: str
    value: str
    group: str = "gazeintent"

    def load(self) -> Any:
        module, _, attr = self.value.partition(":")
        loaded = importlib.import_module(module)
        return getattr(loaded, attr) if attr else loaded


@dataclass
class FakeDist:
    name: str
    entry_points: list[FakeEntryPoint] = field(default_factory=list)

    @property
    def metadata(self) -> dict[str, str]:
        return {"name": self.name}


def install_fake(monkeypatch: pytest.MonkeyPatch, *dists: FakeDist) -> None:
    """Make ``importlib.metadata.distributions()`` list ``dists`` (and nothing else)."""
    monkeypatch.setattr(importlib.metadata, "distributions", lambda: list(dists))
