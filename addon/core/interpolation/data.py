"""The data every mode shares: Blender's raw DNA enum integers, the modes and their option values,
`Keys`, `Options` and `Result`, the validation at the module's boundary, and the Hermite-to-Bézier
relation every cubic mode writes (`hermite_handles`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import checks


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


def curve_seams(offsets: np.ndarray, count: int) -> np.ndarray:
    """(count − 1,) bools for keys of many curves laid end to end (curve c at rows
    ``offsets[c]:offsets[c + 1]`` of ``count`` rows): True where two neighbouring rows belong to
    different curves, so the gap between them is no segment."""
    seams = np.zeros(max(count - 1, 0), dtype=bool)
    inner = np.asarray(offsets)[1:-1]
    seams[inner[(inner > 0) & (inner < count)] - 1] = True
    return seams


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




def _segments(times: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Segment durations h_k = t_{k+1} − t_k and chord slopes Δ_k = (v_{k+1} − v_k)/h_k."""
    durations = np.diff(times, axis=-1)
    return durations, np.diff(values, axis=-1) / durations


def _linear_slopes(times: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(incoming, outgoing): the chord from the previous key, the chord to the next; the end keys
    take their one chord on both sides."""
    _, chords = _segments(times, values)
    incoming = np.concatenate([chords[..., :1], chords], axis=-1)
    outgoing = np.concatenate([chords, chords[..., -1:]], axis=-1)
    return incoming, outgoing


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
