"""Continuity read-out: how smoothly an F-curve's segments join at each key.

Each segment between two keys is a polynomial curve in the (frame, value) plane: a cubic Bézier
for BEZIER interpolation, a line for LINEAR, a horizontal line for CONSTANT.  An F-curve is a
value over time, so the joins are judged in time: at key k each side's value and first and second
derivatives with respect to the frame (the chain rule through the Bézier parameter) are written as
the quadratic Taylor segment they define, and ``basis.continuity`` classifies the pair.  Classified
this way a natural spline is C2 whatever its key spacing, where its raw Bézier parameters (which run
at a different speed in each segment) would only show G2.  Other interpolations (Blender's easing
curves) are not polynomials and get no class.
"""

from __future__ import annotations

from collections.abc import Sequence

from . import basis
from .interpolation import INTERPOLATION_BEZIER, INTERPOLATION_CONSTANT, INTERPOLATION_LINEAR

#: Blender stores keys in float32: joins are judged at that precision.
TOLERANCE = 1e-5

_Point = tuple[float, float]
_Coefficients = tuple[tuple[float, float], ...]


def segment_coefficients(
    start: _Point, handle_out: _Point, handle_in: _Point, end: _Point, interpolation: int
) -> _Coefficients | None:
    """Power coefficients in the segment parameter u in [0, 1] (highest first, as (frame, value)
    pairs) of the segment from key ``start`` to key ``end``: Bézier M_Bez·(start, handle_out,
    handle_in, end) for BEZIER, the line start + u·(end − start) for LINEAR,
    (start.frame + u·duration, start.value) for CONSTANT; None for non-polynomial interpolations."""
    if interpolation == INTERPOLATION_BEZIER:
        return basis.segment_coefficients(basis.bezier(), (start, handle_out, handle_in, end))
    if interpolation == INTERPOLATION_LINEAR:
        return ((end[0] - start[0], end[1] - start[1]), start)
    if interpolation == INTERPOLATION_CONSTANT:
        return ((end[0] - start[0], 0.0), start)
    return None


def _time_taylor(coefficients: _Coefficients, u: int, ends_here: bool) -> _Coefficients | None:
    """The quadratic with the segment's value and first two frame-derivatives at parameter ``u``,
    placed to end at t = 1 (``ends_here``) or start at t = 0: with P' = dP/du / x'(u) and
    P'' = (d²P/du² − P'·x''(u)) / x'(u)², it is P + P'·(t − 1) + P''/2·(t − 1)² or
    P + P'·t + P''/2·t².  None where x'(u) = 0 (a zero-length handle has no slope)."""
    value, velocity, acceleration = (
        basis.monomial_row(u, len(coefficients), order) for order in range(3)
    )
    point, along_u, curving_u = (
        tuple(sum(w * c[axis] for w, c in zip(row, coefficients)) for axis in range(2))
        for row in (value, velocity, acceleration)
    )
    speed = along_u[0]
    if speed <= 0:
        return None
    first = tuple(d / speed for d in along_u)
    second = tuple((c - f * curving_u[0]) / speed**2 for c, f in zip(curving_u, first))
    if ends_here:
        return (
            tuple(s / 2 for s in second),
            tuple(f - s for f, s in zip(first, second)),
            tuple(p - f + s / 2 for p, f, s in zip(point, first, second)),
        )
    return (tuple(s / 2 for s in second), first, point)


def join_continuity(
    co: Sequence[_Point],
    handle_left: Sequence[_Point],
    handle_right: Sequence[_Point],
    interpolation: Sequence[int],
    tolerance: float = TOLERANCE,
) -> list[basis.Continuity | None]:
    """The continuity in time at each interior key 1..n−2 of a curve given as Blender stores it
    (key k's ``interpolation`` governs the segment that starts at k); None where a side is not
    polynomial or has a zero-length handle at the key."""
    points = [tuple(map(float, point)) for point in co]
    segments = [
        segment_coefficients(
            points[k], tuple(map(float, handle_right[k])), tuple(map(float, handle_left[k + 1])),
            points[k + 1], int(interpolation[k]),
        )
        for k in range(len(points) - 1)
    ]
    results: list[basis.Continuity | None] = []
    for left, right in zip(segments, segments[1:]):
        ending = _time_taylor(left, 1, ends_here=True) if left is not None else None
        starting = _time_taylor(right, 0, ends_here=False) if right is not None else None
        fits = ending is not None and starting is not None
        results.append(basis.continuity(ending, starting, tolerance) if fits else None)
    return results
