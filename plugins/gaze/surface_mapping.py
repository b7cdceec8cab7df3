"""Trackers report gaze in their own units; this maps them onto the surface frame (mm, top-left, y down)."""

from __future__ import annotations

import math
from typing import Literal

__all__ = ["Units", "to_surface_mm"]

Units = Literal["mm", "normalized", "normalized_y_up", "px"]


def to_surface_mm(
    x: float,
    y: float,
    *,
    units: Units,
    surface_mm: tuple[float, float],
    screen_px: tuple[int, int] | None = None,
) -> tuple[float, float]:
    """Map a tracker's gaze point to the surface frame in mm.

    :param x: horizontal coordinate in ``units``.
    :param y: vertical coordinate in ``units``.
    :param units: ``mm`` (already surface mm), ``normalized`` (0..1, origin top-left, as Tobii's
        display area), ``normalized_y_up`` (0..1, origin bottom-left, as Pupil Labs' surfaces) or
        ``px`` (screen pixels, origin top-left; needs ``screen_px``).
    :param surface_mm: surface width and height in mm.
    :param screen_px: screen width and height in pixels, for ``px``.
    :returns: (x_mm, y_mm); NaN, NaN when the input is not finite.
    """
    if not (math.isfinite(x) and math.isfinite(y)):
        return math.nan, math.nan
    w, h = surface_mm
    if units == "mm":
        return x, y
    if units == "normalized":
        return x * w, y * h
    if units == "normalized_y_up":
        return x * w, (1.0 - y) * h
    if screen_px is None:
        raise ValueError("units 'px' need screen_px (width, height in pixels)")
    return x / screen_px[0] * w, y / screen_px[1] * h
