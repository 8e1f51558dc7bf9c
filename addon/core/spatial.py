"""Catmull-Rom through keys in space: the path of a location group (its x, y and z channels keyed
on the same frames) as one 3D curve, written back as three exact Bézier channels (numpy, no bpy).

The knots are t_0 = 0 and t_{k+1} = t_k + |P_{k+1} - P_k|^α: α = 0 is the uniform path, ½ the
centripetal one (Yuksel, Schaefer and Keyser 2011: no cusp or self-intersection within a segment)
and 1 the chordal one.  Segment k is the Barry-Goldman curve on [t_k, t_{k+1}], which is the cubic
Hermite curve from P_k to P_{k+1} with the velocities (in t)

    m_k = (P_k - P_{k-1}) / (t_k - t_{k-1}) - (P_{k+1} - P_{k-1}) / (t_{k+1} - t_{k-1})
          + (P_{k+1} - P_k) / (t_{k+1} - t_k),

scaled by 1 - tension as the per-channel spline's are; the end keys take the per-channel ends in
t: REPEAT half the end chord's velocity, REFLECT all of it, ZERO none.  Taking frames as an affine
function of t on each segment keeps every channel an exact cubic in frame time:

- KEEP_FRAMES: the keys keep their frames, each segment maps its own [t_k, t_{k+1}] onto its
  frames, so the velocity in frames jumps at a key where dt/df does (the path is G1 there);
- ROVE: the keys between the ends move to f_0 + (f_last - f_0)·t_k/t_last, one dt/df for the
  whole path, so the motion is C1 in time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .interpolation.data import HANDLE_FREE, INTERPOLATION_BEZIER, Keys

#: The ``path`` values and their knot exponent α.
PATHS = {"UNIFORM": 0.0, "CENTRIPETAL": 0.5, "CHORDAL": 1.0}
TIMINGS = ("KEEP_FRAMES", "ROVE")
ENDS = ("REPEAT", "REFLECT", "ZERO")


class PathError(ValueError):
    """A ValueError about one path of several (plan_paths): ``path`` is its number, ``reason`` the
    message without it."""

    def __init__(self, reason: str, path: int, several: bool) -> None:
        super().__init__(reason + (f" (path {path})" if several else ""))
        self.reason, self.path = reason, path


@dataclass(frozen=True)
class LaidOutPaths:
    """Paths laid end to end: path g is rows ``offsets[g]:offsets[g + 1]`` of every array."""

    frames: np.ndarray
    """(N,) the keys' new frames (their old ones unless roving)."""
    left_frames: np.ndarray
    """(N,) the frame of each key's left handle (the same on the three channels)."""
    left_values: np.ndarray
    """(N, 3) the value of each key's left handle on the x, y and z channels."""
    right_frames: np.ndarray
    """(N,) as ``left_frames``, for the right handles."""
    right_values: np.ndarray
    """(N, 3) as ``left_values``, for the right handles."""
    moved: float
    """The most a key moved in frames."""


def plan_paths(frames: np.ndarray, points: np.ndarray, offsets: np.ndarray, path: str, timing: str,
               end: str = "REPEAT", tension: float = 0.0) -> LaidOutPaths:
    """Every path's new keys at once: ``points`` (N, 3) keyed at ``frames`` (N,), path g being rows
    ``offsets[g]:offsets[g + 1]`` (see plan_path, which is the one-path case).  ValueError naming
    the argument as plan_path does; about one path's keys, a PathError naming that path too."""
    frames = np.asarray(frames, dtype=np.float64)
    points = np.asarray(points, dtype=np.float64)
    offsets = np.asarray(offsets, dtype=np.int64)
    for name, value, known in (("path", path, PATHS), ("timing", timing, TIMINGS), ("end", end, ENDS)):
        if value not in known:
            raise ValueError(f"{name}: {value!r} is not one of {', '.join(known)}")
    if points.ndim != 2 or points.shape[1] != 3 or frames.shape != (len(points),):
        raise ValueError(f"points: expected (n, 3) positions at n frames, got {points.shape} and {frames.shape}")
    lengths = np.diff(offsets)
    if offsets[0] != 0 or offsets[-1] != len(frames) or (lengths < 2).any():
        raise ValueError("frames: every path needs at least 2 keys")

    def which(mask: np.ndarray, name: str, message: str) -> None:
        if mask.any():
            number = int(np.searchsorted(offsets, np.flatnonzero(mask)[0], side="right") - 1)
            raise PathError(f"{name}: {message}", number, len(lengths) > 1)

    which(~(np.isfinite(frames) & np.isfinite(points).all(axis=1)), "points", "frames and positions must be finite")
    # Segment i joins key i to key i + 1, except at the seams between paths.
    inside = np.ones(max(len(frames) - 1, 0), dtype=bool)
    inside[offsets[1:-1] - 1] = False
    which(inside & (np.diff(frames) <= 0), "frames", "must increase from key to key")
    differences = np.diff(points, axis=0)
    steps = np.sqrt(np.einsum("ij,ij->i", differences, differences))
    alpha = PATHS[path]
    coincident = inside & (steps == 0) if alpha > 0 else np.zeros_like(inside)
    if coincident.any():
        key = int(np.flatnonzero(coincident)[0])
        start = int(offsets[np.searchsorted(offsets, key, side="right") - 1])
        which(coincident, "points", f"keys {key - start} and {key - start + 1} are at the same position, so the "
              "path has no length between them to measure (use the uniform path, or the per-channel spline)")
    powered = {0.0: np.ones_like(steps), 0.5: np.sqrt(steps), 1.0: steps}[alpha]
    intervals = np.where(inside, powered, 0.0)
    firsts, lasts = offsets[:-1], offsets[1:] - 1
    t = np.concatenate([[0.0], np.cumsum(intervals)])
    t -= np.repeat(t[firsts], lengths)
    velocity = np.empty_like(points)
    with np.errstate(divide="ignore", invalid="ignore"):
        # Over a seam these are meaningless; the ends' own velocities replace them below.
        chords = differences / intervals[:, None]
        velocity[1:-1] = chords[:-1] - (points[2:] - points[:-2]) / (t[2:] - t[:-2])[:, None] + chords[1:]
    share = {"REPEAT": 0.5, "REFLECT": 1.0, "ZERO": 0.0}[end]
    velocity[firsts], velocity[lasts] = share * chords[firsts], share * chords[lasts - 1]
    velocity *= 1.0 - tension
    if timing == "ROVE":
        first, last = np.repeat(frames[firsts], lengths), np.repeat(frames[lasts], lengths)
        new_frames = first + (last - first) * t / np.repeat(t[lasts], lengths)
        new_frames[lasts] = frames[lasts]
        which(inside & (np.diff(new_frames) <= 0), "frames", "roving would put two keys on one frame")
    else:
        new_frames = frames
    # A handle a third of its segment away in frames is a third of the segment's knot interval
    # away along the velocity in t, whatever the segment's frames: dP/df · Δf/3 = dP/dt · Δt/3.
    third = np.diff(new_frames) / 3
    reach = (intervals / 3)[:, None]
    right_frames = np.empty(len(frames))
    left_frames = np.empty(len(frames))
    right_values = np.empty_like(points)
    left_values = np.empty_like(points)
    right_frames[:-1] = new_frames[:-1] + third
    right_values[:-1] = points[:-1] + velocity[:-1] * reach
    left_frames[1:] = new_frames[1:] - third
    left_values[1:] = points[1:] - velocity[1:] * reach
    # Each path's outer handles continue its end segments' tangents (over the seams, above).
    left_frames[firsts] = 2 * new_frames[firsts] - right_frames[firsts]
    left_values[firsts] = 2 * points[firsts] - right_values[firsts]
    right_frames[lasts] = 2 * new_frames[lasts] - left_frames[lasts]
    right_values[lasts] = 2 * points[lasts] - left_values[lasts]
    return LaidOutPaths(new_frames, left_frames, left_values, right_frames, right_values,
                        float(np.abs(new_frames - frames).max(initial=0.0)))


def plan_path(frames: np.ndarray, points: np.ndarray, path: str, timing: str, end: str = "REPEAT",
              tension: float = 0.0) -> tuple[list[Keys], float]:
    """The three channels' new keys for the 3D path through ``points`` (n, 3) keyed at ``frames``
    (n,), and how far the keys moved in frames (0 unless ``timing`` is ROVE).  ValueError naming
    the argument for fewer than 2 keys, frames not increasing, non-finite values, an unknown
    option, or coincident consecutive keys on a non-uniform path."""
    frames = np.asarray(frames, dtype=np.float64)
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3 or frames.shape != (len(points),):
        raise ValueError(f"points: expected (n, 3) positions at n frames, got {points.shape} and {frames.shape}")
    if len(frames) < 2:
        raise ValueError("frames: the path needs at least 2 keys")
    laid = plan_paths(frames, points, np.array([0, len(frames)]), path, timing, end, tension)
    count = len(frames)
    return [Keys(co=np.column_stack([laid.frames, points[:, axis]]),
                 handle_left=np.column_stack([laid.left_frames, laid.left_values[:, axis]]),
                 handle_right=np.column_stack([laid.right_frames, laid.right_values[:, axis]]),
                 interpolation=np.full(count, INTERPOLATION_BEZIER), easing=np.zeros(count, dtype=int),
                 handle_left_type=np.full(count, HANDLE_FREE), handle_right_type=np.full(count, HANDLE_FREE),
                 select=np.ones(count, dtype=bool)) for axis in range(3)], laid.moved
