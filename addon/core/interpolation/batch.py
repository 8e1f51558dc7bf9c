"""Many whole curves at once: the keys of every curve laid end to end in one array.

When every key of a curve is selected, a cubic mode's new keys depend on nothing but the keys'
frames and values: every handle, both handle types and the interpolation are rewritten, the
easing and the selection are kept.  `plan_whole` plans any number of such curves from their
concatenated `co` and their offsets, reading nothing else, so the Blender layer need read nothing
else either.  It gives what `plan()` gives those curves, bit for bit: the same slope functions on
stacks of curves of one key count (as `plan_many`), the same handle shortening.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import planners
from .data import INTERPOLATION_BEZIER, Options, _curves, curve_seams
from .sides import _curve_sides, _separate_handles

#: The modes plan_whole plans: the cubic modes whose every key takes new sides.
WHOLE_MODES = planners._LOCAL_MODES + ("NATURAL",)


@dataclass
class WholeCurves:
    """Curves laid end to end: curve c is rows ``offsets[c]:offsets[c + 1]`` of every array."""

    co: np.ndarray
    """(N, 2) float: [frame, value] per key, as the curves hold them."""
    offsets: np.ndarray
    """(C + 1,) int: where each curve starts, then the total N."""
    handle_left: np.ndarray
    """(N, 2) float: the new left handles."""
    handle_right: np.ndarray
    """(N, 2) float: the new right handles."""
    handle_type: np.ndarray
    """(N,) int: the new type of both handles of each key (ALIGNED or FREE)."""
    interpolation: np.ndarray
    """(N,) int: the new interpolation of each key (BEZIER)."""
    shortened: int
    """How many handles were shortened so as not to overlap a neighbour's in time."""


def _checked_curves(co: np.ndarray, offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """float64 (N, 2) co, int offsets and the curves' seams (curve_seams), or ValueError naming the
    argument and the first bad curve (in the words plan() uses for it)."""
    co = np.asarray(co, dtype=float)
    offsets = np.asarray(offsets)
    if co.ndim != 2 or co.shape[1] != 2:
        raise ValueError(f"co must have shape (N, 2), got {co.shape}")
    if offsets.ndim != 1 or len(offsets) < 1 or not np.issubdtype(offsets.dtype, np.integer):
        raise ValueError("offsets must be a 1-D integer array: each curve's first row, then N")
    lengths = np.diff(offsets)
    if offsets[0] != 0 or offsets[-1] != len(co) or (lengths < 0).any():
        raise ValueError(f"offsets must rise from 0 to {len(co)}, the number of keys")
    frames = co[:, 0]
    bad = ~np.isfinite(co).all(axis=1)
    steps = np.diff(frames) > 0
    # A curve is bad with fewer than 2 keys, a non-finite key, or a step that does not rise; the
    # steps across the curves' seams are no steps.
    curve_of_key = np.repeat(np.arange(len(lengths)), lengths)
    seams = curve_seams(offsets, len(co))
    broken = lengths < 2
    broken[curve_of_key[bad]] = True
    broken[curve_of_key[:-1][~steps & ~seams]] = True
    if broken.any():
        curve = int(np.flatnonzero(broken)[0])
        rows = co[offsets[curve]:offsets[curve + 1]]
        try:
            _curves(rows[:, 0], rows[:, 1], "keys", "keys")
        except ValueError as error:
            raise ValueError(f"co: curve {curve}: {error}") from None
    return co, offsets, seams


def plan_whole(mode: str, co: np.ndarray, offsets: np.ndarray, options: Options | None = None) -> WholeCurves:
    """plan(mode, keys, options) for curves whose every key is selected, in WHOLE_MODES, from
    nothing but their keys' [frame, value] rows ``co`` (N, 2) laid end to end, curve c at rows
    ``offsets[c]:offsets[c + 1]``. The new handles, handle types and interpolation are bit for bit
    plan()'s; the easing and the selection plan() keeps. ValueError, naming the argument, for an
    unknown mode or bad options, bad offsets, or a curve plan() refuses (named by its index)."""
    options = planners._checked_options(mode, options)
    if mode not in WHOLE_MODES:
        raise ValueError(f"mode must be one of {', '.join(WHOLE_MODES)} for whole curves, got {mode!r}")
    co, offsets, seams = _checked_curves(co, offsets)
    count = len(co)
    handle_left = np.empty((count, 2))
    handle_right = np.empty((count, 2))
    handle_type = np.empty(count, dtype=np.int64)
    lengths = np.diff(offsets)
    for length in np.unique(lengths).tolist():
        members = np.flatnonzero(lengths == length)
        # As plan_many: NATURAL stacks only from _NATURAL_STACK_CURVES curves, a local mode only up
        # to _LOCAL_STACK_LENGTH keys a curve; the others go one curve at a time.
        if mode == "NATURAL":
            alone, size = len(members) < planners._NATURAL_STACK_CURVES, planners._NATURAL_STACK_KEYS
        else:
            alone, size = length > planners._LOCAL_STACK_LENGTH, planners._LOCAL_STACK_KEYS
        rows = 1 if alone else max(1, size // length)
        # Curves of one length side by side (a rig's channels often are) stack as views.
        side_by_side = members[-1] - members[0] == len(members) - 1
        for start in range(0, len(members), rows):
            chunk = members[start:start + rows]
            shape = (len(chunk), length)
            if side_by_side:
                rows_of = slice(offsets[chunk[0]], offsets[chunk[-1] + 1])
            else:
                rows_of = (offsets[chunk, None] + np.arange(length)).ravel()
            times, values = co[rows_of, 0].reshape(shape), co[rows_of, 1].reshape(shape)
            if alone:
                times, values = times[0], values[0]
            left, right, types = _curve_sides(mode, times, values, options)
            handle_left[rows_of] = left.reshape(-1, 2)
            handle_right[rows_of] = right.reshape(-1, 2)
            handle_type[rows_of] = types.ravel()
    curves = WholeCurves(
        co=co, offsets=offsets, handle_left=handle_left, handle_right=handle_right, handle_type=handle_type,
        interpolation=np.full(count, INTERPOLATION_BEZIER), shortened=0,
    )
    written = np.ones(count, dtype=bool)
    curves.shortened = _separate_handles(curves, written, written, seams)
    return curves
