"""Rotation keys that take the short way: quaternion signs and Euler wraps (numpy, no bpy).

A rotation channel group is keyed key by key on shared frames: ``(n, 4)`` quaternions (w, x, y,
z) or ``(n, 3)`` Euler angles in radians.  Between two keys Blender interpolates each channel on
its own, so the same rotations written differently spin differently in between:

- q and -q are one rotation, but from q to a -q' the channels pass the long way round;
- an Euler angle of 350° then 10° sweeps back 340°, where 370° sweeps on 20°;
- (a, b, c) and (a + 180°, 180° - b, c + 180°) are one rotation for every Euler order (b is the
  middle axis), and the one nearer the previous key takes the short way.

Both fixes leave every key's rotation as it was: they only choose, for each key in turn, the way
of writing it nearest to the key before, as written after the fix.  Keys not in ``movable`` are
never rewritten, but still lead the keys after them.
"""

from __future__ import annotations

import math

import numpy as np

#: Blender's Euler orders.
EULER_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
_TAU = 2.0 * math.pi


def _values(values: object, width: int, name: str) -> np.ndarray:
    array = np.asarray(values, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] != width:
        raise ValueError(f"{name}: expected an (n, {width}) array, got shape {array.shape}")
    if not np.isfinite(array).all():
        raise ValueError(f"{name}: must be finite (key {int(np.flatnonzero(~np.isfinite(array).all(axis=1))[0])} is not)")
    return array


def _movable(movable: object, count: int) -> np.ndarray:
    if movable is None:
        return np.ones(count, dtype=bool)
    mask = np.asarray(movable, dtype=bool)
    if mask.shape != (count,):
        raise ValueError(f"movable: expected {count} flags, got shape {mask.shape}")
    return mask


def quaternion_flips(quaternions: object, movable: object = None) -> np.ndarray:
    """Which keys to negate (all four channels) so that each key's dot product with the key before,
    as it ends up, is not negative: a boolean mask.  A key left out of ``movable`` keeps its sign.
    ValueError naming ``quaternions`` for a wrong shape or non-finite values."""
    values = _values(quaternions, 4, "quaternions")
    allowed = _movable(movable, len(values))
    flips = np.zeros(len(values), dtype=bool)
    if len(values) < 2:
        return flips
    # Each key's dot with the one before, in the keys' own signs; the flips accumulate along the
    # curve, so the sequence is walked once (the keys of a curve are few next to its samples).
    dots = np.einsum("ij,ij->i", values[1:], values[:-1]).tolist()
    previous = False
    for key, dot in enumerate(dots, start=1):
        flip = (dot < 0) != previous
        flips[key] = flip and bool(allowed[key])
        previous = bool(flips[key])
    return flips


def flipped_euler(angles: np.ndarray) -> np.ndarray:
    """The other way of writing each rotation, for any Euler order: (a + π, π - b, c + π) in the
    order's first, middle and last angles."""
    other = np.array(angles, dtype=np.float64)
    other[..., 0] += math.pi
    other[..., 1] = math.pi - other[..., 1]
    other[..., 2] += math.pi
    return other


def _nearest_turn(angles: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """``angles`` moved by whole turns to within half a turn of ``reference``."""
    return angles - np.round((angles - reference) / _TAU) * _TAU


def euler_continuity(angles: object, order: str | None, movable: object = None) -> tuple[np.ndarray, np.ndarray]:
    """``(angles, flipped)``: the Euler keys rewritten to take the short way, and which keys took
    their other triple.  Each movable key becomes whichever of its two triples (``flipped_euler``),
    moved by whole turns on each axis, is nearest (Euclidean) to the key before as it ends up; a
    tie keeps the unflipped one.  ``angles`` is ``(n, 3)`` radians on the X, Y and Z channels;
    ``order`` names which is first, middle and last, or is None when the rotation is not an Euler
    one (then only whole turns are taken out, which is right for every order).  ValueError naming
    the argument otherwise."""
    values = _values(angles, 3, "angles")
    if order is not None and order not in EULER_ORDERS:
        raise ValueError(f"order: {order!r} is not one of {', '.join(EULER_ORDERS)}")
    allowed = _movable(movable, len(values))
    axes = ["XYZ".index(axis) for axis in (order or "XYZ")]
    ordered = values[:, axes]
    result = ordered.copy()
    flipped = np.zeros(len(values), dtype=bool)
    for key in range(1, len(values)):
        if not allowed[key]:
            continue
        before = result[key - 1]
        result[key] = _nearest_turn(ordered[key], before)
        if order is not None:
            other = _nearest_turn(flipped_euler(ordered[key]), before)
            if np.sum((other - before) ** 2) < np.sum((result[key] - before) ** 2):
                result[key], flipped[key] = other, True
    back = np.empty_like(result)
    back[:, axes] = result
    return back, flipped


def wrap_angles(angles: object, movable: object = None) -> np.ndarray:
    """One angle channel (radians) with whole turns taken out between keys: each movable key moved
    by whole turns to within half a turn of the key before, as it ends up."""
    values = _values(np.asarray(angles, dtype=np.float64).reshape(-1, 1), 1, "angles")[:, 0]
    allowed = _movable(movable, len(values))
    result = values.copy()
    for key in range(1, len(values)):
        if allowed[key]:
            result[key] = _nearest_turn(values[key], result[key - 1])
    return result


def check_keyed_together(channels: list[str], frames: list[np.ndarray], group: str) -> None:
    """ValueError naming the group, two of its ``channels`` and the frames where they differ unless
    every channel is keyed on the same frames."""
    first = np.asarray(frames[0])
    for name, other in zip(channels[1:], frames[1:]):
        other = np.asarray(other)
        if len(other) != len(first) or not np.array_equal(other, first):
            only = sorted(set(first.tolist()) ^ set(other.tolist()))
            shown = ", ".join(f"{frame:g}" for frame in only[:6]) + (", ..." if len(only) > 6 else "")
            raise ValueError(f"{group}: channels {channels[0]} and {name} are keyed on different frames "
                             f"({len(first)} and {len(other)} keys; frames only one has: {shown})")
