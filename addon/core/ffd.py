"""Lattice free-form deformation (Sederberg–Parry FFD), the lecture notes' steps ① to ⑤.

① A lattice is a box P0 + s·S + t·T + u·U, (s, t, u) in [0, 1]³, with (l+1)(m+1)(n+1) control
points. ② Each point P gets local coordinates (s, t, u) from the inverse frame, the solution of
[S T U]·(s, t, u) = P − P0: exact for sheared and mirrored boxes, where the notes' dot products
(P − P0)·S/|S|² are right only for orthogonal axes. ③ The rest cage is P_ijk = P0 + i/l·S +
j/m·T + k/n·U. ⑤ A point moves to P + Σ_ijk B_i(s)·B_j(t)·B_k(u)·(P_ijk − rest_ijk): the notes'
Σ B·P_ijk rewritten as a displacement, equal to it wherever the bases have partition of unity
(Σ_i B_i = 1) and linear precision (Σ_i B_i(s)·i/l = s), which every basis here has. An untouched
cage is then exactly the identity, bit for bit, and a point far from the origin keeps its own
precision instead of being rebuilt from large control points.

Bases, per axis (`basis_functions`): BERNSTEIN, the notes' Bézier basis of the axis' degree, by
de Casteljau's triangle as basis.bernstein_functions does (never the power basis); LINEAR, hat
functions over evenly spaced points (segments [t 1]·basis.M_LINEAR); BSPLINE, uniform cubic
segments [t³ t² t 1]·basis.M_BSPLINE with end conditions that keep linear precision (see
`basis_functions`). A degree-0 axis has one layer of control points, at fraction 0 (the face
through P0), and the constant basis 1: every point takes the displacement of the layer point at
its other two coordinates, whatever its coordinate on that axis, so a flat box (a plane given a
thin `fit_lattice` thickness) deforms as a sheet extruded through its thickness.

Outside the box (`deform`'s ``outside``): CLAMP holds the boundary's deformation, EXTRAPOLATE
continues the Bernstein polynomials, UNTOUCHED leaves every outside point where it is, and FALLOFF
fades the deformation out over a distance, with a continuous first derivative everywhere.

Control points are an ((l+1)(m+1)(n+1), 3) array in the public vertex order
index = (i·(m+1) + j)·(n+1) + k. Results are float64 (Blender stores float32: cast on writing).

numpy only; never bpy or mathutils.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from numbers import Integral, Real

import numpy as np
import numpy.typing as npt

from . import arrays, basis, checks

Array = npt.NDArray[np.float64]

#: Highest degree per axis: 13 control points on an axis, 2,197 in all. The Geometry Nodes
#: modifier already costs 11.5× Blender's native Lattice at 10³ points (BLENDER-FACTS), and a
#: mistyped degree must not build a tree Blender cannot evaluate interactively.
MAX_DEGREE = 12

BASES = ("BERNSTEIN", "BSPLINE", "LINEAR")
OUTSIDE_POLICIES = ("CLAMP", "EXTRAPOLATE", "UNTOUCHED", "FALLOFF")

#: Axes are dependent when |S·(T×U)| <= this·|S||T||U|: the sine-like volume of the unit box, so
#: a thin box passes (its axes' lengths cancel) and only a flat or degenerate frame is refused.
_INDEPENDENCE = 1e-9

#: fit_lattice accepts orientation rows that are orthonormal to this tolerance.
_ORTHONORMAL = 1e-6

#: Points per deform step: the largest intermediate is CHUNK × (m+1)(n+1)·3 floats (16 MB at
#: degree 12), and 4,096 measured fastest at degrees 1 to 12 (it stays in cache).
_CHUNK = 4096

#: UNTOUCHED counts a point as inside up to this far past a face, in fractions of the box: a vertex
#: on the bounds a box was fitted to must not fall outside by round-off (the modifier's float32
#: coordinates err by ~1e-7 of the box there). It is then deformed at the clamped parameter.
ON_FACE = 1e-5

#: The cubic B-spline needs four control points; fewer fall back to Bernstein.
_BSPLINE_POINTS = 4

_M_LINEAR = np.array(basis.to_float(basis.M_LINEAR))
_M_BSPLINE = np.array(basis.to_float(basis.M_BSPLINE))


# --- boundary validation ----------------------------------------------------------------------


def _points(points: npt.ArrayLike) -> Array:
    return arrays.array(points, "points", (None, 3))


def _lattice(value: object) -> Lattice:
    if not isinstance(value, Lattice):
        raise ValueError(f"lattice must be an ffd.Lattice, got {type(value).__name__}")
    return value


def _integer(value: object, name: str, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, Integral) or not low <= value <= high:
        raise ValueError(f"{name} must be an integer in [{low}, {high}], got {value!r}")
    return int(value)


def _degrees(value: object) -> tuple[int, int, int]:
    items = tuple(value) if isinstance(value, Iterable) else ()
    if len(items) != 3:
        raise ValueError(f"degrees must be three integers (l, m, n), got {value!r}")
    l, m, n = (_integer(item, f"degrees[{axis}]", 0, MAX_DEGREE) for axis, item in enumerate(items))
    return l, m, n


def _real(value: object, name: str, low: float, inclusive: bool) -> float:
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite real number, got {value!r}")
    if value < low or (value == low and not inclusive):
        raise ValueError(f"{name} must be {'>=' if inclusive else '>'} {low}, got {value!r}")
    return float(value)


# --- the lattice ------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Lattice:
    """The FFD box P0 + s·S + t·T + u·U, (s, t, u) in [0, 1]³ (the notes' step ①): `origin` P0,
    `axes` the rows S, T, U (any linearly independent frame: rotated, sheared, mirrored), `degrees`
    (l, m, n), each an int in [0, MAX_DEGREE], and `basis` in BASES. Construction validates and
    stores origin and axes as read-only float64 arrays; lattices compare by identity. A degree-0
    axis has one layer of control points on the face through P0 and the constant basis 1: points
    move with the layer whatever their coordinate across it (a flat box deforms as a sheet). A
    degenerate frame (|S·(T×U)| tiny against |S||T||U|, e.g. a zero-thickness box) is refused
    naming `axes`: give flat selections a minimum thickness, as fit_lattice does."""

    origin: Array
    axes: Array
    degrees: tuple[int, int, int]
    basis: str = "BERNSTEIN"
    #: The inverse frame's rows (T×U, U×S, S×T)/det: s = (P − P0)·row 0, and so on.
    _dual: Array = field(init=False, repr=False)

    def __post_init__(self) -> None:
        origin = arrays.array(self.origin, "origin", (3,)).copy()
        axes = arrays.array(self.axes, "axes", (3, 3)).copy()
        s_axis, t_axis, u_axis = axes
        cofactors = np.array(
            [np.cross(t_axis, u_axis), np.cross(u_axis, s_axis), np.cross(s_axis, t_axis)]
        )
        determinant = float(s_axis @ cofactors[0])
        scale = float(np.prod(np.linalg.norm(axes, axis=1)))
        if not abs(determinant) > _INDEPENDENCE * scale:
            raise ValueError(
                f"axes must be linearly independent, got a flat or degenerate frame "
                f"{axes.tolist()} (S·(T×U) = {determinant:g}); give flat selections a thickness "
                "(fit_lattice does)"
            )
        dual = cofactors / determinant
        for array in (origin, axes, dual):
            array.flags.writeable = False
        object.__setattr__(self, "origin", origin)
        object.__setattr__(self, "axes", axes)
        object.__setattr__(self, "degrees", _degrees(self.degrees))
        object.__setattr__(self, "basis", checks.choice(self.basis, "basis", BASES))
        object.__setattr__(self, "_dual", dual)

    @property
    def shape(self) -> tuple[int, int, int]:
        """The control-point counts per axis, (l+1, m+1, n+1)."""
        l, m, n = self.degrees
        return l + 1, m + 1, n + 1

    def rest_points(self) -> Array:
        """The undeformed cage (the notes' step ③), ((l+1)(m+1)(n+1), 3): P_ijk = P0 + i/l·S +
        j/m·T + k/n·U in the public order index = (i·(m+1) + j)·(n+1) + k. A degree-0 axis has the
        single fraction 0, so its layer lies on the face through P0."""
        fractions = [np.arange(count) / max(count - 1, 1) for count in self.shape]
        grid = np.stack(np.meshgrid(*fractions, indexing="ij"), axis=-1).reshape(-1, 3)
        return self.origin + grid @ self.axes


def local_coordinates(lattice: Lattice, points: npt.ArrayLike) -> Array:
    """The (N, 3) local coordinates (s, t, u) of points (the notes' step ②, done right): the
    solution of [S T U]·(s, t, u) = P − P0, i.e. s = (P − P0)·(T×U)/det, t = (P − P0)·(U×S)/det,
    u = (P − P0)·(S×T)/det with det = S·(T×U). Exact for any independent frame, where the notes'
    (P − P0)·S/|S|² holds only for orthogonal axes. Points inside the box have (s, t, u) in
    [0, 1]³."""
    return _local(_lattice(lattice), _points(points))


def _local(lattice: Lattice, points: Array) -> Array:
    # Differences first: a point far from the origin keeps its precision relative to the box.
    return (points - lattice.origin) @ lattice._dual.T


def fit_lattice(
    points: npt.ArrayLike,
    degrees: tuple[int, int, int],
    basis: str = "BERNSTEIN",
    padding: float = 0.0,
    orientation: npt.ArrayLike | None = None,
    min_thickness: float = 1e-3,
) -> Lattice:
    """The lattice of the given degrees and basis around points' bounding box, measured along the
    world axes or along the rows of `orientation` (a (3, 3) matrix of orthonormal rows, e.g. an
    object's rotation; mirrored frames allowed). Along each row r: the box spans
    [min − padding·e, max + padding·e] of the coordinates p·r, e = max − min, and an extent below
    `min_thickness` (world units) is widened to it about its centre, so a flat or single-point
    selection gets a thin box instead of a singular frame. padding >= 0, min_thickness > 0."""
    positions = _points(points)
    if not len(positions):
        raise ValueError("points must not be empty: there is no box to fit")
    if orientation is None:
        frame = np.eye(3)
    else:
        frame = arrays.array(orientation, "orientation", (3, 3))
        if not np.allclose(frame @ frame.T, np.eye(3), rtol=0, atol=_ORTHONORMAL):
            raise ValueError(f"orientation rows must be orthonormal, got {frame.tolist()}")
    margin = _real(padding, "padding", 0.0, inclusive=True)
    thickness = _real(min_thickness, "min_thickness", 0.0, inclusive=False)
    coordinates = positions @ frame.T
    low, high = coordinates.min(axis=0), coordinates.max(axis=0)
    extent = (high - low) * (1 + 2 * margin)
    low = low - margin * (high - low)
    thin = extent < thickness
    low = np.where(thin, low + (extent - thickness) / 2, low)
    extent = np.maximum(extent, thickness)
    return Lattice(low @ frame, extent[:, None] * frame, degrees, basis)


def euler_matrix(rotation: npt.ArrayLike) -> Array:
    """The rotation matrix of Euler angles (x, y, z) in radians in Blender's 'XYZ' order: about X
    first, then Y, then Z, R = Rz·Ry·Rx acting on column vectors (mathutils'
    Euler(rotation, 'XYZ').to_matrix())."""
    x, y, z = arrays.array(rotation, "box_rotation", (3,))
    cx, sx, cy, sy, cz, sz = np.cos(x), np.sin(x), np.cos(y), np.sin(y), np.cos(z), np.sin(z)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def box_lattice(
    box_origin: npt.ArrayLike,
    box_size: npt.ArrayLike,
    box_rotation: npt.ArrayLike,
    degrees: tuple[int, int, int],
    basis: str = "BERNSTEIN",
) -> Lattice:
    """The lattice of a box given as PyGeM gives one: `box_origin` its lower corner P0,
    `box_size` its edge lengths (each > 0) along its own axes, and `box_rotation` Euler angles
    (x, y, z) in radians, Blender's 'XYZ' order (euler_matrix), turning the box about P0. The
    axes are the rotation's columns scaled by the sizes: S = size_x·R[:, 0], and so on."""
    origin = arrays.array(box_origin, "box_origin", (3,))
    size = arrays.array(box_size, "box_size", (3,))
    if not np.all(size > 0):
        raise ValueError(f"box_size must be > 0 on every axis, got {size.tolist()}")
    rotation = euler_matrix(box_rotation)
    return Lattice(origin, (rotation * size).T, degrees, basis)


def box_of(lattice: Lattice) -> tuple[Array, Array, Array] | None:
    """The (box_origin, box_size, box_rotation) that box_lattice turns back into `lattice`'s frame,
    or None when the frame is not a rotated box (sheared or mirrored axes have no such form).
    box_rotation is the 'XYZ' Euler of the axes' directions, y in [−π/2, π/2]."""
    axes = _lattice(lattice).axes
    size = np.linalg.norm(axes, axis=1)
    rotation = (axes / size[:, None]).T
    if not np.allclose(rotation.T @ rotation, np.eye(3), rtol=0, atol=_ORTHONORMAL):
        return None
    if np.linalg.det(rotation) < 0:
        return None
    # R = Rz·Ry·Rx: R[2, 0] = −sin y, R[2, 1] = cos y·sin x, R[1, 0] = cos y·sin z.
    y = math.asin(float(np.clip(-rotation[2, 0], -1.0, 1.0)))
    if abs(rotation[2, 0]) < 1 - 1e-12:
        x = math.atan2(rotation[2, 1], rotation[2, 2])
        z = math.atan2(rotation[1, 0], rotation[0, 0])
    else:  # gimbal lock: only x − z (or x + z) is determined; put it all in x
        x = math.atan2(-rotation[1, 2], rotation[1, 1])
        z = 0.0
    return lattice.origin.copy(), size, np.array([x, y, z])


# --- bases ------------------------------------------------------------------------------------


def basis_functions(basis: str, degree: int, s: npt.ArrayLike) -> Array:
    """The (N, degree+1) values B_0(s), ..., B_l(s) of one axis' basis (l = degree in
    [0, MAX_DEGREE]) at N parameters; every basis has Σ_i B_i = 1 and Σ_i B_i·i/l = s, and degree
    0 is the constant 1. BERNSTEIN: b_i(s) = C(l,i)(1−s)^(l−i)s^i by de Casteljau's triangle
    B_{i,r} = (1−s)·B_{i,r−1} + s·B_{i−1,r−1} (basis.bernstein_functions), the polynomials at any
    real s. LINEAR: hats max(0, 1 − |l·s − i|), segment weights [t 1]·M_LINEAR. BSPLINE: l uniform
    cubic segments [t³ t² t 1]·M_BSPLINE on P_{j−1}..P_{j+2} with phantom ends
    P_{−1} = 2P_0 − P_1, P_{l+1} = 2P_l − P_{l−1}, so corners interpolate, the curve is C2 with zero
    end curvature, and linear precision holds on the evenly spaced cage (the notes' tripled end
    points and clamped knots both lose it); below four points, where no cubic segment fits, it is
    Bernstein, the clamped spline of that lower degree. LINEAR and BSPLINE are defined on [0, 1]
    and clamp s there."""
    name = checks.choice(basis, "basis", BASES)
    l = _integer(degree, "degree", 0, MAX_DEGREE)
    return _weights(name, l, arrays.array(s, "s", (None,))).T


def _weights(basis_name: str, degree: int, s: Array) -> Array:
    """basis_functions transposed, (degree+1, N): points last, so deform's contractions run along
    long contiguous rows."""
    if basis_name != "BERNSTEIN":
        s = np.clip(s, 0.0, 1.0)
    if basis_name == "BERNSTEIN" or (basis_name == "BSPLINE" and degree + 1 < _BSPLINE_POINTS):
        return _bernstein(degree, s)
    if degree == 0:
        return np.ones((1, len(s)))
    if basis_name == "LINEAR":
        return _piecewise(_M_LINEAR, degree, s)
    # Extended points P_{-1}..P_{l+1}; fold the phantoms back onto the real end points.
    extended = _piecewise(_M_BSPLINE, degree, s)
    weights = extended[1:-1].copy()
    weights[0] += 2 * extended[0]
    weights[1] -= extended[0]
    weights[-1] += 2 * extended[-1]
    weights[-2] -= extended[-1]
    return weights


def _extend(weights: Array, beyond: Array) -> None:
    """Continue an axis' weights (degree+1, N), taken at the clamped parameter, linearly beyond the
    box: `beyond` is l·(s − clamp(s)), the distance past the end face in spans. Every basis here has
    the end derivative dB/d(l·s) = +1 on the end point and −1 on its neighbour (Bernstein,
    linear, and the B-spline through its phantom ends), so adding beyond·(±1) there is the
    first-order Taylor continuation: each axis' weights are C1 through the faces. Degree 0 has
    none."""
    if len(weights) < 2:
        return
    high, low = np.maximum(beyond, 0.0), np.minimum(beyond, 0.0)
    weights[-1] += high
    weights[-2] -= high
    weights[0] -= low
    weights[1] += low


def fade(x: npt.ArrayLike) -> Array:
    """FALLOFF's fade, (1 − x)²·(1 + 2x) on [0, 1] and 0 beyond: 1 at the box, 0 at the falloff
    distance, with zero slope at both ends (1 − smoothstep)."""
    x = np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0)
    rest = 1.0 - x
    return rest * rest * (1.0 + 2.0 * x)


def _bernstein(degree: int, s: Array) -> Array:
    # de Casteljau's triangle on all parameters at once, each level from the previous one; the
    # right-hand side is evaluated before assignment, so the update can stay in one buffer.
    values = np.empty((degree + 1, len(s)))
    values[0] = 1.0
    rest = 1.0 - s
    for level in range(1, degree + 1):
        values[level] = s * values[level - 1]
        values[1:level] = rest * values[1:level] + s * values[: level - 1]
        values[0] *= rest
    return values


def _piecewise(matrix: Array, segments: int, s: Array) -> Array:
    """Weights (segments + size − 1, N) on consecutive points for s in [0, 1]: segment
    j = ⌊segments·s⌋ (the last one closed) weights points j..j+size−1 by
    [t^(size−1) ... t 1]·matrix, t = segments·s − j."""
    x = segments * s
    segment = np.minimum(np.floor(x), segments - 1).astype(np.intp)
    t = x - segment
    size = len(matrix)
    powers = np.empty((size, len(s)))
    powers[-1] = 1.0
    for row in range(size - 2, -1, -1):
        powers[row] = powers[row + 1] * t
    weights = np.zeros((segments + size - 1, len(s)))
    columns = np.arange(len(s))
    weights[segment + np.arange(size)[:, None], columns] = matrix.T @ powers
    return weights


# --- deformation ------------------------------------------------------------------------------


def deform(
    lattice: Lattice,
    control_points: npt.ArrayLike,
    points: npt.ArrayLike,
    outside: str = "CLAMP",
    falloff: float = 0.0,
) -> Array:
    """The deformed (N, 3) positions P + Σ_ijk B_i(s)·B_j(t)·B_k(u)·(P_ijk − rest_ijk) (the notes'
    step ⑤ as a displacement), (s, t, u) = local_coordinates(lattice, points) and control_points
    P_ijk in the public order. Evaluated as three successive contractions, one axis at a time, in
    chunks of points. Points on the faces are inside and deform like any other. `outside`, for
    points beyond the closed box:

    - "CLAMP" evaluates at (s, t, u) clamped to [0, 1]³, so a point takes the displacement of the
      nearest box point in lattice coordinates (as Blender's Lattice holds its boundary value);
    - "EXTRAPOLATE" continues the Bernstein polynomials, and is CLAMP for the other bases;
    - "UNTOUCHED" leaves the point exactly where it is (as PyGeM does); a point within ON_FACE
      of a face counts as on it;
    - "FALLOFF" fades the deformation out over `falloff` (> 0, in the box's units): the weights
      continue linearly past the faces (`_extend`), and the displacement is scaled by
      fade(d / falloff), d = |(stu − clamp(stu))·[S T U]| (the distance to the box for a
      rectangular one). Both factors are C1, so the result has a continuous first derivative
      across the faces and at the falloff distance; beyond it points stay exactly put.

    falloff must be >= 0 (it is used by FALLOFF only). No points give an empty (0, 3) array; a
    result that overflows is refused."""
    policy = checks.choice(outside, "outside", OUTSIDE_POLICIES)
    distance = _real(falloff, "falloff", 0.0, inclusive=True)
    if policy == "FALLOFF" and distance == 0:
        raise ValueError("falloff must be > 0 for FALLOFF (UNTOUCHED leaves outside points alone)")
    displacement = _grid(_lattice(lattice), control_points)
    positions = _points(points)
    extrapolate = policy == "EXTRAPOLATE" and lattice.basis == "BERNSTEIN"
    l, m, n = lattice.degrees
    # Rows (j, k, xyz), columns i. einsum rather than matmul throughout: on a busy machine
    # OpenBLAS's threads made these small products up to 15× slower (numpy 2.x, degree 5), while
    # einsum costs a steady ~1.4× single-threaded BLAS.
    by_first_axis = np.ascontiguousarray(displacement.reshape(l + 1, -1).T)
    result = np.empty_like(positions)
    # Overflow (far extrapolation, huge cages) is not warned about but refused below, as a whole.
    with np.errstate(over="ignore", invalid="ignore"):
        for start in range(0, len(positions), _CHUNK):
            chunk = positions[start : start + _CHUNK]
            local = _local(lattice, chunk)
            parameters = local if extrapolate else np.clip(local, 0.0, 1.0)
            weights = [_weights(lattice.basis, d, parameters[:, a]) for a, d in enumerate((l, m, n))]
            if policy == "FALLOFF":
                for axis, (degree, axis_weights) in enumerate(zip((l, m, n), weights)):
                    _extend(axis_weights, degree * (local[:, axis] - parameters[:, axis]))
            s, t, u = weights
            moved = np.einsum("ri,ip->rp", by_first_axis, s).reshape(m + 1, (n + 1) * 3, -1)
            moved = np.einsum("jcp,jp->cp", moved, t).reshape(n + 1, 3, -1)
            offset = np.einsum("kcp,kp->pc", moved, u)
            if policy == "UNTOUCHED":
                offset[np.any(np.abs(local - parameters) > ON_FACE, axis=1)] = 0.0
            elif policy == "FALLOFF":
                away = np.linalg.norm((local - parameters) @ lattice.axes, axis=1)
                offset *= fade(away / distance)[:, None]
            np.add(chunk, offset, out=result[start : start + _CHUNK])
    if not np.all(np.isfinite(result)):
        raise ValueError(
            "points lie too far outside the lattice to EXTRAPOLATE, or control_points are too "
            "large: the deformed positions overflow"
        )
    return result


def _grid(lattice: Lattice, control_points: npt.ArrayLike) -> Array:
    """The displacements P_ijk − rest_ijk as an (l+1, m+1, n+1, 3) grid."""
    cage = arrays.array(control_points, "control_points", (math.prod(lattice.shape), 3))
    return (cage - lattice.rest_points()).reshape(*lattice.shape, 3)


def _along_axes(matrices: Sequence[Array], grid: Array) -> Array:
    """grid'[a, b, c] = Σ_ijk M0[a, i]·M1[b, j]·M2[c, k]·grid[i, j, k], one axis at a time."""
    for axis, matrix in enumerate(matrices):
        grid = np.moveaxis(np.tensordot(matrix, grid, axes=(1, axis)), 0, axis)
    return grid


def elevate(
    lattice: Lattice, control_points: npt.ArrayLike, axis: int, times: int = 1
) -> tuple[Lattice, Array]:
    """The same deformation on a BERNSTEIN lattice one degree higher on `axis` (0, 1, 2 for s, t,
    u), `times` times: per line of points along the axis, of degree n, exact degree elevation
    Q_i = i/(n+1)·P_{i−1} + (1 − i/(n+1))·P_i, i = 0..n+1, applied to the displacements (so an
    untouched cage stays exactly at rest). Returns (new lattice, new control points); the
    polynomial is unchanged, inside the box and beyond it. Other bases are refused naming
    `lattice`: their spaces do not nest, so use refit."""
    if _lattice(lattice).basis != "BERNSTEIN":
        raise ValueError(
            f"lattice must use the BERNSTEIN basis to elevate its degree, got {lattice.basis}; "
            "use refit for other bases"
        )
    along = _integer(axis, "axis", 0, 2)
    degree = lattice.degrees[along]
    count = _integer(times, "times", 0, MAX_DEGREE - degree)
    lines = np.moveaxis(_grid(lattice, control_points), along, 0)
    for n in range(degree, degree + count):
        ratio = (np.arange(n + 2) / (n + 1)).reshape(-1, 1, 1, 1)
        elevated = np.zeros((n + 2,) + lines.shape[1:])
        elevated[:-1] += (1 - ratio[:-1]) * lines
        elevated[1:] += ratio[1:] * lines
        lines = elevated
    degrees = list(lattice.degrees)
    degrees[along] += count
    elevated_lattice = dataclasses.replace(lattice, degrees=tuple(degrees))
    displacement = np.moveaxis(lines, 0, along).reshape(-1, 3)
    return elevated_lattice, elevated_lattice.rest_points() + displacement


def refit(
    lattice: Lattice,
    control_points: npt.ArrayLike,
    degrees: tuple[int, int, int],
    basis: str | None = None,
) -> Array:
    """Control points for dataclasses.replace(lattice, degrees=degrees, basis=basis) (basis None:
    the lattice's own) that approximate the old deformation: the least-squares fit of the new
    displacement field to the old one sampled on a grid of 4·(max(old, new degree) + 1) evenly
    spaced parameters per axis, box corners and faces included. The tensor-product grid makes the
    fit separable, X = (A_s⁺ ⊗ A_t⁺ ⊗ A_u⁺)·Y with A⁺ each axis' pseudo-inverse. Approximate in
    general; exact when the new bases span the old deformation (e.g. a higher Bernstein degree)."""
    target = dataclasses.replace(
        _lattice(lattice), degrees=degrees, basis=lattice.basis if basis is None else basis
    )
    samples = [
        np.linspace(0.0, 1.0, 4 * (max(old, new) + 1))
        for old, new in zip(lattice.degrees, target.degrees)
    ]
    old = [_weights(lattice.basis, d, s).T for d, s in zip(lattice.degrees, samples)]
    new = [np.linalg.pinv(_weights(target.basis, d, s).T) for d, s in zip(target.degrees, samples)]
    fitted = _along_axes(new, _along_axes(old, _grid(lattice, control_points)))
    return target.rest_points() + fitted.reshape(-1, 3)
