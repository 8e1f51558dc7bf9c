"""Motion trails: the world positions an object or a pose bone takes over many frames, from its
chain's keys, by forward kinematics in one vectorised pass (numpy only, never bpy).

A chain is a list of `Link`s from the root to the tip. Each link is one transform in Blender's
order: a fixed matrix first (an object's parent inverse, a bone's rest offset from its parent),
then the link's own channels as Blender composes them,

    world = Π over links of  before · T(location + delta_location) · R_delta · R · S(scale ∘ delta_scale)

with every channel sampled at the trail's frames (F frames: each channel is (F, width)). That is
Blender's object transform (BKE_object_to_mat4, with the parent solved as parent · parentinv ·
local) and its pose-bone transform (BKE_pchan_to_mat4 under a parent's pose matrix times the
bone's rest offset, for bones that inherit rotation and scale fully and keep local location). A
connected bone's location is ignored, as Blender ignores it.

The link's channels come from F-curve keys through `sample_channels` (core.interpolation's
evaluation of every curve of the chain at every frame in one call) or from the property's value.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from . import arrays
from .interpolation import Keys, evaluate_alike

#: Blender's rotation modes: the six Euler orders, quaternion (W, X, Y, Z) and axis-angle
#: (angle, X, Y, Z).
EULER_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
ROTATION_MODES = EULER_ORDERS + ("QUATERNION", "AXIS_ANGLE")


#: A trail shows at most this many frames.
MAX_FRAMES = 10000


def clamped_range(current: int, before: int, after: int, limit: int = MAX_FRAMES) -> tuple[int, int, str]:
    """``(first, last, note)``: the frames from ``before`` frames before ``current`` to ``after``
    frames after it, at least 2 frames (an empty range gets the next frame) and at most ``limit``
    (the frames nearest the current one kept in proportion); the note says what was clamped."""
    for name, value in (("current", current), ("before", before), ("after", after), ("limit", limit)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise ValueError(f"{name} must be a whole number of frames, got {value!r}")
    if before < 0 or after < 0 or limit < 2:
        raise ValueError(f"before and after must be >= 0 and limit >= 2, got {before}, {after}, {limit}")
    if before + after == 0:
        return current, current + 1, "the range was empty: showing the next frame too"
    if before + after + 1 <= limit:
        return current - before, current + after, ""
    kept_before = min(before, max(0, round((limit - 1) * before / (before + after))))
    kept_after = min(after, limit - 1 - kept_before)
    return (current - kept_before, current + kept_after,
            f"{before + after + 1} frames asked for: showing {limit}, the most a trail shows")


def rotation_width(mode: str) -> int:
    """How many channels the rotation of ``mode`` has: 3 for Euler, 4 otherwise."""
    return 3 if mode in EULER_ORDERS else 4


def _axis_matrices(axis: int, angles: np.ndarray) -> np.ndarray:
    """Right-handed rotations about one coordinate axis, (..., 3, 3) for angles (...)."""
    cos, sin = np.cos(angles), np.sin(angles)
    out = np.zeros(angles.shape + (3, 3))
    first, second = [(1, 2), (2, 0), (0, 1)][axis]
    out[..., axis, axis] = 1.0
    out[..., first, first] = cos
    out[..., second, second] = cos
    out[..., second, first] = sin
    out[..., first, second] = -sin
    return out


def euler_matrices(angles: npt.ArrayLike, order: str) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of Euler angles (..., 3) in radians, angle i about axis i,
    in Blender's sense of ``order``: its first axis turns first (XYZ is Rz·Ry·Rx)."""
    if order not in EULER_ORDERS:
        raise ValueError(f"order must be one of {', '.join(EULER_ORDERS)}, got {order!r}")
    angles = np.asarray(angles, dtype=np.float64)
    result = None
    for letter in order:
        axis = "XYZ".index(letter)
        turn = _axis_matrices(axis, angles[..., axis])
        result = turn if result is None else turn @ result
    return result


def quaternion_matrices(quaternions: npt.ArrayLike) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of quaternions (..., 4) as (W, X, Y, Z), normalised first as
    Blender normalises them; a zero quaternion is the identity."""
    q = np.asarray(quaternions, dtype=np.float64)
    length = np.linalg.norm(q, axis=-1, keepdims=True)
    q = np.where(length > 0, q / np.where(length > 0, length, 1.0), [1.0, 0.0, 0.0, 0.0])
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=-2)


def axis_angle_matrices(axis_angles: npt.ArrayLike) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of axis-angles (..., 4) as (angle, X, Y, Z): Rodrigues'
    formula about the normalised axis; a zero axis is the identity, as in Blender."""
    values = np.asarray(axis_angles, dtype=np.float64)
    angle, axis = values[..., 0], values[..., 1:]
    length = np.linalg.norm(axis, axis=-1, keepdims=True)
    unit = axis / np.where(length > 0, length, 1.0)
    angle = np.where(length[..., 0] > 0, angle, 0.0)
    x, y, z = np.moveaxis(unit, -1, 0)
    zero = np.zeros_like(x)
    cross = np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1),
                      np.stack([-y, x, zero], -1)], axis=-2)
    cos, sin = np.cos(angle)[..., None, None], np.sin(angle)[..., None, None]
    return cos * np.eye(3) + sin * cross + (1 - cos) * unit[..., :, None] * unit[..., None, :]


def rotation_matrices(values: npt.ArrayLike, mode: str) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of rotation channels (..., rotation_width(mode)) in ``mode``."""
    if mode not in ROTATION_MODES:
        raise ValueError(f"mode must be one of {', '.join(ROTATION_MODES)}, got {mode!r}")
    if mode == "QUATERNION":
        return quaternion_matrices(values)
    if mode == "AXIS_ANGLE":
        return axis_angle_matrices(values)
    return euler_matrices(values, mode)


@dataclass
class Link:
    """One transform of a chain, its channels sampled at the trail's F frames.

    ``before`` (4, 4) is the fixed matrix applied first (parent inverse or bone rest offset);
    ``location``, ``scale`` and the deltas are (F, 3), ``rotation`` and ``delta_rotation``
    (F, rotation_width(mode)). ``use_location`` False ignores the location (a connected bone)."""

    before: np.ndarray
    location: np.ndarray
    rotation: np.ndarray
    mode: str
    scale: np.ndarray
    delta_location: np.ndarray | None = None
    delta_rotation: np.ndarray | None = None
    delta_scale: np.ndarray | None = None
    use_location: bool = True


def _checked_link(link: Link, frames: int | None, index: int) -> int:
    """The link's frame count, after checking its arrays; ValueError naming the field."""
    name = f"chain[{index}]"
    if link.mode not in ROTATION_MODES:
        raise ValueError(f"{name}.mode must be one of {', '.join(ROTATION_MODES)}, got {link.mode!r}")
    arrays.array(link.before, f"{name}.before", (4, 4))
    width = rotation_width(link.mode)
    for field, size in (("location", 3), ("rotation", width), ("scale", 3), ("delta_location", 3),
                        ("delta_rotation", width), ("delta_scale", 3)):
        value = getattr(link, field)
        if value is None:
            continue
        checked = arrays.array(value, f"{name}.{field}", (frames, size))
        frames = checked.shape[0]
    return frames


def local_matrices(link: Link) -> np.ndarray:
    """The link's own transform per frame, (F, 4, 4): T · R_delta · R · S, without ``before``."""
    frames = len(link.location)
    rotation = rotation_matrices(link.rotation, link.mode)
    if link.delta_rotation is not None:
        rotation = rotation_matrices(link.delta_rotation, link.mode) @ rotation
    scale = np.asarray(link.scale, dtype=np.float64)
    if link.delta_scale is not None:
        scale = scale * link.delta_scale
    out = np.zeros((frames, 4, 4))
    out[:, :3, :3] = rotation * scale[:, None, :]
    if link.use_location:
        out[:, :3, 3] = link.location
        if link.delta_location is not None:
            out[:, :3, 3] += link.delta_location
    out[:, 3, 3] = 1.0
    return out


def chain_matrices(chain: list[Link], start: npt.ArrayLike | None = None) -> np.ndarray:
    """World matrices (F, 4, 4) of the chain's tip at every frame: ``start`` (4, 4), the world
    matrix the root's ``before`` applies in (identity by default), then every link in turn."""
    if not chain:
        raise ValueError("chain must have at least one link")
    frames = None
    for index, link in enumerate(chain):
        frames = _checked_link(link, frames, index)
    world = np.eye(4) if start is None else arrays.array(start, "start", (4, 4))
    world = np.broadcast_to(world, (frames, 4, 4))
    for link in chain:
        world = world @ link.before @ local_matrices(link)
    return world


def _turned(values: np.ndarray, mode: str, vectors: np.ndarray) -> np.ndarray:
    """Vectors (F, 3) turned by rotation channels (F, width) in ``mode``: rotation_matrices(values)
    applied to each, worked out element by element."""
    x, y, z = vectors[:, 0], vectors[:, 1], vectors[:, 2]
    if mode in EULER_ORDERS:
        cosines, sines = np.cos(values).T, np.sin(values).T
        for letter in mode:
            cos, sin = cosines["XYZ".index(letter)], sines["XYZ".index(letter)]
            if letter == "X":
                y, z = cos * y - sin * z, sin * y + cos * z
            elif letter == "Y":
                z, x = cos * z - sin * x, sin * z + cos * x
            else:
                x, y = cos * x - sin * y, sin * x + cos * y
        return np.column_stack([x, y, z])
    if mode == "QUATERNION":
        length = np.linalg.norm(values, axis=1, keepdims=True)
        unit = np.where(length > 0, values / np.where(length > 0, length, 1.0), [1.0, 0.0, 0.0, 0.0])
        w, axis = unit[:, :1], unit[:, 1:]
        twice = 2.0 * np.cross(axis, vectors)
        return vectors + w * twice + np.cross(axis, twice)
    angle, axis = values[:, 0:1], values[:, 1:]
    length = np.linalg.norm(axis, axis=1, keepdims=True)
    unit = axis / np.where(length > 0, length, 1.0)
    angle = np.where(length > 0, angle, 0.0)
    cos, sin = np.cos(angle), np.sin(angle)
    return (vectors * cos + np.cross(unit, vectors) * sin
            + unit * np.sum(unit * vectors, axis=1, keepdims=True) * (1.0 - cos))


def positions(chain: list[Link], start: npt.ArrayLike | None = None) -> np.ndarray:
    """The tip's world position (F, 3) at every frame: the origin of chain_matrices, carried from
    the tip to the root one link at a time (a point through each transform, no matrix products)."""
    if not chain:
        raise ValueError("chain must have at least one link")
    frames = None
    for index, link in enumerate(chain):
        frames = _checked_link(link, frames, index)
    point = np.zeros((frames, 3))
    for link in reversed(chain):
        scale = np.asarray(link.scale, dtype=np.float64)
        if link.delta_scale is not None:
            scale = scale * link.delta_scale
        point = _turned(np.asarray(link.rotation, dtype=np.float64), link.mode, point * scale)
        if link.delta_rotation is not None:
            point = _turned(np.asarray(link.delta_rotation, dtype=np.float64), link.mode, point)
        if link.use_location:
            point = point + link.location
            if link.delta_location is not None:
                point = point + link.delta_location
        before = np.asarray(link.before, dtype=np.float64)
        point = point @ before[:3, :3].T + before[:3, 3]
    if start is not None:
        start = arrays.array(start, "start", (4, 4))
        point = point @ start[:3, :3].T + start[:3, 3]
    return point


def location_jacobian(chain: list[Link], frame: int, start: npt.ArrayLike | None = None) -> np.ndarray:
    """How the tip's world position moves with the tip's own location channels at the trail's
    frame index ``frame``: the 3 × 3 matrix J with Δposition = J · Δlocation (the position is
    affine in the location). ValueError when the tip ignores its location."""
    if not chain:
        raise ValueError("chain must have at least one link")
    tip = chain[-1]
    if not tip.use_location:
        raise ValueError("chain: the tip ignores its location (a connected bone)")
    frames = len(tip.location)
    if isinstance(frame, bool) or not isinstance(frame, (int, np.integer)) or not 0 <= frame < frames:
        raise ValueError(f"frame must be a frame index in [0, {frames}), got {frame!r}")
    prefix = np.eye(4) if start is None else arrays.array(start, "start", (4, 4))
    if len(chain) > 1:
        prefix = chain_matrices([_one_frame(link, frame) for link in chain[:-1]], prefix)[0]
    return (prefix @ tip.before)[:3, :3]


def _one_frame(link: Link, frame: int) -> Link:
    """The link with its channels at one frame only."""
    def pick(value: np.ndarray | None) -> np.ndarray | None:
        return None if value is None else np.asarray(value)[frame:frame + 1]
    return Link(before=link.before, location=pick(link.location), rotation=pick(link.rotation),
                mode=link.mode, scale=pick(link.scale), delta_location=pick(link.delta_location),
                delta_rotation=pick(link.delta_rotation), delta_scale=pick(link.delta_scale),
                use_location=link.use_location)


def sample_channels(keys: Keys, offsets: npt.ArrayLike, frames: npt.ArrayLike) -> np.ndarray:
    """Every curve's value at every frame, (curves, F): ``keys`` are the curves laid end to end
    (curve c at rows ``offsets[c]:offsets[c + 1]``, each with at least one key), evaluated as
    Blender evaluates them (core.interpolation.evaluate); a one-key curve is its key's value
    everywhere. Curves keyed alike (the channels of one property, usually) are evaluated together,
    their timing worked out once (evaluate_alike)."""
    offsets = np.asarray(offsets, dtype=np.int64)
    samples = arrays.array(frames, "frames", (None,))
    lengths = np.diff(offsets)
    if offsets.ndim != 1 or len(offsets) < 1 or offsets[0] != 0 or np.any(lengths < 1) \
            or offsets[-1] != len(keys.co):
        raise ValueError("offsets must start at 0, rise by at least 1 a curve and end at the key count")
    out = np.empty((len(lengths), len(samples)))
    lone = np.flatnonzero(lengths == 1)
    out[lone] = keys.co[offsets[lone], 1][:, None]
    timing = np.column_stack([keys.co[:, 0], keys.handle_left[:, 0], keys.handle_right[:, 0],
                              keys.interpolation, keys.easing])
    for length in np.unique(lengths[lengths > 1]).tolist():
        curves = np.flatnonzero(lengths == length)
        rows = timing[offsets[curves][:, None] + np.arange(length)]
        # Split into curves keyed alike: those with the first remaining curve's timing, and so on
        # (a few passes: a rig's channels are mostly keyed together).
        while len(curves):
            same = (rows == rows[0]).all(axis=(1, 2))
            members, curves, rows = curves[same], curves[~same], rows[~same]
            if len(members) == len(lengths):
                # Every curve keyed alike (the common case): no copy of the keys or the values.
                return evaluate_alike(keys, len(members), samples)
            chosen = (offsets[members][:, None] + np.arange(length)).ravel()
            alike = Keys(**{name: getattr(keys, name)[chosen] for name in _FIELDS})
            out[members] = evaluate_alike(alike, len(members), samples)
    return out


_FIELDS = ("co", "handle_left", "handle_right", "interpolation", "easing", "handle_left_type",
           "handle_right_type", "select")
