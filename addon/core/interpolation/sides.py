"""The Bézier sides of keys: handles and handle types from slopes (`_curve_sides` for the cubic
modes), the B-spline's control points as Bézier keys, and the handle shortening that keeps a
segment's two handles from overlapping in time."""

from __future__ import annotations

import math

import numpy as np

from .. import basis
from .data import (
    HANDLE_ALIGNED, HANDLE_FREE, INTERPOLATION_BEZIER, Keys, Options, _curves, _hermite_handles,
    _linear_slopes,
)
from .slopes import _catmull_rom, _monotone, _natural, _tangent_kind, _tcb


#: Incoming and outgoing slopes this close (relatively) are one slope: the key gets ALIGNED.
_SAME_SLOPE = 1e-12


_BSPLINE_TO_BEZIER = np.array(basis.to_float(basis.BSPLINE_TO_BEZIER))


def _bspline(times: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    points = np.stack([times, values], axis=-1)
    count = points.shape[-2]
    if count == 2:
        chords = _linear_slopes(times, values)
        return (points, *_hermite_handles(times, values, *chords, 1 / 3, 1 / 3))
    first, last = points[..., :1, :], points[..., -1:, :]
    # Tripled end knots, P1 P1 P1 P2 … Pn Pn Pn: n + 4 control points, n + 1 segments; segment s
    # has the four control points polygon[s + j], j = 0..3, i.e. shifted views of the polygon.
    polygon = np.concatenate([first, first, points, last, last], axis=-2)
    window = [polygon[..., j : j + count + 1, :] for j in range(4)]
    # Bézier point i of every segment = Σ_j BSPLINE_TO_BEZIER[i][j]·(control point j).
    bezier = [sum(w * point for w, point in zip(row, window)) for row in _BSPLINE_TO_BEZIER]
    joints = np.concatenate([bezier[0], bezier[3][..., -1:, :]], axis=-2)
    # (P+4P+P)/6 rounds; the ends are the end keys exactly.
    joints[..., 0, :], joints[..., -1, :] = points[..., 0, :], points[..., -1, :]
    leaving, arriving = bezier[1], bezier[2]
    # The end segments are straight (their inner Bézier points coincide with the end key) and
    # are written with handles at thirds of that same line: the same graph, but no zero-length
    # handle, which Blender 4.5+ pushes 0.001 frames off its key (#141029) and which leaves an
    # ALIGNED partner undefined.
    for segment, start, stop in ((0, 0, 1), (-1, -2, -1)):
        chord = joints[..., stop, :] - joints[..., start, :]
        leaving[..., segment, :] = joints[..., start, :] + chord / 3.0
        arriving[..., segment, :] = joints[..., start, :] + 2.0 * chord / 3.0
    # Outward handles continue the end lines, as long as the inward ones.
    outward_left = 2.0 * joints[..., :1, :] - leaving[..., :1, :]
    outward_right = 2.0 * joints[..., -1:, :] - arriving[..., -1:, :]
    handle_left = np.concatenate([outward_left, arriving], axis=-2)
    handle_right = np.concatenate([leaving, outward_right], axis=-2)
    return joints, handle_left, handle_right


def _schoenberg(times: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """schoenberg_keys of curves already checked, (..., n) with n >= 2."""
    count = times.shape[-1]
    first, last = times[..., :1], times[..., -1:]
    # Clamped knots t₀⁴ t₁ … t_{n−2} t_{n−1}⁴: n + 6 of them, n + 2 control values.
    knots = np.concatenate([first, first, first, times, last, last, last], axis=-1)
    greville = (knots[..., 1 : count + 3] + knots[..., 2 : count + 4] + knots[..., 3 : count + 5]) / 3.0
    # Control value i is the key polygon at Greville abscissa i. Abscissae 0, 1 lie on the first
    # segment and n, n + 1 on the last; abscissa i in between averages keys i − 2..i, so it lies
    # on segment i − 2 or i − 1.
    middle = np.arange(count - 2)
    inner = np.where(greville[..., 2:count] <= times[..., 1 : count - 1], middle, middle + 1)
    ends = np.zeros(times.shape[:-1] + (2,), dtype=int)
    segment = np.concatenate([ends, inner, ends + count - 2], axis=-1)
    start = np.take_along_axis(times, segment, axis=-1)
    stop = np.take_along_axis(times, segment + 1, axis=-1)
    low = np.take_along_axis(values, segment, axis=-1)
    high = np.take_along_axis(values, segment + 1, axis=-1)
    control = low + (greville - start) / (stop - start) * (high - low)

    def knot(shift: int) -> np.ndarray:
        """u_{j+shift} for the knot span j of every segment k (j = k + 3: u_j = t_k)."""
        return knots[..., 3 + shift : 3 + shift + count - 1]

    def blossom(x1: np.ndarray, x2: np.ndarray, x3: np.ndarray) -> np.ndarray:
        """The polar form b(x1, x2, x3) of every segment: de Boor's algorithm, level r at x_r."""
        level = [control[..., m : m + count - 1] for m in range(4)]
        for depth, x in enumerate((x1, x2, x3), start=1):
            shifts = range(depth - 3, 1)
            weights = [(x - knot(q)) / (knot(q + 4 - depth) - knot(q)) for q in shifts]
            level = [(1.0 - w) * below + w * above for w, below, above in zip(weights, level[:-1], level[1:])]
        return level[0]

    begin, end = knot(0), knot(1)
    # The segment's Bézier values; in frame its Bézier points are the thirds (the blossom of t).
    b0, b1 = blossom(begin, begin, begin), blossom(begin, begin, end)
    b2, b3 = blossom(begin, end, end), blossom(end, end, end)
    third = (end - begin) / 3.0
    key_values = np.concatenate([b0, b3[..., -1:]], axis=-1)
    # The clamped ends interpolate the end keys: exactly, not to a rounding of the blossoms.
    key_values[..., 0], key_values[..., -1] = values[..., 0], values[..., -1]
    co = np.stack([times, key_values], axis=-1)
    right = np.stack([begin + third, b1], axis=-1)
    left = np.stack([end - third, b2], axis=-1)
    # Outward handles continue the end segments' tangents, as long as the inward ones.
    outward_left = 2.0 * co[..., :1, :] - right[..., :1, :]
    outward_right = 2.0 * co[..., -1:, :] - left[..., -1:, :]
    handle_left = np.concatenate([outward_left, left], axis=-2)
    handle_right = np.concatenate([right, outward_right], axis=-2)
    return co, handle_left, handle_right


def schoenberg_keys(
    times: np.ndarray, values: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """BSPLINE with knots at the key frames: Schoenberg's variation-diminishing spline, the cubic
    B-spline s(t) = Σ c_i N_i(t) on the clamped knots t₀⁴ t₁ … t_{n−2} t_{n−1}⁴ whose control
    values c_i are the key polygon (piecewise linear through the keys) at the Greville abscissae
    ξ_i = (u_{i+1} + u_{i+2} + u_{i+3})/3 (de Boor, A Practical Guide to Splines, ch. XI). It is C2,
    passes through the end keys, reproduces straight lines, and never has more wiggles than the
    keys (no overshoot past a monotone run, convex keys stay convex); with even spacing the
    interior values are (v_{k−1} + 4v_k + v_{k+1})/6. Each knot span is one cubic in frame, so
    it is exact as Bézier keys ON THE SAME FRAMES with handles at thirds of each segment, their
    values the segment's blossoms b(t_k, t_k, t_{k+1}) and b(t_k, t_{k+1}, t_{k+1}): returns
    (co, handle_left, handle_right), each (..., n, 2), frames unchanged. The end keys' outward
    handles continue the end tangents."""
    return _schoenberg(*_curves(times, values))


def bspline_keys(
    times: np.ndarray, values: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The uniform cubic B-spline with the keys P_k = (t_k, v_k) as 2-D control points and tripled
    end knots (P1, P1, P1, P2, …, Pn, Pn, Pn), written exactly as Bézier keys at its joints with
    basis.BSPLINE_TO_BEZIER: returns (co, handle_left, handle_right), each (..., n + 2, 2). Interior
    joint k = (P_{k−1} + 4P_k + P_{k+1})/6 in frame AND value, so with uneven spacing the key frames
    move too; the ends stay put, and the tripled knots add one joint near each end,
    (5P_1 + P_2)/6 and (P_{n−1} + 5P_n)/6. The handles are the segments' inner Bézier points,
    (2P_k + P_{k+1})/3 and (P_k + 2P_{k+1})/3; the two straight end segments get handles at thirds
    of their line instead of their coincident inner points (same curve). The curve approximates:
    it passes through the end keys only. n = 2 is the straight line: keys unchanged, handles
    along it."""
    return _bspline(*_curves(times, values))


def _handle_types(slopes_in: np.ndarray, slopes_out: np.ndarray) -> np.ndarray:
    """ALIGNED where the two sides share one slope, FREE where the key is broken."""
    scale = np.maximum(np.abs(slopes_in), np.abs(slopes_out))
    unified = np.abs(slopes_in - slopes_out) <= _SAME_SLOPE * scale
    return np.where(unified, HANDLE_ALIGNED, HANDLE_FREE)


#: What slopes per key side make of keys: (handle_left (..., n, 2), handle_right (..., n, 2),
#: handle types (..., n)), for one curve or a stack of them.
_Sides = tuple[np.ndarray, np.ndarray, np.ndarray]


def _bezier_sides(
    times: np.ndarray,
    values: np.ndarray,
    slopes_in: np.ndarray,
    slopes_out: np.ndarray,
    weight_in: float = 1 / 3,
    weight_out: float = 1 / 3,
) -> _Sides:
    """The Bézier handles for these slopes, and FREE/ALIGNED as the key's two slopes differ."""
    left, right = _hermite_handles(times, values, slopes_in, slopes_out, weight_in, weight_out)
    return left, right, _handle_types(slopes_in, slopes_out)


def _write_sides(keys: Keys, mask: np.ndarray, sides: _Sides) -> None:
    """Give the masked keys these handles and handle types, and interpolation BEZIER."""
    left, right, types = sides
    keys.handle_left[mask] = left[mask]
    keys.handle_right[mask] = right[mask]
    keys.handle_left_type[mask] = keys.handle_right_type[mask] = types[mask]
    keys.interpolation[mask] = INTERPOLATION_BEZIER


def _write_slopes(
    keys: Keys,
    mask: np.ndarray,
    slopes_in: np.ndarray,
    slopes_out: np.ndarray,
) -> None:
    """Give the masked keys Bézier handles at thirds for these slopes (as _write_sides)."""
    _write_sides(keys, mask, _bezier_sides(keys.co[:, 0], keys.co[:, 1], slopes_in, slopes_out))


def _separate_handles(
    keys: Keys, left_written: np.ndarray, right_written: np.ndarray, seams: np.ndarray | None = None
) -> int:
    """Shorten written handles (along their direction, so slopes are kept) wherever a segment's
    right handle would pass the next key's left handle in time: Blender does not correct that on
    update and the drawn curve would run backwards. Both written: scaled together to meet; one
    written: it ends where the other (untouchable) one does. Returns how many were shortened.
    ``seams`` (n − 1,) marks the "segments" joining two curves laid end to end (batch): none is
    a segment."""
    frames = keys.co[:, 0]
    right_x, left_x = keys.handle_right[:-1, 0], keys.handle_left[1:, 0]
    overlap = right_x > left_x
    if seams is not None:
        overlap &= ~seams
    if not overlap.any():
        return 0
    right_length = right_x - frames[:-1]
    left_length = frames[1:] - left_x
    mine_right, mine_left = right_written[:-1], left_written[1:]
    both = overlap & mine_right & mine_left
    together = (frames[1:] - frames[:-1]) / np.where(both, right_length + left_length, 1.0)
    alone_right = overlap & mine_right & ~mine_left & (right_length > 0)
    alone_left = overlap & ~mine_right & mine_left & (left_length > 0)
    right_room = np.maximum(left_x - frames[:-1], 0.0)
    left_room = np.maximum(frames[1:] - right_x, 0.0)
    right_factor = np.where(both, together, right_room / np.where(alone_right, right_length, 1.0))
    left_factor = np.where(both, together, left_room / np.where(alone_left, left_length, 1.0))
    shrink_right, shrink_left = both | alone_right, both | alone_left
    for shrink, factor, handles, anchors in (
        (shrink_right, right_factor, keys.handle_right[:-1], keys.co[:-1]),
        (shrink_left, left_factor, keys.handle_left[1:], keys.co[1:]),
    ):
        reach = handles[shrink] - anchors[shrink]
        handles[shrink] = anchors[shrink] + factor[shrink, None] * reach
    return int(shrink_right.sum() + shrink_left.sum())


def _curve_sides(mode: str, times: np.ndarray, values: np.ndarray, options: Options) -> _Sides:
    """What a cubic mode's slopes make of whole curves (..., n): one curve in plan(), a stack of
    curves of one key count in plan_many(). A local mode (CATMULL_ROM, MONOTONE, TCB, TANGENT)
    takes each key's slopes from its real neighbours, selected or not; NATURAL solves each curve as
    one spline, which is _plan_natural's one run when every key is selected."""
    weights = (1 / 3, 1 / 3)
    if mode == "NATURAL":
        slopes = _natural(times, values, options.natural_end)
        sides = (slopes, slopes)
    elif mode == "CATMULL_ROM":
        slopes = _catmull_rom(times, values, options.tension, options.catmull_rom_end)
        sides = (slopes, slopes)
    elif mode == "MONOTONE":
        slopes = _monotone(times, values)
        sides = (slopes, slopes)
    elif mode == "TCB":
        sides = _tcb(times, values, options.tension, options.continuity, options.bias)
    elif options.tangent_type != "CUSTOM":
        sides = _tangent_kind(times, values, options.tangent_type)
    else:
        incoming = options.tangent_in
        outgoing = options.tangent_out if options.broken else options.tangent_in
        if options.tangent_unit == "ANGLE":
            incoming, outgoing = math.tan(math.radians(incoming)), math.tan(math.radians(outgoing))
        sides = (np.full(times.shape, incoming), np.full(times.shape, outgoing))
        weights = (options.weight_in, options.weight_out)
    return _bezier_sides(times, values, *sides, *weights)
