"""Continuity read-out: how smoothly an F-curve's segments join at each key.

Each segment between two keys is a polynomial curve in the (frame, value) plane: a cubic Bézier
for BEZIER interpolation, a line for LINEAR, a horizontal line for CONSTANT.  The join at key k is
classified with ``basis.continuity`` (C0/C1/C2, G1/G2).  Other interpolations (Blender's easing
curves) are not polynomials and get no class.
"""

from __future__ import annotations

from collections.abc import Sequence

from . import basis
from .interpolation import INTERPOLATION_BEZIER, INTERPOLATION_CONSTANT, INTERPOLATION_LINEAR
#: Blender stores keys in float32: joins are judged at that precision.
TOLERANCE = 1e-5

_Point = tuple[float, float]


def segment_coefficients(
    start: _Point, handle_out: _Point, handle_in: _Point, end: _Point, interpolation: int
) -> tuple[tuple[float, float], ...] | None:
    """Power coefficients (highest first, as (frame, value) pairs) of the segment from key ``start``
    to key ``end``: Bézier M_Bez·(start, handle_out, handle_in, end) for BEZIER, the line
    start + u·(end − start) for LINEAR, (start.frame + u·duration, start.value) for CONSTANT, and
    None for interpolations that are not polynomial."""
    if interpolation == INTERPOLATION_BEZIER:
        return basis.segment_coefficients(basis.bezier(), (start, handle_out, handle_in, end))
    if interpolation == INTERPOLATION_LINEAR:
        return ((end[0] - start[0], end[1] - start[1]), start)
    if interpolation == INTERPOLATION_CONSTANT:
        return ((end[0] - start[0], 0.0), start)
    return None


def join_continuity(
    co: Sequence[_Point],
    handle_left: Sequence[_Point],
    handle_right: Sequence[_Point],
    interpolation: Sequence[int],
    tolerance: float = TOLERANCE,
) -> list[basis.Continuity | None]:
    """The continuity at each interior key 1..n−2 of a curve given as Blender stores it (key k's
    ``interpolation`` governs the segment that starts at k); None where a side is not polynomial."""
    points = [tuple(map(float, point)) for point in co]
    segments = [
        segment_coefficients(
            points[k], tuple(map(float, handle_right[k])), tuple(map(float, handle_left[k + 1])),
            points[k + 1], int(interpolation[k]),
        )
        for k in range(len(points) - 1)
    ]
    return [
        basis.continuity(left, right, tolerance) if left is not None and right is not None else None
        for left, right in zip(segments, segments[1:])
    ]
