"""Wire deformation (Singh & Fiume, "Wires: A Geometric Deformation Technique", SIGGRAPH 1998): the
float64 reference the "KeyRig Wire" modifier is checked against.

A wire is a polyline W (the driver the animator moves) with a rest copy R of the same points, a
radius r, a scale s and a rotation factor ρ. For a point p:

1. u = (k, λ) is the point of R closest to p: segment k, fraction λ in [0, 1] along it, and
   p_R = R_k + λ·(R_k' − R_k) (k' the segment's second point). Ties go to the lowest k. A clamped
   fraction takes the segment's end point itself (λ = 0: R_k, λ = 1: R_k'), so the two segments
   meeting at a point give it bit for bit and the tie is a true tie.
2. F = (1 − x²)² for x = |p − p_R| / r < 1, else 0: C1 at the radius. A weight per point
   (Blender's vertex group) multiplies F.
3. Scale about p_R: p₁ = p_R + (p − p_R)·(1 + (s − 1)·F).
4. Rotation about the line through p_R along a by ρ·F·θ, where θ and the unit axis a are the
   minimal rotation taking the segment's rest direction to its driver direction (a ∝ R′ × W′; no
   rotation when they are parallel).
5. Translation by F·(W(u) − R(u)), W(u) = W_k + λ·(W_k' − W_k): the same segment and fraction.

Each step is computed as a displacement, so an untouched wire (W = R, s = 1) and every point at or
beyond the radius move by exactly zero: the identity bit for bit.

Several wires blend their displacements Δᵢ as the paper does: Δ = Σ Δᵢ·|Δᵢ|^m / Σ |Δᵢ|^m with m the
locality (a wire that does not move a point has no say in it; Δ = 0 where no wire moves it). A
strength in [0, 1] scales the result.

A wire's segments are pairs of point indices (`segments`): consecutive points of each spline, and
the closing segment of a cyclic one. numpy only; never bpy or mathutils.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from . import arrays, checks

Array = npt.NDArray[np.float64]

#: Points handled per block in the closest-point search, which holds points × segments values.
_BLOCK = 4096


def segments(counts: Sequence[int], cyclic: Sequence[bool]) -> npt.NDArray[np.int64]:
    """The (segments, 2) point-index pairs of splines with `counts` points each, laid end to end
    in one point array: consecutive points, and last-to-first on a cyclic spline of 3 or more
    points."""
    if len(counts) != len(cyclic):
        raise ValueError(f"cyclic must have one entry per spline ({len(counts)}), got {len(cyclic)}")
    pairs = []
    first = 0
    for spline, (count, closed) in enumerate(zip(counts, cyclic)):
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 0:
            raise ValueError(f"counts[{spline}] must be an integer >= 0, got {count!r}")
        indices = np.arange(first, first + count)
        pairs.append(np.stack((indices[:-1], indices[1:]), axis=1))
        if closed and count >= 3:
            pairs.append(np.array([[first + count - 1, first]]))
        first += count
    return np.concatenate(pairs).astype(np.int64) if pairs else np.empty((0, 2), np.int64)


@dataclass(frozen=True)
class Wire:
    """One wire: rest and driver points (N, 3), its segments (M, 2) as `segments` makes them, and
    its settings."""

    rest: Array
    driver: Array
    segments: npt.NDArray[np.int64]
    radius: float
    scale: float = 1.0
    rotation: float = 1.0

    def __post_init__(self) -> None:
        rest = arrays.array(self.rest, "rest", (None, 3))
        driver = arrays.array(self.driver, "driver", (None, 3))
        if driver.shape != rest.shape:
            raise ValueError(f"driver must have the rest's {len(rest)} points, got {len(driver)}")
        pairs = np.asarray(self.segments)
        if pairs.ndim != 2 or pairs.shape[1:] != (2,) or not np.issubdtype(pairs.dtype, np.integer):
            raise ValueError(f"segments must be (M, 2) point indices, got shape {pairs.shape}")
        if len(pairs) == 0:
            raise ValueError("segments must not be empty: a wire needs at least 2 points")
        if pairs.min() < 0 or pairs.max() >= len(rest):
            raise ValueError(f"segments must index the {len(rest)} points, got {pairs.min()}..{pairs.max()}")
        object.__setattr__(self, "rest", rest)
        object.__setattr__(self, "driver", driver)
        object.__setattr__(self, "segments", pairs.astype(np.int64))
        object.__setattr__(self, "radius", checks.positive(self.radius, "radius"))
        object.__setattr__(self, "scale", checks.finite(self.scale, "scale"))
        object.__setattr__(self, "rotation", checks.finite(self.rotation, "rotation"))


def closest(points: npt.ArrayLike, rest: npt.ArrayLike,
            pairs: npt.NDArray[np.int64]) -> tuple[npt.NDArray[np.int64], Array, Array]:
    """(k, λ, p_R) per point: the segment of `rest` closest to it (ties: the lowest k), the fraction
    along it, and the closest point, an end point itself where λ is clamped to 0 or 1."""
    points = arrays.array(points, "points", (None, 3))
    rest = arrays.array(rest, "rest", (None, 3))
    starts, ends = rest[pairs[:, 0]], rest[pairs[:, 1]]
    along = ends - starts
    lengths = np.einsum("ij,ij->i", along, along)
    k = np.empty(len(points), np.int64)
    fraction = np.empty(len(points))
    nearest = np.empty((len(points), 3))
    for first in range(0, len(points), _BLOCK):
        block = points[first:first + _BLOCK]
        raw = np.einsum("pmi,mi->pm", block[:, None, :] - starts[None], along)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(lengths > 0, raw / np.where(lengths > 0, lengths, 1.0), 0.0)
        t = np.clip(t, 0.0, 1.0)
        on = _along(starts[None], ends[None], along[None], t[..., None])
        distance = np.einsum("pmi,pmi->pm", block[:, None, :] - on, block[:, None, :] - on)
        best = np.argmin(distance, axis=1)
        rows = np.arange(len(block))
        k[first:first + _BLOCK] = best
        fraction[first:first + _BLOCK] = t[rows, best]
        nearest[first:first + _BLOCK] = on[rows, best]
    return k, fraction, nearest


def _along(starts: Array, ends: Array, along: Array, t: Array) -> Array:
    """starts + t·along, with the end points themselves at t = 0 and t = 1."""
    return np.where(t >= 1.0, ends, np.where(t <= 0.0, starts, starts + t * along))


def falloff(x: npt.ArrayLike) -> Array:
    """(1 − x²)² for 0 <= x < 1, else 0."""
    x = np.asarray(x, dtype=np.float64)
    return np.where(x < 1.0, (1.0 - x * x) ** 2, 0.0)


def displacement(points: npt.ArrayLike, wire: Wire, weights: npt.ArrayLike | None = None) -> Array:
    """Δ = p₂ − p per point for one wire (steps 1 to 5), `weights` multiplying F."""
    if not isinstance(wire, Wire):
        raise ValueError(f"wire must be a wire.Wire, got {type(wire).__name__}")
    points = arrays.array(points, "points", (None, 3))
    weight = _weights(weights, len(points))
    k, fraction, p_rest = closest(points, wire.rest, wire.segments)
    first, second = wire.segments[k, 0], wire.segments[k, 1]
    rest_along = wire.rest[second] - wire.rest[first]
    driver_along = wire.driver[second] - wire.driver[first]
    p_driver = _along(wire.driver[first], wire.driver[second], driver_along, fraction[:, None])
    offset = points - p_rest
    f = falloff(np.sqrt(np.einsum("ij,ij->i", offset, offset)) / wire.radius) * weight
    scaled = offset * (1.0 + (wire.scale - 1.0) * f)[:, None]
    moved = offset * ((wire.scale - 1.0) * f)[:, None]
    moved += _rotated(scaled, _unit(rest_along), _unit(driver_along), wire.rotation * f)
    moved += f[:, None] * (p_driver - p_rest)
    # Nothing at all where F is 0: a point at infinity (x = ∞) moves by 0, not by ∞ · 0.
    return np.where((f > 0)[:, None], moved, 0.0)


def _unit(vectors: Array) -> Array:
    lengths = np.sqrt(np.einsum("ij,ij->i", vectors, vectors))
    return vectors / np.where(lengths > 0, lengths, 1.0)[:, None]


def _rotated(v: Array, rest: Array, driver: Array, share: Array) -> Array:
    """R(a, share·θ)·v − v, the minimal rotation taking unit `rest` to unit `driver` (angle θ about
    a ∝ rest × driver) scaled by `share`: (a×v)·sin φ + (a(a·v) − v)·(1 − cos φ)."""
    cross = np.cross(rest, driver)
    sine = np.sqrt(np.einsum("ij,ij->i", cross, cross))
    theta = np.arctan2(sine, np.einsum("ij,ij->i", rest, driver))
    axis = cross / np.where(sine > 0, sine, 1.0)[:, None]
    angle = share * np.where(sine > 0, theta, 0.0)
    along = np.einsum("ij,ij->i", axis, v)[:, None]
    return (np.cross(axis, v) * np.sin(angle)[:, None]
            + (axis * along - v) * (1.0 - np.cos(angle))[:, None])


def _weights(weights: npt.ArrayLike | None, count: int) -> Array:
    if weights is None:
        return np.ones(count)
    weight = arrays.array(weights, "weights", (count,))
    if weight.min(initial=0.0) < 0.0 or weight.max(initial=0.0) > 1.0:
        raise ValueError("weights must be in [0, 1]")
    return weight


def blend(displacements: Sequence[Array], locality: float = 1.0) -> Array:
    """Σ Δᵢ·|Δᵢ|^m / Σ |Δᵢ|^m over wires (m = `locality` >= 0), 0 where every Δᵢ is 0; a single
    wire's Δ as it is."""
    m = checks.in_range(locality, "locality", 0.0)
    if len(displacements) == 1:
        return np.asarray(displacements[0], dtype=np.float64)
    stack = np.stack([np.asarray(delta, dtype=np.float64) for delta in displacements])
    size = np.sqrt(np.einsum("wpi,wpi->wp", stack, stack))
    share = np.where(size > 0, size ** m, 0.0)
    total = share.sum(axis=0)
    blended = np.einsum("wp,wpi->pi", share, stack)
    return blended / np.where(total > 0, total, 1.0)[:, None]


def deform(points: npt.ArrayLike, wires: Sequence[Wire], locality: float = 1.0,
           weights: npt.ArrayLike | None = None, strength: float = 1.0) -> Array:
    """The points moved by every wire: p + strength·blend(Δᵢ)."""
    points = arrays.array(points, "points", (None, 3))
    if not wires:
        raise ValueError("wires must not be empty")
    share = checks.in_range(strength, "strength", 0.0, 1.0)
    moved = blend([displacement(points, wire, weights) for wire in wires], locality)
    return points + share * moved
