"""The slope families: a slope (or an incoming and an outgoing slope) per key, for one curve or a
stack of curves of one key count, shape (..., n): Catmull-Rom/cardinal, the natural C2 spline (its
banded solves), monotone (PCHIP), Kochanek–Bartels, and Maya's tangent types."""

from __future__ import annotations

import math

import numpy as np

from .. import checks
from .data import (
    CATMULL_ROM_ENDS, CLAMP_TOLERANCE, NATURAL_ENDS, PERIODIC_TOLERANCE, TANGENT_KINDS, _curves,
    _linear_slopes, _segments,
)


def _catmull_rom(times: np.ndarray, values: np.ndarray, tension: float, end: str) -> np.ndarray:
    durations, chords = _segments(times, values)
    scale = 1.0 - tension
    slopes = np.empty(times.shape)
    slopes[..., 1:-1] = scale * (values[..., 2:] - values[..., :-2]) / (
        times[..., 2:] - times[..., :-2]
    )
    # A virtual key one segment beyond the end: REPEAT holds the end value there (half the end
    # chord), REFLECT mirrors the neighbour (the whole end chord), ZERO is simply flat.
    end_factor = {"REPEAT": 0.5, "REFLECT": 1.0, "ZERO": 0.0}[end]
    slopes[..., 0] = scale * end_factor * chords[..., 0]
    slopes[..., -1] = scale * end_factor * chords[..., -1]
    return slopes


def catmull_rom_slopes(
    times: np.ndarray, values: np.ndarray, tension: float = 0.0, end: str = "REPEAT"
) -> np.ndarray:
    """Cardinal (Catmull-Rom when tension τ = 0) slopes per key, shape (..., n), in value per frame:
    m_k = (1 − τ)·(v_{k+1} − v_{k−1})/(t_{k+1} − t_{k−1}), the cardinal tangent
    s·(P_{k+1} − P_{k−1}) of basis.cardinal_to_hermite with s = (1 − τ)/2, per frame and for uneven
    spacing. End keys: "REPEAT" (a virtual key at t_0 − h_0 repeating v_0, so
    m_0 = (1 − τ)(v_1 − v_0)/(2h_0)),
    "REFLECT" (virtual value 2v_0 − v_1 there: m_0 = (1 − τ)(v_1 − v_0)/h_0) or "ZERO" (m_0 = 0);
    the last key likewise. τ in [-1, 1]; times and values broadcast, frames strictly increasing."""
    frames, numbers = _curves(times, values)
    tension = checks.in_range(tension, "tension", -1.0, 1.0)
    return _catmull_rom(frames, numbers, tension, checks.choice(end, "end", CATMULL_ROM_ENDS))


def _solve_tridiagonal(
    lower: np.ndarray, diagonal: np.ndarray, upper: np.ndarray, rhs: np.ndarray
) -> np.ndarray:
    """x with lower[k]·x[k−1] + diagonal[k]·x[k] + upper[k]·x[k+1] = rhs[k] along the last axis
    (lower[0], upper[−1] unused), by the Thomas algorithm: forward elimination, back substitution.
    Leading axes broadcast, so rhs may stack right-hand sides in front. No pivoting: every system
    built here is diagonally dominant or (NOT_A_KNOT) eliminates to positive pivots."""
    batch = np.broadcast_shapes(diagonal.shape[:-1], rhs.shape[:-1])
    count = diagonal.shape[-1]
    bands = (lower, diagonal, upper, rhs)
    single = math.prod(batch) == 1
    if single:
        # One system (however wrapped): Python floats cost ~50 ns an operation, 0-d numpy
        # arrays ~1 µs, which made a million-key curve 8x slower.
        a, b, c, d = (np.broadcast_to(band, batch + (count,)).ravel().tolist() for band in bands)
        c_prime, d_prime = [0.0] * count, [0.0] * count
    else:
        # Key index first, so every step of the sweep reads contiguous memory.
        a, b, c, d = (np.ascontiguousarray(np.moveaxis(band, -1, 0)) for band in bands)
        c_prime, d_prime = np.empty(b.shape), np.empty((count,) + batch)
    c_prime[0] = c[0] / b[0]
    d_prime[0] = d[0] / b[0]
    for k in range(1, count):
        pivot = b[k] - a[k] * c_prime[k - 1]
        c_prime[k] = c[k] / pivot
        d_prime[k] = (d[k] - a[k] * d_prime[k - 1]) / pivot
    for k in range(count - 2, -1, -1):
        d_prime[k] = d_prime[k] - c_prime[k] * d_prime[k + 1]
    return np.reshape(d_prime, batch + (count,)) if single else np.moveaxis(d_prime, 0, -1)


def _c2_rows(durations: np.ndarray, chords: np.ndarray) -> tuple[np.ndarray, ...]:
    """The C2 condition at keys 1..n−2 as tridiagonal rows in the slopes. A Hermite segment has
    v''(t_k+) = (6Δ_k − 4m_k − 2m_{k+1})/h_k and v''(t_{k+1}−) = (2m_k + 4m_{k+1} − 6Δ_k)/h_k;
    equating them at key k and multiplying by h_{k−1}h_k/2 gives
    h_k·m_{k−1} + 2(h_{k−1} + h_k)·m_k + h_{k−1}·m_{k+1} = 3(h_k·Δ_{k−1} + h_{k−1}·Δ_k)."""
    before, after = durations[..., :-1], durations[..., 1:]
    return (
        after,
        2.0 * (before + after),
        before,
        3.0 * (after * chords[..., :-1] + before * chords[..., 1:]),
    )


def _single_polynomial(durations: np.ndarray, chords: np.ndarray) -> np.ndarray:
    """Slopes of the one polynomial through 2 keys (the line) or 3 keys (the parabola), which is
    what NOT_A_KNOT means for so few keys: v'' = 2c with c = (Δ_1 − Δ_0)/(h_0 + h_1), and the
    parabola's slope equals the chord slope at each segment's midpoint."""
    if durations.shape[-1] == 1:
        return np.concatenate([chords, chords], axis=-1)
    curvature = (chords[..., 1] - chords[..., 0]) / (durations[..., 0] + durations[..., 1])
    return np.stack(
        [
            chords[..., 0] - curvature * durations[..., 0],
            chords[..., 0] + curvature * durations[..., 0],
            chords[..., 1] + curvature * durations[..., 1],
        ],
        axis=-1,
    )


def _periodic(durations: np.ndarray, chords: np.ndarray) -> np.ndarray:
    """PERIODIC slopes: the C2 rows at every key of the loop, key 0 (≡ key n−1) joining the last
    segment to the first. Unknowns m_0..m_{N−1}, N = n − 1; the rows are cyclic tridiagonal, with
    corner entries A[0, N−1] and A[N−1, 0], solved by Sherman–Morrison around one Thomas sweep."""
    unknowns = durations.shape[-1]
    if unknowns == 1:
        # One segment with equal end values: the constant line, m = Δ_0 (≈ 0).
        return np.concatenate([chords, chords], axis=-1)
    previous_h = np.roll(durations, 1, axis=-1)
    previous_chord = np.roll(chords, 1, axis=-1)
    lower = durations.copy()
    diagonal = 2.0 * (previous_h + durations)
    upper = previous_h.copy()
    rhs = 3.0 * (durations * previous_chord + previous_h * chords)
    if unknowns == 2:
        # Key 0's previous neighbour is key 1 and so is its next: the corners fold onto the band.
        upper[..., 0] += lower[..., 0]
        lower[..., 1] += upper[..., 1]
        slopes = _solve_tridiagonal(lower, diagonal, upper, rhs)
    else:
        top_corner, bottom_corner = lower[..., 0], upper[..., -1]
        # A = B + u·vᵀ with u = (γ, 0, …, 0, A[N−1,0]) and v = (1, 0, …, 0, A[0,N−1]/γ); γ = −b_0
        # keeps B's first pivot away from zero (Numerical Recipes' "cyclic").
        gamma = -diagonal[..., 0]
        diagonal[..., 0] -= gamma
        diagonal[..., -1] -= bottom_corner * top_corner / gamma
        u = np.zeros(rhs.shape)
        u[..., 0] = gamma
        u[..., -1] = bottom_corner
        y, z = _solve_tridiagonal(lower, diagonal, upper, np.stack([rhs, u]))
        factor = (y[..., 0] + top_corner * y[..., -1] / gamma) / (
            1.0 + z[..., 0] + top_corner * z[..., -1] / gamma
        )
        slopes = y - factor[..., None] * z
    return np.concatenate([slopes, slopes[..., :1]], axis=-1)


def _natural(times: np.ndarray, values: np.ndarray, end: str) -> np.ndarray:
    durations, chords = _segments(times, values)
    count = times.shape[-1]
    if end == "PERIODIC":
        _check_periodic(values, "values")
        return _periodic(durations, chords)
    if end == "NOT_A_KNOT" and count <= 3:
        return _single_polynomial(durations, chords)
    lower, upper, rhs = np.zeros(times.shape), np.zeros(times.shape), np.zeros(times.shape)
    diagonal = np.ones(times.shape)
    rows = _c2_rows(durations, chords)
    for band, interior in zip((lower, diagonal, upper, rhs), rows):
        band[..., 1:-1] = interior
    # ZERO_SLOPE keeps the identity rows with zero right-hand side: m_0 = m_{n−1} = 0.
    if end == "NATURAL":
        # v''(t_0) = 0: 2m_0 + m_1 = 3Δ_0; v''(t_{n−1}) = 0: m_{n−2} + 2m_{n−1} = 3Δ_{n−2}.
        diagonal[..., 0], upper[..., 0], rhs[..., 0] = 2.0, 1.0, 3.0 * chords[..., 0]
        lower[..., -1], diagonal[..., -1], rhs[..., -1] = 1.0, 2.0, 3.0 * chords[..., -1]
    elif end == "NOT_A_KNOT":
        # v''' equal on both sides of key 1, (m_0 + m_1 − 2Δ_0)/h_0² = (m_1 + m_2 − 2Δ_1)/h_1²,
        # with m_2 eliminated through key 1's C2 row (de Boor); mirrored at key n−2.
        h0, h1, d0, d1 = durations[..., 0], durations[..., 1], chords[..., 0], chords[..., 1]
        span = h0 + h1
        diagonal[..., 0], upper[..., 0] = h1, span
        rhs[..., 0] = ((h0 + 2.0 * span) * h1 * d0 + h0 * h0 * d1) / span
        h0, h1, d0, d1 = durations[..., -1], durations[..., -2], chords[..., -1], chords[..., -2]
        span = h0 + h1
        lower[..., -1], diagonal[..., -1] = span, h1
        rhs[..., -1] = ((h0 + 2.0 * span) * h1 * d0 + h0 * h0 * d1) / span
    return _solve_tridiagonal(lower, diagonal, upper, rhs)


def _check_periodic(values: np.ndarray, name: str) -> None:
    spread = np.max(values, axis=-1) - np.min(values, axis=-1)
    mismatch = np.abs(values[..., -1] - values[..., 0]) > PERIODIC_TOLERANCE * spread
    if np.any(mismatch):
        curve = np.atleast_2d(values)[tuple(np.argwhere(np.atleast_1d(mismatch))[0])]
        first, last = float(curve[0]), float(curve[-1])
        raise ValueError(
            f"{name}: PERIODIC needs the first and last values equal (within {PERIODIC_TOLERANCE:g}"
            f" of the value range), got {first!r} and {last!r}"
        )


def natural_slopes(times: np.ndarray, values: np.ndarray, end: str = "ZERO_SLOPE") -> np.ndarray:
    """Slopes (..., n) of the interpolating piecewise-cubic C2 spline (the notes' "Interpolating
    Spline"): one global solve of the tridiagonal system in the slopes, for uneven spacing
    h_k·m_{k−1} + 2(h_{k−1} + h_k)·m_k + h_{k−1}·m_{k+1} = 3(h_k·Δ_{k−1} + h_{k−1}·Δ_k) at every
    interior key (Δ_k the chord slopes), batched over leading axes. End conditions: "ZERO_SLOPE"
    (m_0 = m_{n−1} = 0, the notes' choice), "NATURAL" (v'' = 0 at both ends), "NOT_A_KNOT" (v'''
    continuous at the second and second-to-last keys: one cubic through 4 keys, the parabola
    through 3, the line through 2) and "PERIODIC" (a cycle of period t_{n−1} − t_0, C1 and C2
    across the wrap; needs v_{n−1} = v_0 within 1e-9 of the value range)."""
    frames, numbers = _curves(times, values)
    return _natural(frames, numbers, checks.choice(end, "end", NATURAL_ENDS))


def _pchip_end(h0: np.ndarray, h1: np.ndarray, d0: np.ndarray, d1: np.ndarray) -> np.ndarray:
    """The one-sided three-point end slope, limited to keep the end segment monotone."""
    slope = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1)
    slope = np.where(np.sign(slope) != np.sign(d0), 0.0, slope)
    too_steep = (np.sign(d0) != np.sign(d1)) & (np.abs(slope) > 3.0 * np.abs(d0))
    return np.where(too_steep, 3.0 * d0, slope)


def _monotone(times: np.ndarray, values: np.ndarray) -> np.ndarray:
    durations, chords = _segments(times, values)
    if times.shape[-1] == 2:
        return np.concatenate([chords, chords], axis=-1)
    slopes = np.empty(times.shape)
    before, after = chords[..., :-1], chords[..., 1:]
    w_before = 2.0 * durations[..., 1:] + durations[..., :-1]
    w_after = durations[..., 1:] + 2.0 * durations[..., :-1]
    agree = np.sign(before) * np.sign(after) > 0
    # The weighted harmonic mean (w1 + w2)/(w1/Δ_{k−1} + w2/Δ_k), written without reciprocals
    # so tiny chords cannot overflow; where the chords disagree the key is an extremum: flat.
    denominator = np.where(agree, w_before * after + w_after * before, 1.0)
    slopes[..., 1:-1] = np.where(agree, (w_before + w_after) * before * after / denominator, 0.0)
    # The last key is the first one seen backwards in time.
    for key, inner in ((0, 1), (-1, -2)):
        slopes[..., key] = _pchip_end(
            durations[..., key], durations[..., inner], chords[..., key], chords[..., inner]
        )
    return slopes


def monotone_slopes(times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """No-overshoot slopes (..., n) by Fritsch–Butland (1984) with Brodlie's weights, i.e. PCHIP
    as in MATLAB and scipy: m_k = 0 where the chords Δ_{k−1}, Δ_k differ in sign or one is zero
    (local extrema and plateaus are flat), else the weighted harmonic mean
    m_k = (w1 + w2)/(w1/Δ_{k−1} + w2/Δ_k), w1 = 2h_k + h_{k−1}, w2 = h_k + 2h_{k−1}; the ends take
    the one-sided three-point slope, zeroed or capped at 3Δ like PCHIP. Then 0 ≤ m/Δ ≤ 3 at both
    ends of every segment, inside Fritsch–Carlson's monotonicity region, so each segment stays
    within its two keys' values. Chosen over Fritsch–Carlson's two-pass rescaling because it is
    one closed form per key (local, time-reversal symmetric, order-independent) and matches what
    users know from PCHIP; over Steffen because it keeps more of the spline's roundness."""
    return _monotone(*_curves(times, values))


def _tcb(
    times: np.ndarray, values: np.ndarray, tension: float, continuity: float, bias: float
) -> tuple[np.ndarray, np.ndarray]:
    durations = np.diff(times, axis=-1)
    steps = np.diff(values, axis=-1)
    zero = np.zeros(steps.shape[:-1] + (1,))
    # REPEAT-style ends: a virtual key one segment beyond the end, repeating the end value.
    back = np.concatenate([zero, steps], axis=-1)
    forward = np.concatenate([steps, zero], axis=-1)
    h_back = np.concatenate([durations[..., :1], durations], axis=-1)
    h_forward = np.concatenate([durations, durations[..., -1:]], axis=-1)
    scale = 1.0 - tension
    plus_c, minus_c, plus_b, minus_b = 1 + continuity, 1 - continuity, 1 + bias, 1 - bias
    outgoing = scale * (plus_c * plus_b * back + minus_c * minus_b * forward)
    incoming = scale * (minus_c * plus_b * back + plus_c * minus_b * forward)
    # Kochanek–Bartels' tangents are (these)/2 per unit segment parameter; scaled for unequal
    # intervals by 2h/(h_back + h_forward) and divided by that segment's h they become per frame.
    span = h_back + h_forward
    return incoming / span, outgoing / span


def tcb_slopes(
    times: np.ndarray,
    values: np.ndarray,
    tension: float = 0.0,
    continuity: float = 0.0,
    bias: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Kochanek–Bartels (incoming, outgoing) slopes, each (..., n). Per unit segment parameter
    D_out = (1−T)(1+C)(1+B)/2·(v_k − v_{k−1}) + (1−T)(1−C)(1−B)/2·(v_{k+1} − v_k) and
    D_in  = (1−T)(1−C)(1+B)/2·(v_k − v_{k−1}) + (1−T)(1+C)(1−B)/2·(v_{k+1} − v_k), adjusted for
    unequal intervals (D_in·2h_{k−1}/(h_{k−1} + h_k), D_out·2h_k/(h_{k−1} + h_k)) and turned into
    slopes per frame: m = 2D/(h_{k−1} + h_k). T = C = B = 0 is Catmull-Rom; C ≠ 0 breaks the key.
    Ends as REPEAT: a virtual key one segment out repeating the end value. T, C, B in [-1, 1]."""
    frames, numbers = _curves(times, values)
    return _tcb(
        frames,
        numbers,
        checks.in_range(tension, "tension", -1.0, 1.0),
        checks.in_range(continuity, "continuity", -1.0, 1.0),
        checks.in_range(bias, "bias", -1.0, 1.0),
    )


def _flat_keys(values: np.ndarray, interior_extrema: bool) -> np.ndarray:
    """Keys equal to a neighbour within CLAMP_TOLERANCE (and, if asked, interior local extrema)."""
    steps = np.diff(values, axis=-1)
    tolerance = CLAMP_TOLERANCE * np.maximum(1.0, np.max(np.abs(values), axis=-1, keepdims=True))
    equal = np.abs(steps) <= tolerance
    flat = np.zeros(values.shape, dtype=bool)
    flat[..., :-1] |= equal
    flat[..., 1:] |= equal
    if interior_extrema:
        flat[..., 1:-1] |= np.sign(steps[..., :-1]) * np.sign(steps[..., 1:]) <= 0
    return flat


def _tangent_kind(
    times: np.ndarray, values: np.ndarray, kind: str
) -> tuple[np.ndarray, np.ndarray]:
    if kind == "FLAT":
        flat = np.zeros(times.shape)
        return flat, flat
    if kind == "LINEAR":
        return _linear_slopes(times, values)
    slopes = _catmull_rom(times, values, 0.0, "REPEAT")
    if kind == "CLAMPED":
        slopes = np.where(_flat_keys(values, interior_extrema=True), 0.0, slopes)
    elif kind == "PLATEAU":
        flat = _flat_keys(values, interior_extrema=True)
        flat[..., 0] = flat[..., -1] = True
        _, chords = _segments(times, values)
        # |m_k| ≤ 3·min(|Δ_{k−1}|, |Δ_k|) keeps 0 ≤ m/Δ ≤ 3 at both ends of every segment (the
        # spline slope has its chords' sign away from extrema), so no segment overshoots.
        limit = np.full(times.shape, np.inf)
        limit[..., 1:-1] = 3.0 * np.minimum(np.abs(chords[..., :-1]), np.abs(chords[..., 1:]))
        slopes = np.where(flat, 0.0, np.clip(slopes, -limit, limit))
    return slopes, slopes


def tangent_type_slopes(
    times: np.ndarray, values: np.ndarray, kind: str
) -> tuple[np.ndarray, np.ndarray]:
    """(incoming, outgoing) slopes (..., n) of Maya's common tangent types:
    "FLAT" — horizontal tangents, every key eases in and out;
    "LINEAR" — each side points straight at the neighbouring key (incoming = chord from the
    previous key, outgoing = chord to the next), so the key is broken where the chords differ;
    "SPLINE" — smooth through the key, from the previous key toward the next (Catmull-Rom,
    m_k = (v_{k+1} − v_{k−1})/(t_{k+1} − t_{k−1}), REPEAT ends);
    "CLAMPED" — spline, but flat where the key equals a neighbour (within CLAMP_TOLERANCE of the
    curve's size) or is a local peak or dip, so holds never overshoot (a very uneven monotone run
    can still overshoot a little; PLATEAU cannot);
    "PLATEAU" — spline, flat at peaks, dips, holds and the first and last keys, and each slope
    limited to 3·min(|Δ_{k−1}|, |Δ_k|) so no segment leaves the range of its two keys."""
    frames, numbers = _curves(times, values)
    return _tangent_kind(frames, numbers, checks.choice(kind, "kind", TANGENT_KINDS))
