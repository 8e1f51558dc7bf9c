"""The planners: each mode's new keys for one curve (`plan`), the rule that a segment changes only
when both its keys are selected (`_kept_outside`), and `plan_many`, which stacks curves of one key
count so their sides are computed at once."""

from __future__ import annotations

from functools import partial
from typing import Callable, Sequence

import numpy as np

from .. import checks
from .data import (
    EASING_EASE_IN, EASING_EASE_IN_OUT, EASING_EASE_OUT, HANDLE_ALIGNED, HANDLE_AUTO,
    HANDLE_AUTO_CLAMPED, HANDLE_FREE, HANDLE_VECTOR, HOLD_OFFSET, INTERPOLATION_BEZIER,
    INTERPOLATION_CONSTANT, INTERPOLATION_LINEAR, INTERPOLATION_SINE, KEY_MERGE_DISTANCE, Keys,
    MODES, Options, Result, _KEY_FIELDS, _checked, _linear_slopes, _segments,
)
from .slopes import _natural
from .sides import (
    _Sides, _bezier_sides, _bspline, _curve_sides, _handle_types, _schoenberg, _separate_handles,
    _write_sides, _write_slopes,
)


#: A B-spline joint with one handle longer than this many times the other is written FREE, not
#: ALIGNED (see _plan_bspline): the float32 error it then escapes grows with the ratio.
_ALIGNED_LENGTH_RATIO = 16.0


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(starts, lengths) of the maximal runs of consecutive True entries."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    return starts, np.flatnonzero(edges == -1) - starts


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
