"""Blender's F-curve evaluation of what this package writes (`evaluate`, the tests' oracle), and
the cubic Hermite evaluation the slopes are checked against."""

from __future__ import annotations

import numpy as np

from .. import basis
from .data import (
    _KEY_FIELDS, EASING_EASE_IN_OUT, EASING_EASE_OUT, INTERPOLATION_BEZIER, INTERPOLATION_CONSTANT,
    INTERPOLATION_LINEAR, INTERPOLATION_SINE, KEY_SNAP, Keys, _checked, _curves, _finite,
    _slope_array,
)


#: Solving x(u) = frame on a Bézier segment stops once every step moves u by less than this.
_PARAMETER_TOLERANCE = 2e-13
#: Safeguarded Newton steps at most: bisection alone reaches 2⁻⁴² ≈ 2e-13 in u by then.
_SOLVE_STEPS = 42

_M_HERMITE = np.array(basis.to_float(basis.M_HERMITE))


def evaluate_hermite(
    times: np.ndarray,
    values: np.ndarray,
    slopes_in: np.ndarray,
    slopes_out: np.ndarray,
    frames: np.ndarray,
) -> np.ndarray:
    """The piecewise cubic Hermite curve of one curve's keys (n,) at any array of frames, in closed
    form: v = [u³ u² u 1]·M_H·[v_k, v_{k+1}, h_k·m_out_k, h_k·m_in_{k+1}] with u = (f − t_k)/h_k and
    M_H = basis.M_HERMITE (as floats); constant extrapolation outside [t_0, t_{n−1}]."""
    key_frames, numbers = _curves(times, values)
    if key_frames.ndim != 1:
        raise ValueError(f"times must be one curve (1-D), got shape {key_frames.shape}")
    incoming = _slope_array(slopes_in, key_frames.shape, "slopes_in")
    outgoing = _slope_array(slopes_out, key_frames.shape, "slopes_out")
    samples = np.asarray(frames, dtype=float)
    _finite(samples, "frames")
    segment = _segment_of(key_frames, samples)
    start = key_frames[segment]
    duration = key_frames[segment + 1] - start
    u = np.clip((samples - start) / duration, 0.0, 1.0)
    powers = np.stack([u * u * u, u * u, u, np.ones_like(u)], axis=-1)
    geometry = np.stack(
        [
            numbers[segment],
            numbers[segment + 1],
            duration * outgoing[segment],
            duration * incoming[segment + 1],
        ],
        axis=-1,
    )
    return np.sum((powers @ _M_HERMITE) * geometry, axis=-1)


def _segment_of(key_frames: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """The index k of the segment [t_k, t_{k+1}) holding each frame, clamped to the first/last."""
    return np.clip(np.searchsorted(key_frames, frames, side="right") - 1, 0, len(key_frames) - 2)


def _bernstein(
    p0: np.ndarray, p1: np.ndarray, p2: np.ndarray, p3: np.ndarray, u: np.ndarray
) -> np.ndarray:
    w = 1.0 - u
    return w * w * w * p0 + 3.0 * w * w * u * p1 + 3.0 * w * u * u * p2 + u * u * u * p3


def _solve_parameter(
    x0: np.ndarray, x1: np.ndarray, x2: np.ndarray, x3: np.ndarray, frames: np.ndarray,
    guess: np.ndarray | None = None,
) -> np.ndarray:
    """u in [0, 1] with x(u) = frame, x the monotone cubic Bézier (x0, x1, x2, x3): Newton's
    method from ``guess`` (the linear guess when None), safeguarded by bisection (a step that
    leaves the bracket [low, high] known to hold the root bisects it instead), until every step is
    below _PARAMETER_TOLERANCE. Quadratic convergence takes ~5 steps where bisection takes 42."""
    cubic = x3 - x0 + 3.0 * (x1 - x2)
    square = 3.0 * (x0 - 2.0 * x1 + x2)
    linear = 3.0 * (x1 - x0)
    if guess is None:
        span = x3 - x0
        guess = (frames - x0) / np.where(span > 0, span, 1.0)
    return solve_power(cubic, square, linear, x0, frames, guess)


def solve_power(
    cubic: np.ndarray, square: np.ndarray, linear: np.ndarray, constant: np.ndarray,
    frames: np.ndarray, guess: np.ndarray,
) -> np.ndarray:
    """_solve_parameter on x(u) = ((cubic·u + square)·u + linear)·u + constant, monotone on
    [0, 1], from ``guess``; every argument broadcasts against ``frames``."""
    frames = np.asarray(frames, dtype=float)
    u = np.clip(np.broadcast_to(guess, frames.shape), 0.0, 1.0)
    low, high = np.zeros(frames.shape), np.ones(frames.shape)
    for _ in range(_SOLVE_STEPS):
        value = ((cubic * u + square) * u + linear) * u + (constant - frames)
        below = value < 0
        low = np.where(below, u, low)
        high = np.where(below, high, u)
        slope = (3.0 * cubic * u + 2.0 * square) * u + linear
        newton = u - value / np.where(slope > 0, slope, 1.0)
        # Closed bounds: a converged u sits on a bracket end, and must stay there.
        inside = (slope > 0) & (newton >= low) & (newton <= high)
        moved = np.where(inside, newton, 0.5 * (low + high))
        done = np.abs(moved - u) <= _PARAMETER_TOLERANCE
        u = moved
        if done.all():
            break
    return u


#: solve_near's plain Newton steps, and the step below which a point counts as settled.
_NEAR_STEPS = 3
_NEAR_SETTLED = 1e-10


def solve_near(
    cubic: np.ndarray, square: np.ndarray, linear: np.ndarray, constant: np.ndarray,
    frames: np.ndarray, guess: np.ndarray,
) -> np.ndarray:
    """solve_power from a ``guess`` already close to each root (within ~1e-2): _NEAR_STEPS plain
    Newton steps, converging quadratically, then solve_power for any point whose last step still
    moved it by more than _NEAR_SETTLED, or that left [0, 1] or met a flat slope. For measuring,
    not for writing keys: the result is within ~_NEAR_SETTLED of the root, not ~1e-13."""
    frames = np.asarray(frames, dtype=float)
    u = np.array(np.broadcast_to(guess, frames.shape), dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(_NEAR_STEPS):
            slope = (3.0 * cubic * u + 2.0 * square) * u + linear
            step = (((cubic * u + square) * u + linear) * u + (constant - frames)) / slope
            u -= step
    unsettled = ~(np.abs(step) <= _NEAR_SETTLED) | (slope <= 0) | (u < 0.0) | (u > 1.0)
    if unsettled.any():
        rows = np.nonzero(unsettled)
        shape = frames.shape
        u[rows] = solve_power(*(np.broadcast_to(column, shape)[rows] for column in (cubic, square, linear, constant)),
                              frames[rows], np.broadcast_to(guess, shape)[rows])
    return u


def _corrected_handles(
    start: np.ndarray, leaving: np.ndarray, arriving: np.ndarray, stop: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Blender's BKE_fcurve_correct_bezpart on segments (start, leaving, arriving, stop), each
    (m, 2): handles whose x-lengths add up to more than the segment are scaled down together so
    x(u) stays monotone. Returns the inner handles (leaving, arriving) as Blender evaluates them."""
    span = stop[:, 0] - start[:, 0]
    out_length = np.abs(start[:, 0] - leaving[:, 0])
    in_length = np.abs(stop[:, 0] - arriving[:, 0])
    total = out_length + in_length
    factor = np.where(total > span, span / np.where(total > 0, total, 1.0), 1.0)[:, None]
    return start + factor * (leaving - start), stop + factor * (arriving - stop)


def bezier_polynomials(keys: Keys, segment: np.ndarray) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
    """The Bézier segments ``segment`` (m,: the key starting each; handles corrected as Blender
    corrects them) as power polynomials in their parameter u: (cubic, square, linear, constant),
    each (m,), of x(u) and of y(u)."""
    start, stop = keys.co[segment], keys.co[segment + 1]
    leaving, arriving = _corrected_handles(start, keys.handle_right[segment], keys.handle_left[segment + 1], stop)
    cubic = stop - start + 3.0 * (leaving - arriving)
    square = 3.0 * (start - 2.0 * leaving + arriving)
    linear = 3.0 * (leaving - start)
    return tuple((cubic[:, axis], square[:, axis], linear[:, axis], start[:, axis]) for axis in (0, 1))


def horner(polynomial: tuple[np.ndarray, ...], parameter: np.ndarray) -> np.ndarray:
    """Power polynomials (cubic, square, linear, constant) at ``parameter``, broadcast together."""
    cubic, square, linear, constant = polynomial
    return ((cubic * parameter + square) * parameter + linear) * parameter + constant


def _bezier_values(
    start: np.ndarray,
    leaving: np.ndarray,
    arriving: np.ndarray,
    stop: np.ndarray,
    frames: np.ndarray,
    guess: np.ndarray | None = None,
) -> np.ndarray:
    """Values of 2-D cubic Bézier segments (start, leaving, arriving, stop), each (m, 2), at frames
    (m,): solve x(u) = frame (x is monotone when handles don't overlap; from ``guess`` if given),
    then y(u)."""
    leaving, arriving = _corrected_handles(start, leaving, arriving, stop)
    u = _solve_parameter(start[:, 0], leaving[:, 0], arriving[:, 0], stop[:, 0], frames, guess)
    return _bernstein(start[:, 1], leaving[:, 1], arriving[:, 1], stop[:, 1], u)


def _sine_values(
    begin: np.ndarray, change: np.ndarray, x: np.ndarray, easing: np.ndarray
) -> np.ndarray:
    """Penner's sine easing as Blender evaluates it; AUTO means EASE_IN for SINE."""
    ease_in = begin + change * (1.0 - np.cos(0.5 * np.pi * x))
    ease_out = begin + change * np.sin(0.5 * np.pi * x)
    ease_in_out = begin - 0.5 * change * (np.cos(np.pi * x) - 1.0)
    return np.select(
        [easing == EASING_EASE_OUT, easing == EASING_EASE_IN_OUT], [ease_out, ease_in_out], ease_in
    )


#: The interpolations evaluate() computes; Blender's other easings (BACK, BOUNCE, ELASTIC, ...)
#: it refuses.
EVALUATED = (
    INTERPOLATION_CONSTANT, INTERPOLATION_LINEAR, INTERPOLATION_BEZIER, INTERPOLATION_SINE
)


def evaluate(keys: Keys, frames: np.ndarray) -> np.ndarray:
    """The F-curve's value at each frame (any shape), with Blender's semantics for what this module
    writes: constant extrapolation outside the keys; a key's own value within KEY_SNAP of it; per
    segment by its left key's interpolation: CONSTANT holds v_k, LINEAR, BEZIER as the 2-D cubic
    Bézier (co_k, handle_right_k, handle_left_{k+1}, co_{k+1}) with x(u) = frame solved by
    safeguarded Newton to ~2e-13 in u, SINE by Penner's formulas with the key's easing (AUTO = EASE_IN)."""
    keys = _checked(keys)
    samples = np.asarray(frames, dtype=float)
    _finite(samples, "frames")
    unsupported = ~np.isin(keys.interpolation[:-1], EVALUATED)
    if unsupported.any():
        index = int(np.flatnonzero(unsupported)[0])
        raise ValueError(
            f"keys: evaluate supports CONSTANT, LINEAR, BEZIER and SINE; key {index} (frame "
            f"{float(keys.co[index, 0])!r}) has interpolation {int(keys.interpolation[index])}"
        )
    key_frames = keys.co[:, 0]
    flat = samples.ravel()
    count = len(key_frames)
    result = _evaluate_at(
        keys, flat, _segment_of(key_frames, flat), np.searchsorted(key_frames, flat), 0, count - 1
    )
    return result.reshape(samples.shape)


def segment_values(
    keys: Keys, frames: np.ndarray, segment: np.ndarray, guess: np.ndarray | None = None
) -> np.ndarray:
    """The values at ``frames`` (m,) of the key segments ``segment`` (m,: the key starting each),
    by each segment's interpolation as evaluate() computes it inside a segment (no snapping to
    keys, no extrapolation: the caller knows each frame's segment). ``guess`` (m,), if given,
    starts each Bézier segment's solve for its parameter."""
    key_frames, numbers = keys.co[:, 0], keys.co[:, 1]
    begin, end = numbers[segment], numbers[segment + 1]
    start = key_frames[segment]
    x = np.clip((frames - start) / (key_frames[segment + 1] - start), 0.0, 1.0)
    mode = keys.interpolation[segment]
    result = np.where(mode == INTERPOLATION_LINEAR, begin + (end - begin) * x, begin)
    sine = mode == INTERPOLATION_SINE
    change = end - begin
    result[sine] = _sine_values(begin[sine], change[sine], x[sine], keys.easing[segment[sine]])
    bezier = np.flatnonzero(mode == INTERPOLATION_BEZIER)
    k = segment[bezier]
    result[bezier] = _bezier_values(
        keys.co[k], keys.handle_right[k], keys.handle_left[k + 1], keys.co[k + 1], frames[bezier],
        None if guess is None else guess[bezier],
    )
    return result


def segment_points(keys: Keys, segment: np.ndarray, parameter: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points (frames, values), each (m,), of the key segments ``segment`` (m,) at ``parameter``
    (m,) in [0, 1]: a Bézier segment's point at its Bézier parameter (handles corrected as
    Blender corrects them), any other segment's at that fraction of its duration, valued as
    segment_values values it. No solve: the frame follows from the parameter."""
    start, stop = keys.co[segment], keys.co[segment + 1]
    frames = start[:, 0] + parameter * (stop[:, 0] - start[:, 0])
    bezier = np.flatnonzero(keys.interpolation[segment] == INTERPOLATION_BEZIER)
    others = np.flatnonzero(keys.interpolation[segment] != INTERPOLATION_BEZIER)
    values = np.empty(len(frames))
    values[others] = segment_values(keys, frames[others], segment[others])
    k, u = segment[bezier], parameter[bezier]
    leaving, arriving = _corrected_handles(start[bezier], keys.handle_right[k], keys.handle_left[k + 1], stop[bezier])
    frames[bezier] = _bernstein(start[bezier, 0], leaving[:, 0], arriving[:, 0], stop[bezier, 0], u)
    values[bezier] = _bernstein(start[bezier, 1], leaving[:, 1], arriving[:, 1], stop[bezier, 1], u)
    return frames, values


def _evaluate_at(
    keys: Keys,
    flat: np.ndarray,
    segment: np.ndarray,
    position: np.ndarray,
    first: np.ndarray | int,
    last: np.ndarray | int,
) -> np.ndarray:
    """evaluate()'s values at frames ``flat`` (m,), given each frame's ``segment`` (the key that
    starts it, within its curve), its ``position`` (searchsorted, side left, among the keys) and
    its curve's ``first`` and ``last`` key indices: one curve, or many laid end to end."""
    key_frames, numbers = keys.co[:, 0], keys.co[:, 1]
    result = segment_values(keys, flat, segment)
    result = np.where(flat <= key_frames[first], numbers[first], result)
    result = np.where(flat >= key_frames[last], numbers[last], result)
    after = np.clip(position, np.add(first, 1), last)
    closer_before = np.abs(flat - key_frames[after - 1]) <= np.abs(key_frames[after] - flat)
    nearest = np.where(closer_before, after - 1, after)
    return np.where(np.abs(flat - key_frames[nearest]) < KEY_SNAP, numbers[nearest], result)


def evaluate_alike(keys: Keys, count: int, frames: np.ndarray) -> np.ndarray:
    """evaluate() of ``count`` curves laid end to end that share their timing (the same key frames,
    handle frames, interpolations and easings; only the values differ), at the same ``frames``
    (m,): (count, m), evaluate()'s values curve by curve to rounding (~1e-16 of the values).
    Everything that depends on timing alone (segments, Bézier parameters, easing, snapping) is
    worked out once, as weights of each segment's key and handle values."""
    if not isinstance(keys, Keys):
        raise ValueError(f"keys must be a Keys, got {type(keys).__name__}")
    samples = np.asarray(frames, dtype=float)
    _finite(samples, "frames")
    if samples.ndim != 1:
        raise ValueError(f"frames must be 1-D, got shape {samples.shape}")
    total = len(keys.co)
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1 or total % count:
        raise ValueError(f"count must divide the {total} keys into curves, got {count!r}")
    length = total // count
    # The first curve's timing is checked as evaluate() checks a curve; the others must share it.
    first = _checked(Keys(**{name: getattr(keys, name)[:length] for name in _KEY_FIELDS}))
    keys = Keys(**{name: np.asarray(getattr(keys, name)) for name in _KEY_FIELDS})
    for name in ("co", "handle_left", "handle_right"):
        if not np.isfinite(getattr(keys, name)).all():
            raise ValueError(f"keys: {name} must be finite")
    shared = [(f"{name} frames", getattr(keys, name)[:, 0]) for name in ("co", "handle_left", "handle_right")]
    shared += [(name, getattr(keys, name)) for name in ("interpolation", "easing")]
    for what, column in shared:
        if not (column.reshape(count, length) == column[:length]).all():
            raise ValueError(f"keys: the curves differ in their {what}")
    timing = first.co[:, 0]
    unsupported = ~np.isin(first.interpolation[:-1], EVALUATED)
    if unsupported.any():
        index = int(np.flatnonzero(unsupported)[0])
        raise ValueError(f"keys: evaluate supports CONSTANT, LINEAR, BEZIER and SINE; key {index} has "
                         f"interpolation {int(first.interpolation[index])}")
    # Every mode's value is a weighted sum of the segment's key values and inner handle values
    # (v_k, right handle of k, left handle of k + 1, v_{k+1}), with weights from timing alone.
    segment = _segment_of(timing, samples)
    start = timing[segment]
    x = np.clip((samples - start) / (timing[segment + 1] - start), 0.0, 1.0)
    mode = first.interpolation[segment]
    weights = np.zeros((4, len(samples)))
    weights[0] = np.where(mode == INTERPOLATION_LINEAR, 1.0 - x, 1.0)
    weights[3] = np.where(mode == INTERPOLATION_LINEAR, x, 0.0)
    sine = np.flatnonzero(mode == INTERPOLATION_SINE)
    eased = _sine_values(np.zeros(len(sine)), np.ones(len(sine)), x[sine], first.easing[segment[sine]])
    weights[0, sine], weights[3, sine] = 1.0 - eased, eased
    bezier = np.flatnonzero(mode == INTERPOLATION_BEZIER)
    k = segment[bezier]
    left_x, right_x = first.handle_left[:, 0], first.handle_right[:, 0]
    # BKE_fcurve_correct_bezpart, as _bezier_values applies it.
    span = timing[k + 1] - timing[k]
    total_length = np.abs(timing[k] - right_x[k]) + np.abs(timing[k + 1] - left_x[k + 1])
    factor = np.where(total_length > span, span / np.where(total_length > 0, total_length, 1.0), 1.0)
    u = _solve_parameter(timing[k], timing[k] + factor * (right_x[k] - timing[k]),
                         timing[k + 1] + factor * (left_x[k + 1] - timing[k + 1]), timing[k + 1], samples[bezier])
    w = 1.0 - u
    bernstein = (w * w * w, 3.0 * w * w * u, 3.0 * w * u * u, u * u * u)
    weights[:, bezier] = [bernstein[0] + bernstein[1] * (1.0 - factor), bernstein[1] * factor,
                          bernstein[2] * factor, bernstein[2] * (1.0 - factor) + bernstein[3]]
    # Outside the keys, and within KEY_SNAP of one, the key's own value.
    after = np.clip(np.searchsorted(timing, samples), 1, length - 1)
    closer_before = np.abs(samples - timing[after - 1]) <= np.abs(timing[after] - samples)
    nearest = np.where(closer_before, after - 1, after)
    held = np.where(samples <= timing[0], 0, np.where(samples >= timing[-1], length - 1, -1))
    held = np.where(np.abs(samples - timing[nearest]) < KEY_SNAP, nearest, held)
    at_key = held >= 0
    left, right = np.where(at_key, held, segment), np.where(at_key, held, segment + 1)
    weights[:, at_key] = [[1.0], [0.0], [0.0], [0.0]]
    # Keys as rows (length, count): a sample's gather is then one contiguous row per key.
    values = keys.co[:, 1].reshape(count, length).T.copy()
    right_handles = keys.handle_right[:, 1].reshape(count, length).T.copy()
    left_handles = keys.handle_left[:, 1].reshape(count, length).T.copy()
    weights = weights[:, :, None]
    out = np.empty((count, len(samples)))
    # In blocks of samples: small temporaries are reused, where large ones cost page faults.
    for first_sample in range(0, len(samples), _BLOCK):
        block = slice(first_sample, first_sample + _BLOCK)
        low, high = left[block], right[block]
        out[:, block] = (weights[0, block] * values[low] + weights[1, block] * right_handles[low]
                         + weights[2, block] * left_handles[high] + weights[3, block] * values[high]).T
    return out


#: Samples per block in evaluate_alike.
_BLOCK = 128


def curve_ranks(frames: np.ndarray, curve: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Frames of many curves as one increasing scale: curve c's frames in [low_c, high_c] map
    into [c + 1/4, c + 3/4] (outside, up to c or c + 1), so one searchsorted finds positions
    within each curve. Rounding blurs it within ~1e-12 of a curve's span: only at its keys, where
    evaluate() snaps to the key anyway."""
    span = np.where(high > low, high - low, 1.0)
    return curve + np.clip(0.25 + 0.5 * (frames - low) / span, 0.0, 0.999)


def _ranked_many(keys: Keys, offsets: np.ndarray, frames: np.ndarray, curve: np.ndarray):
    """For frames of many curves laid end to end (see evaluate_many): every key's and every
    frame's curve_ranks, whose searchsorted finds a frame among its own curve's keys, and each
    frame's curve's first and last key rows."""
    key_frames = keys.co[:, 0]
    first, last = offsets[:-1], offsets[1:] - 1
    curve_of_key = np.repeat(np.arange(len(first)), np.diff(offsets))
    # A curve without keys has no samples; its bounds are only kept in range.
    low, high = (key_frames[np.clip(ends, 0, max(len(key_frames) - 1, 0))] for ends in (first, last))
    scale = curve_ranks(key_frames, curve_of_key, low[curve_of_key], high[curve_of_key])
    ranked = curve_ranks(frames, curve, low[curve], high[curve])
    return scale, ranked, first[curve], last[curve]


def evaluate_many(keys: Keys, offsets: np.ndarray, frames: np.ndarray, curve: np.ndarray) -> np.ndarray:
    """evaluate() of many curves at once: ``keys`` are the curves laid end to end (curve c at rows
    ``offsets[c]:offsets[c + 1]``; each one sampled has 2 or more valid keys), ``frames`` (m,) the
    frames to evaluate and ``curve`` (m,) which curve each belongs to; in one pass over all
    segments."""
    frames = np.asarray(frames, dtype=float)
    scale, ranked, first, last = _ranked_many(keys, offsets, frames, np.asarray(curve))
    position = np.searchsorted(scale, ranked)
    segment = np.clip(np.searchsorted(scale, ranked, side="right") - 1, first, last - 1)
    return _evaluate_at(keys, frames, segment, position, first, last)


def key_distance_many(keys: Keys, offsets: np.ndarray, frames: np.ndarray, curve: np.ndarray) -> np.ndarray:
    """How far each of ``frames`` (m,) lies from the nearest key of its ``curve`` (m,), the curves
    laid end to end as evaluate_many takes them (each one asked about has 2 or more keys)."""
    frames = np.asarray(frames, dtype=float)
    scale, ranked, first, last = _ranked_many(keys, offsets, frames, np.asarray(curve))
    after = np.clip(np.searchsorted(scale, ranked), first + 1, last)
    key_frames = keys.co[:, 0]
    return np.minimum(np.abs(frames - key_frames[after - 1]), np.abs(key_frames[after] - frames))
