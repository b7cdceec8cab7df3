"""Tracker units onto the surface frame."""

from __future__ import annotations

import math

import pytest

from gazeintent.plugins.gaze.surface_mapping import to_surface_mm

SIZE = (800.0, 400.0)


@pytest.mark.parametrize(
    ("units", "point", "expected"),
    [
        ("mm", (12.0, 34.0), (12.0, 34.0)),
        ("normalized", (0.25, 0.5), (200.0, 200.0)),
        ("normalized_y_up", (0.25, 0.75), (200.0, 100.0)),
    ],
)
def test_units(units: str, point: tuple[float, float], expected: tuple[float, float]) -> None:
    assert to_surface_mm(*point, units=units, surface_mm=SIZE) == expected  # type: ignore[arg-type]


def test_pixels_and_non_finite() -> None:
    assert to_surface_mm(960, 540, units="px", surface_mm=SIZE, screen_px=(1920, 1080)) == (400.0, 200.0)
    with pytest.raises(ValueError, match="screen_px"):
        to_surface_mm(1, 1, units="px", surface_mm=SIZE)
    x, y = to_surface_mm(math.nan, 1.0, units="normalized", surface_mm=SIZE)
    assert math.isnan(x) and math.isnan(y)
