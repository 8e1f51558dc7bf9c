"""Keyframe interpolators for Blender F-curves: a slope per key side, written as exact Bézier keys.

Every cubic mode reduces to "compute a slope (or an incoming and an outgoing slope) per key"
(DESIGN.md, invariant 2): the cubic Hermite segment from (t_k, v_k) with slope m_out_k to
(t_{k+1}, v_{k+1}) with slope m_in_{k+1} is exactly Blender's Bézier segment whose handles lie at
one third of the segment's duration h_k = t_{k+1} − t_k:

    right handle of key k    = (t_k + h_k/3,         v_k + m_out_k·h_k/3)
    left handle of key k + 1 = (t_{k+1} − h_k/3,     v_{k+1} − m_in_{k+1}·h_k/3)

(the Bézier-to-Hermite relation X'(0) = 3(X2 − X1) of basis.BEZIER_TO_HERMITE, with the time
coordinate then linear in the segment parameter).  Slopes are in value per frame, so uneven key
spacing needs no special care once the slopes are right.

Data flows one way: the operator reads an F-curve's keys in bulk into a `Keys` (Blender's raw DNA
enum integers, float64 arrays), `plan()` computes the new keys without touching its input, and the
operator writes them back as native keys; `plan_many()` is the same for a list of curves, with
the slopes of curves of one key count computed as one stack.  The batched slope functions
(`catmull_rom_slopes`, `natural_slopes`, ...) broadcast over leading axes, shape (..., n), for
many curves in one call.
`evaluate()` is Blender's F-curve evaluation of what this module writes, the tests' oracle.

numpy only (Blender ships it); never bpy or mathutils.  The maths is float64; Blender stores
float32, so a written curve matches this module's to about 1e-6 of its value range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import partial
from typing import Callable, Sequence

import numpy as np

from . import basis, checks

# --- Blender's raw DNA enum integers (what foreach_get/foreach_set exchange) -----------------

INTERPOLATION_CONSTANT = 0
INTERPOLATION_LINEAR = 1
INTERPOLATION_BEZIER = 2
INTERPOLATION_ELASTIC = 7
INTERPOLATION_SINE = 12

EASING_AUTO = 0
EASING_EASE_IN = 1
EASING_EASE_OUT = 2
EASING_EASE_IN_OUT = 3

HANDLE_FREE = 0
HANDLE_AUTO = 1
HANDLE_VECTOR = 2
HANDLE_ALIGNED = 3
HANDLE_AUTO_CLAMPED = 4

#: Handle types Blender recomputes itself on every update(): never written for a cubic mode.
AUTOMATIC_HANDLES = (HANDLE_AUTO, HANDLE_VECTOR, HANDLE_AUTO_CLAMPED)

# --- the modes and their option values --------------------------------------------------------

MODES = (
    "CATMULL_ROM", "NATURAL", "MONOTONE", "TCB", "BSPLINE", "LINEAR", "STEPPED", "EASE", "TANGENT"
)
CATMULL_ROM_ENDS = ("REPEAT", "REFLECT", "ZERO")
NATURAL_ENDS = ("ZERO_SLOPE", "NATURAL", "NOT_A_KNOT", "PERIODIC")
TANGENT_KINDS = ("FLAT", "LINEAR", "SPLINE", "CLAMPED", "PLATEAU")
TANGENT_TYPES = ("CUSTOM",) + TANGENT_KINDS
TANGENT_UNITS = ("SLOPE", "ANGLE")
EASES = ("IN", "OUT", "IN_OUT")
EASE_SHAPES = ("CUBIC", "SINE")
STEPS = ("CURRENT", "NEXT")
BSPLINE_KNOTS = ("KEY_FRAMES", "UNIFORM")

#: Blender's fcurve.evaluate returns a key's own value within this many frames of it.
KEY_SNAP = 1e-4

#: Blender treats keys closer than this many frames as one (BEZT_BINARYSEARCH_THRESH): update()
#: merges them, so no two keys may be written this close.
KEY_MERGE_DISTANCE = 0.01

#: STEPPED NEXT puts its hold key this many frames after the key (or half the segment if
#: shorter): well clear of KEY_MERGE_DISTANCE, and far below a frame.
HOLD_OFFSET = 0.1

#: CLAMPED/PLATEAU treat two key values as equal within this fraction of max(1, max |value|):
#: values typed alike round alike in float32 (relative 6e-8), with room for a few edits' noise.
CLAMP_TOLERANCE = 1e-6

#: PERIODIC accepts first and last values this close, relative to the curve's value range.
PERIODIC_TOLERANCE = 1e-9

#: A B-spline joint with one handle longer than this many times the other is written FREE, not
#: ALIGNED (see _plan_bspline): the float32 error it then escapes grows with the ratio.
_ALIGNED_LENGTH_RATIO = 16.0

#: Incoming and outgoing slopes this close (relatively) are one slope: the key gets ALIGNED.
_SAME_SLOPE = 1e-12

#: Solving x(u) = frame on a Bézier segment stops once every step moves u by less than this.
_PARAMETER_TOLERANCE = 2e-13
#: Safeguarded Newton steps at most: bisection alone reaches 2⁻⁴² ≈ 2e-13 in u by then.
_SOLVE_STEPS = 42

_M_HERMITE = np.array(basis.to_float(basis.M_HERMITE))
_BSPLINE_TO_BEZIER = np.array(basis.to_float(basis.BSPLINE_TO_BEZIER))


# --- the data ---------------------------------------------------------------------------------


@dataclass
class Keys:
    """The keys of ONE F-curve, n of them, in Blender's own terms (the raw DNA enum integers).

    A key's `interpolation` and `easing` govern the segment that starts at it."""

    co: np.ndarray
    """(n, 2) float: [frame, value] per key, frames strictly increasing."""
    handle_left: np.ndarray
    """(n, 2) float: the left (incoming) Bézier handle, [frame, value]."""
    handle_right: np.ndarray
    """(n, 2) float: the right (outgoing) Bézier handle, [frame, value]."""
    interpolation: np.ndarray
    """(n,) int: INTERPOLATION_CONSTANT 0, _LINEAR 1, _BEZIER 2, _SINE 12; others pass through."""
    easing: np.ndarray
    """(n,) int: EASING_AUTO 0, _EASE_IN 1, _EASE_OUT 2, _EASE_IN_OUT 3."""
    handle_left_type: np.ndarray
    """(n,) int: HANDLE_FREE 0, _AUTO 1, _VECTOR 2, _ALIGNED 3, _AUTO_CLAMPED 4."""
    handle_right_type: np.ndarray
    """(n,) int: as handle_left_type."""
    select: np.ndarray
    """(n,) bool: the key is selected (only selected keys are changed)."""

    @classmethod
    def from_points(
        cls,
        frames: np.ndarray,
        values: np.ndarray,
        interpolation: int = INTERPOLATION_BEZIER,
        select: bool = True,
    ) -> Keys:
        """Keys at (frames[k], values[k]) with straight-line handles: each pointing at its
        neighbour key at one third of the segment (the first and last along their segment), type
        FREE, easing AUTO, one interpolation for all, all selected or none."""
        frames, values = _curves(frames, values, "frames", "values")
        if frames.ndim != 1:
            raise ValueError(f"frames must be one curve (1-D), got shape {frames.shape}")
        chords = _linear_slopes(frames, values)
        left, right = _hermite_handles(frames, values, *chords, 1 / 3, 1 / 3)
        count = frames.shape[0]
        return cls(
            co=np.stack([frames, values], axis=-1),
            handle_left=left,
            handle_right=right,
            interpolation=np.full(count, interpolation),
            easing=np.full(count, EASING_AUTO),
            handle_left_type=np.full(count, HANDLE_FREE),
            handle_right_type=np.full(count, HANDLE_FREE),
            select=np.full(count, select),
        )

    def copy(self) -> Keys:
        """A deep copy: no array is shared with self."""
        return Keys(**{name: np.array(getattr(self, name)) for name in _KEY_FIELDS})


_KEY_FIELDS = (
    "co",
    "handle_left",
    "handle_right",
    "interpolation",
    "easing",
    "handle_left_type",
    "handle_right_type",
    "select",
)


@dataclass(frozen=True)
class Options:
    """Every mode's options (the operator's redo panel holds them all); each mode reads its own.
    Construction validates every field, so an Options that exists is a valid one."""

    tension: float = 0.0
    """CATMULL_ROM and TCB: τ in [-1, 1]; slopes scale by (1 − τ): 0 is Catmull-Rom, 1 flat."""
    catmull_rom_end: str = "REPEAT"
    """CATMULL_ROM end keys: REPEAT (virtual key repeating the end value), REFLECT, ZERO slope."""
    natural_end: str = "ZERO_SLOPE"
    """NATURAL end condition: ZERO_SLOPE (the notes'), NATURAL, NOT_A_KNOT, PERIODIC (cycles)."""
    continuity: float = 0.0
    """TCB continuity in [-1, 1]: 0 smooth; otherwise the key's two slopes differ (a corner)."""
    bias: float = 0.0
    """TCB bias in [-1, 1]: > 0 follows the incoming chord (overshoot), < 0 the outgoing one."""
    ease: str = "IN_OUT"
    """EASE: IN slow at the segment's start, OUT slow at its end, IN_OUT both (as in Blender)."""
    ease_shape: str = "CUBIC"
    """EASE: CUBIC (Bézier, flat handles) or SINE (Blender's native Sinusoidal interpolation)."""
    strength: float = 2 / 3
    """EASE CUBIC: flat handles are strength·h/2 long, in [0, 1]; 2/3 gives h/3, smoothstep."""
    step: str = "CURRENT"
    """STEPPED: CURRENT holds each key's value; NEXT shows the next key's value right after it."""
    bspline_knots: str = "KEY_FRAMES"
    """BSPLINE: KEY_FRAMES (knots at the key frames: keys keep their frames, values move) or
    UNIFORM (the keys as 2-D control points of a uniform B-spline: frames move, keys are added)."""
    tangent_type: str = "CUSTOM"
    """TANGENT: CUSTOM (the slopes below) or Maya's FLAT, LINEAR, SPLINE, CLAMPED, PLATEAU."""
    tangent_unit: str = "SLOPE"
    """TANGENT CUSTOM: SLOPE (value per frame) or ANGLE (degrees, slope = tan, |angle| < 90)."""
    tangent_in: float = 0.0
    """TANGENT CUSTOM: the incoming tangent, in tangent_unit."""
    tangent_out: float = 0.0
    """TANGENT CUSTOM: the outgoing tangent, in tangent_unit (used only when broken)."""
    weight_in: float = 1 / 3
    """TANGENT CUSTOM: left handle x-length as a fraction of the previous segment, in (0, 1]."""
    weight_out: float = 1 / 3
    """TANGENT CUSTOM: right handle x-length as a fraction of the next segment, in (0, 1]."""
    broken: bool = False
    """TANGENT CUSTOM: False makes the outgoing tangent equal the incoming one (one slope)."""

    def __post_init__(self) -> None:
        for name in ("tension", "continuity", "bias"):
            checks.in_range(getattr(self, name), name, -1.0, 1.0)
        checks.in_range(self.strength, "strength", 0.0, 1.0)
        checks.in_range(self.weight_in, "weight_in", 0.0, 1.0, open_low=True)
        checks.in_range(self.weight_out, "weight_out", 0.0, 1.0, open_low=True)
        checks.choice(self.catmull_rom_end, "catmull_rom_end", CATMULL_ROM_ENDS)
        checks.choice(self.natural_end, "natural_end", NATURAL_ENDS)
        checks.choice(self.ease, "ease", EASES)
        checks.choice(self.ease_shape, "ease_shape", EASE_SHAPES)
        checks.choice(self.step, "step", STEPS)
        checks.choice(self.bspline_knots, "bspline_knots", BSPLINE_KNOTS)
        checks.choice(self.tangent_type, "tangent_type", TANGENT_TYPES)
        checks.choice(self.tangent_unit, "tangent_unit", TANGENT_UNITS)
        for name in ("tangent_in", "tangent_out"):
            if self.tangent_unit == "ANGLE":
                checks.in_range(getattr(self, name), name, -90.0, 90.0, open_low=True, open_high=True)
            else:
                checks.in_range(getattr(self, name), name)
        if not isinstance(self.broken, bool):
            raise ValueError(f"broken must be True or False, got {self.broken!r}")


@dataclass(frozen=True)
class Result:
    """What plan() would write: the complete new keys of the curve and what changed."""

    keys: Keys
    """The new keys of the whole curve (BSPLINE and STEPPED NEXT may add keys)."""
    changed_keys: int
    """How many of the input keys the mode rewrote (selected keys it applied to)."""
    added_keys: int
    """How many keys the mode inserted."""
    notes: list[str] = field(default_factory=list)
    """Human-readable remarks for the operator's report (added keys, skipped keys, ...)."""


# --- boundary validation ----------------------------------------------------------------------


def _finite(array: np.ndarray, name: str) -> None:
    if not np.all(np.isfinite(array)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise ValueError(f"{name} must be finite, got {float(array[bad])!r} at index {bad}")


def _increasing(frames: np.ndarray, name: str) -> None:
    steps = np.diff(frames, axis=-1)
    if not np.all(steps > 0):
        index = tuple(int(i) for i in np.argwhere(~(steps > 0))[0])
        earlier = float(frames[index])
        later = float(frames[index[:-1] + (index[-1] + 1,)])
        problem = "coincide" if earlier == later else "are out of order"
        raise ValueError(
            f"{name}: frames must be strictly increasing; "
            f"frames {earlier!r} and {later!r} {problem}"
        )


def _curves(
    times: np.ndarray, values: np.ndarray, times_name: str = "times", values_name: str = "values"
) -> tuple[np.ndarray, np.ndarray]:
    """Validated float64 (..., n) frames and values, broadcast against each other."""
    try:
        frames = np.asarray(times, dtype=float)
        numbers = np.asarray(values, dtype=float)
        frames, numbers = np.broadcast_arrays(frames, numbers)
    except (TypeError, ValueError):
        raise ValueError(
            f"{times_name} and {values_name} must be arrays of numbers of one shape (..., n)"
        ) from None
    count = frames.shape[-1] if frames.ndim else 0
    if count < 2:
        raise ValueError(f"{times_name}: need at least 2 keys, got {count}")
    _finite(frames, times_name)
    _finite(numbers, values_name)
    _increasing(frames, times_name)
    return frames, numbers


def _slope_array(slopes: np.ndarray, shape: tuple[int, ...], name: str) -> np.ndarray:
    try:
        array = np.broadcast_to(np.asarray(slopes, dtype=float), shape)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must broadcast to the keys' shape {shape}") from None
    _finite(array, name)
    return array


def _checked(keys: Keys) -> Keys:
    """A validated deep copy of keys: float64 coordinates, integer enums, bool selection."""
    if not isinstance(keys, Keys):
        raise ValueError(f"keys must be a Keys, got {type(keys).__name__}")
    co = np.array(keys.co, dtype=float)
    if co.ndim != 2 or co.shape[1] != 2:
        raise ValueError(f"keys: co must have shape (n, 2), got {co.shape}")
    count = co.shape[0]
    if count < 2:
        raise ValueError(f"keys: need at least 2 keys, got {count}")
    arrays: dict[str, np.ndarray] = {"co": co}
    for name in _KEY_FIELDS[1:]:
        array = np.array(getattr(keys, name))
        shape = (count, 2) if name.startswith("handle_") and "type" not in name else (count,)
        if array.shape != shape:
            raise ValueError(f"keys: {name} must have shape {shape}, got {array.shape}")
        if name == "select":
            array = array.astype(bool)
        elif len(shape) == 2:
            array = array.astype(float)
        elif not np.issubdtype(array.dtype, np.integer):
            raise ValueError(f"keys: {name} must hold integers, got dtype {array.dtype}")
        arrays[name] = array
    for name in ("co", "handle_left", "handle_right"):
        bad = ~np.isfinite(arrays[name]).all(axis=1)
        if bad.any():
            index = int(np.flatnonzero(bad)[0])
            found = tuple(arrays[name][index].tolist())
            raise ValueError(f"keys: {name} must be finite; key {index} has {found}")
    _increasing(co[:, 0], "keys")
    return Keys(**arrays)


# --- slopes -----------------------------------------------------------------------------------


def _segments(times: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Segment durations h_k = t_{k+1} − t_k and chord slopes Δ_k = (v_{k+1} − v_k)/h_k."""
    durations = np.diff(times, axis=-1)
    return durations, np.diff(values, axis=-1) / durations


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


def _linear_slopes(times: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(incoming, outgoing): the chord from the previous key, the chord to the next; the end keys
    take their one chord on both sides."""
    _, chords = _segments(times, values)
    incoming = np.concatenate([chords[..., :1], chords], axis=-1)
    outgoing = np.concatenate([chords, chords[..., -1:]], axis=-1)
    return incoming, outgoing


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


def _hermite_handles(
    times: np.ndarray,
    values: np.ndarray,
    slopes_in: np.ndarray,
    slopes_out: np.ndarray,
    weight_in: float | np.ndarray,
    weight_out: float | np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    durations = np.diff(times, axis=-1)
    # The first key's left handle and the last key's right handle use their one segment's h.
    left_length = weight_in * np.concatenate([durations[..., :1], durations], axis=-1)
    right_length = weight_out * np.concatenate([durations, durations[..., -1:]], axis=-1)
    handle_left = np.stack([times - left_length, values - slopes_in * left_length], axis=-1)
    handle_right = np.stack([times + right_length, values + slopes_out * right_length], axis=-1)
    return handle_left, handle_right


def hermite_handles(
    times: np.ndarray,
    values: np.ndarray,
    slopes_in: np.ndarray,
    slopes_out: np.ndarray,
    weight_in: float = 1 / 3,
    weight_out: float = 1 / 3,
) -> tuple[np.ndarray, np.ndarray]:
    """The Bézier handles (handle_left, handle_right), each (..., n, 2), for slopes per key side:
    left of key k = (t_k − w_in·h_{k−1}, v_k − m_in_k·w_in·h_{k−1}), right of key k =
    (t_k + w_out·h_k, v_k + m_out_k·w_out·h_k), h_k = t_{k+1} − t_k (the first key's left and the
    last key's right handle use the adjacent segment's h). The weights are handle x-lengths as a
    fraction of the adjacent segment, in [0, 1]: 1/3 gives exactly the cubic Hermite segment. Two
    handles in one segment overlap in time when w_out + w_in > 1 (plan() shortens them then)."""
    frames, numbers = _curves(times, values)
    weights = (
        checks.in_range(weight_in, "weight_in", 0.0, 1.0),
        checks.in_range(weight_out, "weight_out", 0.0, 1.0),
    )
    incoming = _slope_array(slopes_in, frames.shape, "slopes_in")
    outgoing = _slope_array(slopes_out, frames.shape, "slopes_out")
    return _hermite_handles(frames, numbers, incoming, outgoing, *weights)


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


# --- reference evaluation ---------------------------------------------------------------------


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
    x0: np.ndarray, x1: np.ndarray, x2: np.ndarray, x3: np.ndarray, frames: np.ndarray
) -> np.ndarray:
    """u in [0, 1] with x(u) = frame, x the monotone cubic Bézier (x0, x1, x2, x3): Newton's
    method from the linear guess, safeguarded by bisection (a step that leaves the bracket
    [low, high] known to hold the root bisects it instead), until every step is below
    _PARAMETER_TOLERANCE. Quadratic convergence takes ~5 steps where bisection takes 42."""
    cubic = x3 - x0 + 3.0 * (x1 - x2)
    square = 3.0 * (x0 - 2.0 * x1 + x2)
    linear = 3.0 * (x1 - x0)
    span = x3 - x0
    u = np.clip((frames - x0) / np.where(span > 0, span, 1.0), 0.0, 1.0)
    low, high = np.zeros(frames.shape), np.ones(frames.shape)
    for _ in range(_SOLVE_STEPS):
        value = ((cubic * u + square) * u + linear) * u + (x0 - frames)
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


def _bezier_values(
    start: np.ndarray,
    leaving: np.ndarray,
    arriving: np.ndarray,
    stop: np.ndarray,
    frames: np.ndarray,
) -> np.ndarray:
    """Values of 2-D cubic Bézier segments (start, leaving, arriving, stop), each (m, 2), at frames
    (m,): solve x(u) = frame (x is monotone when handles don't overlap), then y(u)."""
    # Blender's BKE_fcurve_correct_bezpart: handles whose x-lengths add up to more than the segment
    # are scaled down together so x(u) stays monotone.
    span = stop[:, 0] - start[:, 0]
    out_length = np.abs(start[:, 0] - leaving[:, 0])
    in_length = np.abs(stop[:, 0] - arriving[:, 0])
    total = out_length + in_length
    factor = np.where(total > span, span / np.where(total > 0, total, 1.0), 1.0)[:, None]
    leaving = start + factor * (leaving - start)
    arriving = stop + factor * (arriving - stop)
    u = _solve_parameter(start[:, 0], leaving[:, 0], arriving[:, 0], stop[:, 0], frames)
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
    key_frames, numbers = keys.co[:, 0], keys.co[:, 1]
    flat = samples.ravel()
    segment = _segment_of(key_frames, flat)
    begin, end = numbers[segment], numbers[segment + 1]
    start = key_frames[segment]
    x = np.clip((flat - start) / (key_frames[segment + 1] - start), 0.0, 1.0)
    mode = keys.interpolation[segment]
    result = np.where(mode == INTERPOLATION_LINEAR, begin + (end - begin) * x, begin)
    sine = mode == INTERPOLATION_SINE
    change = end - begin
    result[sine] = _sine_values(begin[sine], change[sine], x[sine], keys.easing[segment[sine]])
    bezier = np.flatnonzero(mode == INTERPOLATION_BEZIER)
    k = segment[bezier]
    result[bezier] = _bezier_values(
        keys.co[k], keys.handle_right[k], keys.handle_left[k + 1], keys.co[k + 1], flat[bezier]
    )
    result = np.where(flat <= key_frames[0], numbers[0], result)
    result = np.where(flat >= key_frames[-1], numbers[-1], result)
    after = np.clip(np.searchsorted(key_frames, flat), 1, len(key_frames) - 1)
    closer_before = np.abs(flat - key_frames[after - 1]) <= np.abs(key_frames[after] - flat)
    nearest = np.where(closer_before, after - 1, after)
    result = np.where(np.abs(flat - key_frames[nearest]) < KEY_SNAP, numbers[nearest], result)
    return result.reshape(samples.shape)


# --- planning: helpers ------------------------------------------------------------------------


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(starts, lengths) of the maximal runs of consecutive True entries."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    return starts, np.flatnonzero(edges == -1) - starts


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


def _separate_handles(keys: Keys, left_written: np.ndarray, right_written: np.ndarray) -> int:
    """Shorten written handles (along their direction, so slopes are kept) wherever a segment's
    right handle would pass the next key's left handle in time: Blender does not correct that on
    update and the drawn curve would run backwards. Both written: scaled together to meet; one
    written: it ends where the other (untouchable) one does. Returns how many were shortened."""
    frames = keys.co[:, 0]
    right_x, left_x = keys.handle_right[:-1, 0], keys.handle_left[1:, 0]
    overlap = right_x > left_x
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


def _repeat(keys: Keys, counts: np.ndarray) -> Keys:
    """Each key repeated counts[k] times (room for keys to be inserted after it)."""
    return Keys(**{name: np.repeat(getattr(keys, name), counts, axis=0) for name in _KEY_FIELDS})


def _frames_text(frames: np.ndarray) -> str:
    shown = ", ".join(f"{frame:g}" for frame in frames[:8])
    return shown + (f" and {len(frames) - 8} more" if len(frames) > 8 else "")


def _shortened_note(count: int) -> list[str]:
    if not count:
        return []
    return [f"shortened {count} handles that would have overlapped a neighbour's in time"]


def _lone_keys_note(keys: Keys, starts: np.ndarray, lengths: np.ndarray, mode: str) -> list[str]:
    lone = starts[lengths == 1]
    if not len(lone):
        return []
    return [
        f"{mode} solves each run of consecutive selected keys as a curve; left unchanged the lone "
        f"selected keys at frames {_frames_text(keys.co[lone, 0])}"
    ]


# --- planning: the modes ----------------------------------------------------------------------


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


def _sides_result(keys: Keys, sides: _Sides, written: np.ndarray, notes: list[str]) -> Result:
    """A cubic mode's keys once its sides are known, however they were computed: the written keys
    take them, then handles that would overlap a neighbour's are shortened."""
    out = keys.copy()
    _write_sides(out, written, sides)
    shortened = _separate_handles(out, written, written)
    return Result(out, int(written.sum()), 0, notes + _shortened_note(shortened))


def _local_result(keys: Keys, sides: _Sides) -> Result:
    return _sides_result(keys, sides, keys.select, [])


def _natural_result(keys: Keys, sides: _Sides) -> Result:
    """NATURAL writes the runs of 2 or more selected keys; a lone selected key stays as it is."""
    starts, lengths = _runs(keys.select)
    solved = np.zeros(len(keys.co), dtype=bool)
    # The selected keys, in order, are the runs' keys, run after run.
    solved[keys.select] = np.repeat(lengths >= 2, lengths)
    return _sides_result(keys, sides, solved, _lone_keys_note(keys, starts, lengths, "NATURAL"))


def _plan_local(mode: str, keys: Keys, options: Options) -> Result:
    return _local_result(keys, _curve_sides(mode, keys.co[:, 0], keys.co[:, 1], options))


def _plan_natural(keys: Keys, options: Options) -> Result:
    times, values = keys.co[:, 0], keys.co[:, 1]
    starts, lengths = _runs(keys.select)
    slopes = np.zeros(len(times))
    # Runs of one length solve as one batch: a loop over distinct lengths, whose sum is at most n.
    for length in np.unique(lengths[lengths >= 2]):
        index = starts[lengths == length][:, None] + np.arange(length)
        slopes[index] = _natural(times[index], values[index], options.natural_end)
    # The handles use the real neighbouring segments, so they are made on the whole curve.
    return _natural_result(keys, _bezier_sides(times, values, slopes, slopes))


def _plan_bspline(keys: Keys, options: Options) -> Result:
    if options.bspline_knots == "UNIFORM":
        return _plan_uniform_bspline(keys)
    times, values = keys.co[:, 0], keys.co[:, 1]
    starts, lengths = _runs(keys.select)
    out = keys.copy()
    solved = np.zeros(len(times), dtype=bool)
    for length in np.unique(lengths[lengths >= 2]):
        index = starts[lengths == length][:, None] + np.arange(length)
        out.co[index], out.handle_left[index], out.handle_right[index] = _schoenberg(times[index], values[index])
        solved[index] = True
    # Every joint of a C2 spline has collinear handles, so ALIGNED, except where one handle is
    # far longer than the other: Blender re-aligns one ALIGNED handle to the other's direction
    # (the left to the right, or the right to a selected left), and float32 knows the short
    # one's direction only to its value's precision over its length.
    left_length = out.co[:, 0] - out.handle_left[:, 0]
    right_length = out.handle_right[:, 0] - out.co[:, 0]
    longer, shorter = np.maximum(left_length, right_length), np.minimum(left_length, right_length)
    aligned = solved & (longer <= _ALIGNED_LENGTH_RATIO * shorter)
    out.handle_left_type[solved] = out.handle_right_type[solved] = HANDLE_FREE
    out.handle_left_type[aligned] = out.handle_right_type[aligned] = HANDLE_ALIGNED
    out.interpolation[solved] = INTERPOLATION_BEZIER
    shortened = _separate_handles(out, solved, solved)
    notes = _lone_keys_note(keys, starts, lengths, "BSPLINE")
    moved = int(np.count_nonzero(out.co[solved, 1] != values[solved]))
    if moved:
        notes.append(f"the B-spline approximates: {moved} keys between the run ends moved in value onto it, "
                     "each on its own frame")
    return Result(out, int(solved.sum()), 0, notes + _shortened_note(shortened))


def _plan_uniform_bspline(keys: Keys) -> Result:
    times, values = keys.co[:, 0], keys.co[:, 1]
    starts, lengths = _runs(keys.select)
    # Two selected keys span a straight line: only their handles change, along it.
    pairs = np.zeros(len(times), dtype=bool)
    pairs[starts[lengths == 2]] = pairs[starts[lengths == 2] + 1] = True
    base = keys.copy()
    pair_slopes = np.zeros(len(times))
    pair_starts = starts[lengths == 2]
    pair_chords = _segments(times, values)[1][pair_starts]
    pair_slopes[pair_starts] = pair_slopes[pair_starts + 1] = pair_chords
    _write_slopes(base, pairs, pair_slopes, pair_slopes)
    long_starts, long_lengths = starts[lengths >= 3], lengths[lengths >= 3]
    counts = np.ones(len(times), dtype=int)
    counts[long_starts] += 1
    counts[long_starts + long_lengths - 1] += 1
    out = _repeat(base, counts)
    offsets = np.cumsum(counts) - counts
    joints = np.zeros(len(out.co), dtype=bool)
    for length in np.unique(long_lengths):
        group = long_starts[long_lengths == length]
        index = group[:, None] + np.arange(length)
        co, handle_left, handle_right = _bspline(times[index], values[index])
        target = offsets[group][:, None] + np.arange(length + 2)
        # An end facing an unselected key keeps its outward handle (_kept_outside).
        out.co[target] = co
        out.handle_left[target] = handle_left
        out.handle_right[target] = handle_right
        joints[target] = True
    # Every joint of a C2 B-spline has collinear handles: ALIGNED throughout.
    out.handle_left_type[joints] = out.handle_right_type[joints] = HANDLE_ALIGNED
    out.interpolation[joints] = INTERPOLATION_BEZIER
    out.select[joints] = True
    written = joints.copy()
    written[offsets[pairs]] = True
    shortened = _separate_handles(out, written, written)
    added = int(counts.sum() - len(times))
    notes = _lone_keys_note(keys, starts, lengths, "BSPLINE")
    if added:
        notes.append(
            f"added {added} keys, 2 at the ends of each run of 3 or more selected keys, for exact "
            "end interpolation (tripled end knots); the B-spline approximates, so keys between "
            "the run ends moved in frame and value onto its joints"
        )
    # The run ends stay put, so the neighbours' automatic handles come out as before.
    notes += _shortened_note(shortened)
    return Result(out, int(pairs.sum() + long_lengths.sum()), added, notes)


def _plan_linear(keys: Keys, options: Options) -> Result:
    out = keys.copy()
    mask = keys.select
    incoming, outgoing = _linear_slopes(keys.co[:, 0], keys.co[:, 1])
    _write_slopes(out, mask, incoming, outgoing)
    out.handle_left_type[mask] = out.handle_right_type[mask] = HANDLE_FREE
    out.interpolation[mask] = INTERPOLATION_LINEAR
    shortened = _separate_handles(out, mask, mask)
    return Result(out, int(mask.sum()), 0, _shortened_note(shortened))


def _plan_stepped(keys: Keys, options: Options) -> Result:
    mask = keys.select
    if options.step == "CURRENT":
        # Constant interpolation ignores handles, and the left handle still shapes the segment
        # before the key: nothing but the interpolation changes (as Blender's own Constant does).
        out = keys.copy()
        out.interpolation[mask] = INTERPOLATION_CONSTANT
        return Result(out, int(mask.sum()), 0, [])
    times, values = keys.co[:, 0], keys.co[:, 1]
    # The segments between two selected keys; one that reaches an unselected key stays as it is.
    held = np.flatnonzero(mask[:-1] & mask[1:])
    counts = np.ones(len(times), dtype=int)
    counts[held] = 2
    out = _repeat(keys, counts)
    offsets = np.cumsum(counts) - counts
    out.interpolation[offsets[mask]] = INTERPOLATION_CONSTANT
    gap = np.minimum(HOLD_OFFSET, np.diff(times)[held] / 2.0)
    if np.any(gap <= 2 * KEY_MERGE_DISTANCE):
        close = held[np.argmax(gap <= 2 * KEY_MERGE_DISTANCE)]
        raise ValueError(
            f"keys: stepped next needs keys more than {4 * KEY_MERGE_DISTANCE:g} frames apart for "
            f"its hold key; frames {times[close]:g} and {times[close + 1]:g} are closer"
        )
    key, hold = offsets[held], offsets[held] + 1
    hold_frame = times[held] + gap
    next_value = values[held + 1]
    # The key's right handle now lies in a segment only `gap` long: a flat third of it. Its left
    # handle stays but turns FREE, since an automatic one would be recomputed against the hold.
    out.handle_right[key] = np.stack([times[held] + gap / 3.0, values[held]], axis=-1)
    out.handle_left_type[key] = out.handle_right_type[key] = HANDLE_FREE
    out.co[hold] = np.stack([hold_frame, next_value], axis=-1)
    out.interpolation[hold] = INTERPOLATION_CONSTANT
    out.handle_left[hold] = np.stack([hold_frame - gap / 3.0, next_value], axis=-1)
    toward_next = hold_frame + (times[held + 1] - hold_frame) / 3.0
    out.handle_right[hold] = np.stack([toward_next, next_value], axis=-1)
    out.handle_left_type[hold] = out.handle_right_type[hold] = HANDLE_FREE
    out.select[hold] = True
    written_right = np.zeros(len(out.co), dtype=bool)
    written_right[key] = written_right[hold] = True
    written_left = np.zeros(len(out.co), dtype=bool)
    written_left[hold] = True
    shortened = _separate_handles(out, written_left, written_right)
    notes = []
    if len(held):
        notes.append(
            f"added {len(held)} hold keys, each {HOLD_OFFSET:g} frames after its key (half the "
            "segment if shorter) carrying the next key's value: Blender has no native 'stepped "
            "next', so the key's own value shows only on its frame and from the next whole frame "
            "on the curve shows the next key's value"
        )
    notes += _shortened_note(shortened)
    return Result(out, int(mask.sum()), len(held), notes)


def _plan_ease(keys: Keys, options: Options) -> Result:
    out = keys.copy()
    # The segments between two selected keys; one that reaches an unselected key stays as it is.
    eased = np.flatnonzero(keys.select[:-1] & keys.select[1:])
    if options.ease_shape == "SINE":
        # Blender evaluates Penner's sine itself: interpolation and easing say it all.
        easing = {"IN": EASING_EASE_IN, "OUT": EASING_EASE_OUT, "IN_OUT": EASING_EASE_IN_OUT}
        out.interpolation[eased] = INTERPOLATION_SINE
        out.easing[eased] = easing[options.ease]
        return Result(out, len(eased), 0, [])
    times, values = keys.co[:, 0], keys.co[:, 1]
    durations, chords = _segments(times, values)
    slow_start = options.ease in ("IN", "IN_OUT")
    slow_end = options.ease in ("OUT", "IN_OUT")
    count = len(times)
    # Per key side: the slope and handle length its segment asks for (NaN: not written).
    left_slope, right_slope = np.full(count, np.nan), np.full(count, np.nan)
    left_length, right_length = np.zeros(count), np.zeros(count)
    h = durations[eased]
    right_slope[eased] = 0.0 if slow_start else chords[eased]
    right_length[eased] = options.strength * h / 2.0 if slow_start else h / 3.0
    ends = eased + 1
    left_slope[ends] = 0.0 if slow_end else chords[eased]
    left_length[ends] = (options.strength / 2.0 if slow_end else 1 / 3) * h
    right_written, left_written = ~np.isnan(right_slope), ~np.isnan(left_slope)
    out.handle_right[right_written] = np.stack(
        [times + right_length, values + np.nan_to_num(right_slope) * right_length], axis=-1
    )[right_written]
    out.handle_left[left_written] = np.stack(
        [times - left_length, values - np.nan_to_num(left_slope) * left_length], axis=-1
    )[left_written]
    out.interpolation[eased] = INTERPOLATION_BEZIER
    touched = right_written | left_written
    # A side no eased segment reaches keeps its handle, frozen FREE so Blender leaves it there.
    both = right_written & left_written
    unified = _handle_types(np.nan_to_num(left_slope), np.nan_to_num(right_slope))
    types = np.where(both, unified, HANDLE_FREE)
    out.handle_left_type[touched] = out.handle_right_type[touched] = types[touched]
    shortened = _separate_handles(out, left_written, right_written)
    return Result(out, int(touched.sum()), 0, _shortened_note(shortened))


_PLANNERS: dict[str, Callable[[Keys, Options], Result]] = {
    "CATMULL_ROM": partial(_plan_local, "CATMULL_ROM"),
    "NATURAL": _plan_natural,
    "MONOTONE": partial(_plan_local, "MONOTONE"),
    "TCB": partial(_plan_local, "TCB"),
    "BSPLINE": _plan_bspline,
    "LINEAR": _plan_linear,
    "STEPPED": _plan_stepped,
    "EASE": _plan_ease,
    "TANGENT": partial(_plan_local, "TANGENT"),
}


def plan(mode: str, keys: Keys, options: Options | None = None) -> Result:
    """The new keys of one F-curve for an interpolation mode, computed in full before anything is
    written (the operator's "all or nothing"); the input keys are never modified.

    Modes: CATMULL_ROM (cardinal with options.tension), NATURAL (C2 spline, options.natural_end),
    MONOTONE (no overshoot), TCB (Kochanek–Bartels), BSPLINE (approximating, C2: by default knots
    at the key frames, so keys keep their frames and only values move; options.bspline_knots
    UNIFORM moves frames and adds 2 keys per run), LINEAR, STEPPED (options.step), EASE
    (options.ease, ease_shape, strength) and TANGENT (options.tangent_type, or CUSTOM tangents and
    weights). Only selected keys change: their handles, handle types and the interpolation/easing
    of the segment starting at them; unselected keys stay bit-identical. A segment changes only
    when both its keys are selected: one reaching an unselected key evaluates exactly as before
    (the boundary key keeps that side, FREE where its sides no longer share a slope), so a lone
    selected key keeps everything. Local modes use the real neighbouring keys, selected or not;
    NATURAL and BSPLINE solve each run of consecutive selected keys as its own curve. Cubic modes write
    interpolation BEZIER with FREE handles (ALIGNED where the key's two slopes agree), never
    handles Blender would recompute, and never handles overlapping in time. ValueError, naming the
    argument, for bad keys (fewer than 2, non-finite, frames not strictly increasing), an unknown
    mode, or PERIODIC runs whose end values differ."""
    options = _checked_options(mode, options)
    return _plan_checked(mode, _checked(keys), options)


def _checked_options(mode: str, options: Options | None) -> Options:
    """plan()'s checks before the keys': the mode, then the options (the defaults for None)."""
    checks.choice(mode, "mode", MODES)
    options = Options() if options is None else options
    if not isinstance(options, Options):
        raise ValueError(f"options must be an Options, got {type(options).__name__}")
    return options


def _plan_checked(mode: str, keys: Keys, options: Options) -> Result:
    """plan() of keys that _checked has validated."""
    if not keys.select.any():
        return Result(keys, 0, 0, ["no keys selected: nothing to change"])
    return _kept_outside(mode, keys, _PLANNERS[mode](keys, options))


#: The modes whose planners count every selected key as changed, lone ones too.
_COUNTS_EVERY_SELECTED_KEY = ("CATMULL_ROM", "MONOTONE", "TCB", "TANGENT", "LINEAR", "STEPPED")

#: Handle types Blender recomputes from the neighbouring keys.
_RECOMPUTED_HANDLES = (HANDLE_AUTO, HANDLE_VECTOR, HANDLE_AUTO_CLAMPED)


def _kept_outside(mode: str, keys: Keys, result: Result) -> Result:
    """The rule of every mode: a segment changes only when both its keys are selected. A
    selection's first key keeps its left handle when an unselected key comes before it, its last
    key its right handle, interpolation and easing when one comes after it, so the segments
    reaching unselected keys evaluate exactly as before; a boundary key whose two sides no longer
    share a slope turns FREE. A lone selected key between unselected ones keeps everything."""
    select = keys.select
    after = np.concatenate([~select[1:], [False]])
    before = np.concatenate([[False], ~select[:-1]])
    first, last = select & before, select & after
    if not (first.any() or last.any()):
        return result
    out = result.keys
    # Every mode keeps each selection's end keys on their frames; inserted keys lie elsewhere.
    where = np.searchsorted(out.co[:, 0], keys.co[:, 0])
    out.handle_left[where[first]] = keys.handle_left[first]
    out.handle_right[where[last]] = keys.handle_right[last]
    out.interpolation[where[last]] = keys.interpolation[last]
    out.easing[where[last]] = keys.easing[last]
    lone = first & last
    out.handle_left_type[where[lone]] = keys.handle_left_type[lone]
    out.handle_right_type[where[lone]] = keys.handle_right_type[lone]
    edge = (first | last) & ~lone
    target = where[edge]
    kept_type = np.where(first[edge], keys.handle_left_type[edge], keys.handle_right_type[edge])
    co, left, right = out.co[target], out.handle_left[target], out.handle_right[target]
    with np.errstate(divide="ignore", invalid="ignore"):
        slope_in = (co[:, 1] - left[:, 1]) / (co[:, 0] - left[:, 0])
        slope_out = (right[:, 1] - co[:, 1]) / (right[:, 0] - co[:, 0])
    shared = np.isfinite(slope_in) & np.isfinite(slope_out)
    types = np.where(shared, _handle_types(np.nan_to_num(slope_in), np.nan_to_num(slope_out)), HANDLE_FREE)
    # A kept automatic handle is frozen where it is: Blender would recompute it against the new side.
    types = np.where(np.isin(kept_type, _RECOMPUTED_HANDLES), HANDLE_FREE, types)
    out.handle_left_type[target] = out.handle_right_type[target] = types
    notes, changed = list(result.notes), result.changed_keys
    # NATURAL and BSPLINE solve runs of selected keys, and say so of lone keys themselves.
    if lone.any() and mode not in ("NATURAL", "BSPLINE"):
        notes.append(f"left unchanged the lone selected keys at frames {_frames_text(keys.co[lone, 0])}: both "
                     "their segments reach unselected keys (select both keys of a segment to change it)")
    if mode in _COUNTS_EVERY_SELECTED_KEY:
        changed -= int(lone.sum())
    return Result(out, changed, result.added_keys, notes)


#: The modes whose slopes come from each key's real neighbours, selected or not (_curve_sides).
_LOCAL_MODES = ("CATMULL_ROM", "MONOTONE", "TCB", "TANGENT")

#: Keys per stack, about. A local mode's stack is small enough to stay in cache while its curves'
#: keys are written from it (at 1000 keys a curve 16 times larger stacks ran 15% slower); NATURAL's
#: stacks are large, as its sweep makes numpy calls per key, and never below _NATURAL_STACK_CURVES
#: curves.
_LOCAL_STACK_KEYS = 1 << 13
_NATURAL_STACK_KEYS = 1 << 17

#: Local-mode curves with more keys are planned one by one: one curve's numpy calls are then long
#: enough that stacking saves less than its extra memory traffic costs (CATMULL_ROM against the
#: loop: 1.6x as fast at 50 keys a curve, 1.06x at 1000, 0.9x at 3000).
_LOCAL_STACK_LENGTH = 1024

#: NATURAL stacks of fewer curves are planned curve by curve: the stacked Thomas sweep makes numpy
#: calls per key, a few microseconds whatever the stack's size, where one curve's sweep in Python
#: floats takes half a microsecond a key (_solve_tridiagonal): stacks pay off from some 16 curves.
_NATURAL_STACK_CURVES = 16


def _stackable(mode: str, keys: Keys) -> bool:
    """Whether plan_many stacks these keys, taking their sides from _curve_sides on the whole
    curve: for NATURAL when every key is selected (one run), for a local mode when any is."""
    if mode == "NATURAL":
        return bool(keys.select.all())
    short = len(keys.co) <= _LOCAL_STACK_LENGTH
    return mode in _LOCAL_MODES and short and bool(keys.select.any())


def _plan_stacked(mode: str, checked: list[Keys], options: Options) -> list[Result]:
    """_plan_checked of every curve, with the sides of the stackable curves computed a stack of
    curves of one key count at a time."""
    stacks: dict[int, list[int]] = {}
    for index, keys in enumerate(checked):
        if _stackable(mode, keys):
            stacks.setdefault(len(keys.co), []).append(index)
    if mode == "NATURAL":
        finish, least, size = _natural_result, _NATURAL_STACK_CURVES, _NATURAL_STACK_KEYS
    else:
        finish, least, size = _local_result, 1, _LOCAL_STACK_KEYS
    results: dict[int, Result] = {}
    for count, members in stacks.items():
        if len(members) < least:
            continue
        rows = max(least, size // count)
        for chunk in np.array_split(np.array(members), max(1, len(members) // rows)):
            co = np.stack([checked[index].co for index in chunk])
            sides = _curve_sides(mode, co[..., 0], co[..., 1], options)
            for row, index in enumerate(chunk.tolist()):
                keys = checked[index]
                results[index] = _kept_outside(mode, keys, finish(keys, tuple(part[row] for part in sides)))
    return [
        results[index] if index in results else _plan_checked(mode, keys, options)
        for index, keys in enumerate(checked)
    ]


def plan_many(mode: str, keys_list: Sequence[Keys], options: Options | None = None) -> list[Result]:
    """[plan(mode, keys, options) for keys in keys_list], bit for bit, and failing as that loop
    does: the ValueError of the first bad curve in list order, whether its keys are bad or its
    planning fails (PERIODIC end values, STEPPED NEXT keys too close); an empty list is [] whatever
    the mode. The slopes and handles of many curves are computed at once, curves of one key count
    stacked, shape (curves, n): in the local modes (CATMULL_ROM, MONOTONE, TCB, TANGENT) every
    curve of up to 1024 keys with any selected, in NATURAL every fully selected curve (stacks of
    16 or more); the rest, and every curve of the other modes, are planned one by one. Each curve's
    keys are then written exactly as plan() writes them, by the same code."""
    curves = list(keys_list)
    if not curves:
        return []
    options = _checked_options(mode, options)
    checked: list[Keys] = []
    failure = None
    for keys in curves:
        try:
            checked.append(_checked(keys))
        except ValueError as error:
            failure = error
            break
    try:
        results = _plan_stacked(mode, checked, options)
    except ValueError:
        # A stack fails at its own first bad curve, which need not be the list's first: one by
        # one, the first bad curve fails first, as in the loop.
        results = [_plan_checked(mode, keys, options) for keys in checked]
    if failure is not None:
        # The loop plans the curves before a bad one first, so their own failures come first.
        raise failure
    return results
