"""Plane geometry of footprints on the table: rotated rectangles ``((cx, cy), (sx, sy), yaw)``."""

from __future__ import annotations

import math

#: Overlaps smaller than this (metres) are contact, not interpenetration.
OVERLAP_TOLERANCE = 1e-3

#: A rectangle on the table: centre (x, y), full size (x, y) along its own axes, yaw (rad).
Rect = tuple[tuple[float, float], tuple[float, float], float]


def rects_overlap(a: Rect, b: Rect, tolerance: float = OVERLAP_TOLERANCE) -> bool:
    """Whether two rotated rectangles overlap by more than ``tolerance`` (m), by the separating-axis test."""
    (ca, sa, ya), (cb, sb, yb) = a, b
    axes = [(math.cos(ya), math.sin(ya)), (-math.sin(ya), math.cos(ya)), (math.cos(yb), math.sin(yb)), (-math.sin(yb), math.cos(yb))]
    d = (cb[0] - ca[0], cb[1] - ca[1])

    def radius(size, yaw, ax):
        ux, uy = math.cos(yaw), math.sin(yaw)
        return size[0] / 2 * abs(ux * ax[0] + uy * ax[1]) + size[1] / 2 * abs(-uy * ax[0] + ux * ax[1])

    for ax in axes:
        if abs(d[0] * ax[0] + d[1] * ax[1]) + tolerance >= radius(sa, ya, ax) + radius(sb, yb, ax):
            return False
    return True


def rect_distance(point, rect: Rect) -> float:
    """The distance (m) from ``point`` (x, y) to the rotated rectangle ``rect``, 0 inside it."""
    (cx, cy), (sx, sy), yaw = rect
    dx, dy = point[0] - cx, point[1] - cy
    c, s = math.cos(yaw), math.sin(yaw)
    u, v = abs(c * dx + s * dy) - sx / 2, abs(-s * dx + c * dy) - sy / 2
    return math.hypot(max(u, 0.0), max(v, 0.0))
