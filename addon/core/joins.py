"""Continuity read-out: how smoothly an F-curve's segments join at each key.

Each segment between two keys is a polynomial curve in the (frame, value) plane: a cubic Bézier
for BEZIER interpolation, a line for LINEAR, a horizontal line for CONSTANT.  An F-curve is a
value over time, so the joins are judged in time: at key k each side's value and first and second
derivatives with respect to the frame (the chain rule through the Bézier parameter) are written as
the quadratic Taylor segment they define, and ``basis.continuity`` classifies the pair.  Classified
this way a natural spline is C2 whatever its key spacing, where its raw Bézier parameters (which run
at a different speed in each segment) would only show G2.  Other interpolations (Blender's easing
curves) are not polynomials and get no class.

``join_continuity`` classifies join by join through ``basis.continuity`` (exact, and about a
millisecond a join); ``join_table`` does the same sums for every join at once in numpy, for the
panel that redraws on curves of thousands of keys.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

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


def _side(co: np.ndarray, out: np.ndarray, into: np.ndarray, end: np.ndarray, kind: np.ndarray, u: int):
    """(value, d/du, d²/du²), each (m, 2), of segments at parameter u (0 or 1), and which are
    polynomial: Bézier P(u) = a·u³ + b·u² + c·u + co (segment_coefficients), lines, constants."""
    a = -co + 3.0 * out - 3.0 * into + end
    b = 3.0 * co - 6.0 * out + 3.0 * into
    c = -3.0 * co + 3.0 * out
    bezier = (a + b + c + co, 3.0 * a + 2.0 * b + c, 6.0 * a + 2.0 * b) if u else (co, c, 2.0 * b)
    line = end - co
    flat = line * np.array([1.0, 0.0])
    lines = (end if u else co, line, np.zeros_like(co))
    constants = ((co + flat) if u else co, flat, np.zeros_like(co))
    choose = [kind == INTERPOLATION_BEZIER, kind == INTERPOLATION_LINEAR, kind == INTERPOLATION_CONSTANT]
    sides = tuple(
        np.select([mask[:, None] for mask in choose], [bezier[order], lines[order], constants[order]])
        for order in range(3)
    )
    return sides, np.any(choose, axis=0)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", a, b)


def _agrees(a: np.ndarray, b: np.ndarray, tolerance: float) -> np.ndarray:
    difference = a - b
    return _dot(difference, difference) <= tolerance**2 * np.maximum(1.0, np.maximum(_dot(a, a), _dot(b, b)))


def _cross_squared(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]) ** 2


def join_table(co, handle_left, handle_right, interpolation, tolerance: float = TOLERANCE) -> dict[str, np.ndarray]:
    """join_continuity for every interior key at once: boolean arrays (n − 2,) "classified"
    (False where it gives None) and "c0", "c1", "c2", "g1", "g2" (False where not classified),
    by the same definitions (basis.continuity on the time-Taylor quadratics of the two sides)."""
    co, left, right = (np.asarray(array, dtype=float).reshape(-1, 2) for array in (co, handle_left, handle_right))
    kind = np.asarray(interpolation).astype(int)
    count = max(len(co) - 2, 0)
    if count == 0:
        return {name: np.zeros(0, dtype=bool) for name in ("classified", "c0", "c1", "c2", "g1", "g2")}
    segments = (co[:-1], right[:-1], left[1:], co[1:], kind[:-1])
    (end_point, end_du, end_du2), end_ok = _side(*(part[:-1] for part in segments), u=1)
    (start_point, start_du, start_du2), start_ok = _side(*(part[1:] for part in segments), u=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        sides = []
        for point, along, curving in ((end_point, end_du, end_du2), (start_point, start_du, start_du2)):
            speed = along[:, :1]
            first = along / speed
            second = (curving - first * curving[:, :1]) / speed**2
            sides.append((point, first, second, speed[:, 0] > 0))
    (p_end, f_end, s_end, moving_end), (p_start, f_start, s_start, moving_start) = sides
    classified = end_ok & start_ok & moving_end & moving_start
    c0 = classified & _agrees(p_end, p_start, tolerance)
    c1 = c0 & _agrees(f_end, f_start, tolerance)
    c2 = c1 & _agrees(s_end, s_start, tolerance)
    origin = np.zeros_like(f_end)
    regular = ~_agrees(f_end, origin, tolerance) & ~_agrees(f_start, origin, tolerance)
    ends_dot = _dot(f_end, f_end)
    same_direction = (_dot(f_end, f_start) > 0) & (
        _cross_squared(f_end, f_start) <= tolerance**2 * ends_dot * _dot(f_start, f_start))
    g1 = c1 | (c0 & regular & same_direction)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = _dot(f_end, f_start) / ends_dot
        scaled = (k * k)[:, None] * s_end
        excess = s_start - scaled
        scale = np.maximum(1.0, np.maximum(_dot(s_start, s_start), _dot(scaled, scaled)))
        same_curvature = _cross_squared(f_end, excess) <= tolerance**2 * ends_dot * scale
    g2 = c2 | (g1 & regular & same_curvature)
    return {"classified": classified, "c0": c0, "c1": c1, "c2": c2, "g1": g1, "g2": g2}


def path_continuity(
    channels: Sequence[tuple[Sequence[_Point], Sequence[_Point], Sequence[_Point], Sequence[int]]],
    tolerance: float = TOLERANCE,
) -> list[basis.Continuity | None]:
    """The continuity in time, at each interior key, of the path several channels keyed on the same
    frames make together (a location's x, y and z): each channel given as join_continuity takes it,
    ``(co, handle_left, handle_right, interpolation)``.  Both sides' positions and their first two
    derivatives in time are the channels' own, as vectors, so C1 says the velocity is continuous
    and G1 that the path's direction is; None where a side of any channel is not polynomial or has
    a zero-length handle at the key.  ValueError naming ``channels`` unless they share frames."""
    frames = [np.asarray(co, dtype=float)[:, 0] for co, *_ in channels]
    if not channels or any(len(other) != len(frames[0]) or not np.array_equal(other, frames[0]) for other in frames):
        raise ValueError("channels: a path needs one or more channels keyed on the same frames")
    sides = []
    for co, handle_left, handle_right, interpolation in channels:
        points = [tuple(map(float, point)) for point in co]
        segments = [
            segment_coefficients(points[k], tuple(map(float, handle_right[k])), tuple(map(float, handle_left[k + 1])),
                                 points[k + 1], int(interpolation[k]))
            for k in range(len(points) - 1)
        ]
        sides.append([
            (_time_taylor(left, 1, ends_here=True) if left is not None else None,
             _time_taylor(right, 0, ends_here=False) if right is not None else None)
            for left, right in zip(segments, segments[1:])
        ])
    results: list[basis.Continuity | None] = []
    for joins_at_key in zip(*sides):
        if any(ending is None or starting is None for ending, starting in joins_at_key):
            results.append(None)
            continue
        # Each quadratic's coefficients are (frame, value) pairs: the path takes the values.
        ending = tuple(tuple(ending[power][1] for ending, _ in joins_at_key) for power in range(3))
        starting = tuple(tuple(starting[power][1] for _, starting in joins_at_key) for power in range(3))
        results.append(basis.continuity(ending, starting, tolerance))
    return results
