"""Specification of core.ffd: the lattice, local coordinates, the three bases, deform, degree
elevation, refitting and fitting a box.

Expected values come from first principles: the notes' formula ⑤ typed out with math.comb on exact
Fractions (every float input converts to a Fraction exactly, and local coordinates are solved
exactly by Cramer's rule), the notes' bilinear example, hat functions written as max(0, 1 − |x|),
the uniform B-spline segment of core.basis, and affine maps that any basis with partition of
unity and linear precision must reproduce.
"""

from __future__ import annotations

import itertools
import math
import random
from fractions import Fraction as F

import numpy as np
import pytest

from core import basis, ffd

BASES = ffd.BASES


def rotation(axis: tuple[float, float, float], angle: float) -> np.ndarray:
    """Rodrigues' rotation matrix about a unit axis."""
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * cross + (1 - math.cos(angle)) * cross @ cross


ROTATION = rotation((1.0, 2.0, -0.5), 0.7)

#: (origin, axes as rows S, T, U): axis-aligned, rotated with uneven scale, sheared, and a
#: mirrored (negative determinant) shear turned in space.
FRAMES = {
    "box": ((0.0, 0.0, 0.0), np.diag([2.0, 3.0, 0.5])),
    "rotated": ((-1.0, 2.0, 0.5), np.diag([1.5, 0.75, 2.5]) @ ROTATION),
    "sheared": ((0.25, -0.5, 1.0), np.array([[2.0, 0.0, 0.0], [1.5, 1.0, 0.0], [0.3, -0.7, 1.2]])),
    "mirrored": (
        (3.0, 1.0, -2.0),
        np.array([[1.0, 0.4, 0.0], [0.0, 1.3, -0.2], [-0.5, 0.0, -0.9]]) @ ROTATION,
    ),
}


def lattice(frame: str, degrees: tuple[int, int, int], basis_name="BERNSTEIN") -> ffd.Lattice:
    origin, axes = FRAMES[frame]
    return ffd.Lattice(origin, axes, degrees, basis_name)


def world(lattice_: ffd.Lattice, stu: np.ndarray) -> np.ndarray:
    """The points P0 + s·S + t·T + u·U."""
    return lattice_.origin + np.asarray(stu, dtype=float) @ lattice_.axes


def random_cage(lattice_: ffd.Lattice, seed: int, scale: float = 0.3) -> np.ndarray:
    rest = lattice_.rest_points()
    return rest + scale * np.random.default_rng(seed).standard_normal(rest.shape)


#: Local coordinates inside, on every face and corner, and outside the box.
INSIDE = np.random.default_rng(1).uniform(0.0, 1.0, (40, 3))
ON_FACES = np.array(list(itertools.product([0.0, 0.5, 1.0], repeat=3)))
OUTSIDE = np.array([[-0.5, 0.5, 0.5], [1.5, 0.2, 0.9], [0.3, -1.0, 2.0], [2.0, 2.0, -0.25]])
#: Every outside policy with the falloff it needs: (outside, falloff), deform's last arguments.
POLICIES = [("CLAMP", 0.0), ("EXTRAPOLATE", 0.0), ("UNTOUCHED", 0.0), ("FALLOFF", 0.75)]


# --- an exact reference: the notes' formula ⑤ ------------------------------------------------


def det3(a, b, c):
    """a·(b×c), exactly on Fractions."""
    return (
        a[0] * (b[1] * c[2] - b[2] * c[1])
        - a[1] * (b[0] * c[2] - b[2] * c[0])
        + a[2] * (b[0] * c[1] - b[1] * c[0])
    )


def formula_5(degrees, cage, s, t, u):
    """⑤ Σ C(l,i)C(m,j)C(n,k)(1−s)^(l−i)s^i(1−t)^(m−j)t^j(1−u)^(n−k)u^k·P_ijk, exactly."""
    l, m, n = degrees
    total = [F(0)] * 3
    for i, j, k in itertools.product(range(l + 1), range(m + 1), range(n + 1)):
        weight = (
            math.comb(l, i) * (1 - s) ** (l - i) * s**i
            * math.comb(m, j) * (1 - t) ** (m - j) * t**j
            * math.comb(n, k) * (1 - u) ** (n - k) * u**k
        )  # fmt: skip
        total = [x + weight * c for x, c in zip(total, cage[(i * (m + 1) + j) * (n + 1) + k])]
    return total


def bernstein_column(degree: int, value, beyond=F(0)):
    """One axis' Bernstein weights at `value`, exactly, continued past the box by `beyond` (l·(s −
    clamp(s))) with the end derivatives ±1 on the end point and its neighbour."""
    weights = [math.comb(degree, i) * (1 - value) ** (degree - i) * value**i for i in range(degree + 1)]
    if degree >= 1:
        high, low = max(beyond, F(0)), min(beyond, F(0))
        weights[-1] += high
        weights[-2] -= high
        weights[0] -= low
        weights[1] += low
    return weights


def tensor_sum(degrees, cage, columns):
    """Σ_ijk W_i·W_j·W_k·P_ijk for per-axis weight columns, exactly."""
    l, m, n = degrees
    total = [F(0)] * 3
    for i, j, k in itertools.product(range(l + 1), range(m + 1), range(n + 1)):
        weight = columns[0][i] * columns[1][j] * columns[2][k]
        total = [x + weight * c for x, c in zip(total, cage[(i * (m + 1) + j) * (n + 1) + k])]
    return total


def notes_deform(lattice_: ffd.Lattice, cage: np.ndarray, point, outside: str = "CLAMP", falloff: float = 0.0):
    """The deformed point, exactly: (s, t, u) by Cramer's rule (clamped to [0, 1] but under
    EXTRAPOLATE), then P + ⑤(cage) − ⑤(rest cage), the rest cage P0 + i/l·S + j/m·T + k/n·U
    (fraction 0 on a degree-0 axis). On degrees >= 1, ⑤(rest cage) is exactly P by linear
    precision, so inside the box this is the notes' ⑤ itself; outside under CLAMP it adds the
    nearest box point's move. UNTOUCHED returns an outside point as it is; FALLOFF continues
    the weights linearly past the faces and scales the move by (1 − x)²(1 + 2x), x = distance to
    the box / falloff (the only step in floats: the distance is a square root)."""
    origin = [F(x) for x in lattice_.origin]
    axes = [[F(x) for x in row] for row in lattice_.axes]
    position = [F(float(x)) for x in point]
    d = [p - o for p, o in zip(position, origin)]
    volume = det3(*axes)
    stu = [det3(d, axes[1], axes[2]), det3(axes[0], d, axes[2]), det3(axes[0], axes[1], d)]
    stu = [value / volume for value in stu]
    clamped = [min(max(value, F(0)), F(1)) for value in stu]
    if outside == "UNTOUCHED" and any(abs(a - b) > ffd.ON_FACE for a, b in zip(stu, clamped)):
        return np.array([float(p) for p in position])
    used = stu if outside == "EXTRAPOLATE" else clamped
    beyond = [degree * (a - b) if outside == "FALLOFF" else F(0)
              for degree, a, b in zip(lattice_.degrees, stu, clamped)]
    columns = [bernstein_column(degree, value, past)
               for degree, value, past in zip(lattice_.degrees, used, beyond)]
    fractions = [[F(i, max(degree, 1)) for i in range(degree + 1)] for degree in lattice_.degrees]
    rest = [
        [o + sum(f * axis[c] for f, axis in zip(grid, axes)) for c, o in enumerate(origin)]
        for grid in itertools.product(*fractions)
    ]
    exact_cage = [[F(float(x)) for x in row] for row in cage]
    moved = tensor_sum(lattice_.degrees, exact_cage, columns)
    still = tensor_sum(lattice_.degrees, rest, columns)
    factor = 1.0
    if outside == "FALLOFF":
        gap = [sum((a - b) * axis[c] for a, b, axis in zip(stu, clamped, axes)) for c in range(3)]
        x = min(math.sqrt(float(sum(g * g for g in gap))) / falloff, 1.0)
        factor = (1 - x) ** 2 * (1 + 2 * x)
    return np.array([float(p) + factor * float(a - b) for p, a, b in zip(position, moved, still)])


# --- the lattice ------------------------------------------------------------------------------


def test_rest_points_are_the_notes_grid_in_the_public_vertex_order():
    box = lattice("sheared", (2, 3, 1))
    rest = box.rest_points()
    assert rest.shape == (3 * 4 * 2, 3)
    s_axis, t_axis, u_axis = box.axes
    for i, j, k in itertools.product(range(3), range(4), range(2)):
        # math to illustrate: index = (i·(m+1) + j)·(n+1) + k, P_ijk = P0 + i/l·S + j/m·T + k/n·U
        expected = box.origin + i / 2 * s_axis + j / 3 * t_axis + k / 1 * u_axis
        np.testing.assert_allclose(rest[(i * 4 + j) * 2 + k], expected, rtol=0, atol=1e-15)


def test_a_degree_zero_axis_has_one_layer_on_the_face_through_the_origin():
    box = lattice("sheared", (0, 2, 0))
    expected = [box.origin + j / 2 * box.axes[1] for j in range(3)]
    np.testing.assert_allclose(box.rest_points(), expected, rtol=0, atol=1e-15)
    assert box.shape == (1, 3, 1)


def test_lattice_stores_validated_read_only_arrays():
    box = ffd.Lattice([1, 2, 3], [[1, 0, 0], [0, 1, 0], [0, 0, 1]], [2, 1, 0], "LINEAR")
    assert box.origin.dtype == np.float64 and box.degrees == (2, 1, 0)
    with pytest.raises(ValueError, match="read-only"):
        box.axes[0, 0] = 5.0


@pytest.mark.parametrize("frame", ["sheared", "mirrored"])
def test_local_coordinates_invert_a_non_orthogonal_frame(frame):
    box = lattice(frame, (1, 1, 1))
    stu = np.concatenate([INSIDE, ON_FACES, OUTSIDE])
    np.testing.assert_allclose(ffd.local_coordinates(box, world(box, stu)), stu, rtol=0, atol=1e-13)
    # The notes' dot products (P − P0)·S/|S|² are wrong here: the test would catch them.
    d = world(box, stu) - box.origin
    dot_products = d @ box.axes.T / np.sum(box.axes**2, axis=1)
    assert np.max(np.abs(dot_products - stu)) > 0.1


def test_local_coordinates_keep_their_precision_far_from_the_world_origin():
    box = ffd.Lattice((1e6, -2e6, 3e6), FRAMES["sheared"][1], (1, 1, 1))
    stu = np.concatenate([INSIDE, ON_FACES])
    # Point coordinates near 1e6 carry ~1e-10 of rounding; s, t, u are within that over |S|.
    np.testing.assert_allclose(ffd.local_coordinates(box, world(box, stu)), stu, rtol=0, atol=1e-9)


# --- the bases --------------------------------------------------------------------------------

PARAMETERS = np.concatenate([[0.0, 1e-12, 0.5, 1 - 1e-12, 1.0], np.linspace(0.0, 1.0, 997)])


@pytest.mark.parametrize("basis_name", BASES)
@pytest.mark.parametrize("degree", range(ffd.MAX_DEGREE + 1))
def test_every_basis_has_partition_of_unity_and_linear_precision(basis_name, degree):
    weights = ffd.basis_functions(basis_name, degree, PARAMETERS)
    assert weights.shape == (len(PARAMETERS), degree + 1)
    np.testing.assert_allclose(weights.sum(axis=1), 1.0, rtol=0, atol=1e-14)
    if degree:
        # math to illustrate: Σ_i B_i(s)·i/l = s, so the rest cage maps every point to itself
        linear = weights @ (np.arange(degree + 1) / degree)
        np.testing.assert_allclose(linear, PARAMETERS, rtol=0, atol=1e-14)
    else:
        np.testing.assert_array_equal(weights, 1.0)


@pytest.mark.parametrize("degree", range(ffd.MAX_DEGREE + 1))
def test_bernstein_is_the_binomial_formula_exactly_inside_and_beyond_the_box(degree):
    parameters = [F(-1, 2), F(0), F(1, 7), F(1, 2), F(6, 7), F(1), F(3, 2)]
    weights = ffd.basis_functions("BERNSTEIN", degree, [float(s) for s in parameters])
    for row, s in zip(weights, parameters):
        s = F(float(s))
        exact = [math.comb(degree, i) * (1 - s) ** (degree - i) * s**i for i in range(degree + 1)]
        scale = max(1.0, max(abs(float(x)) for x in exact))
        np.testing.assert_allclose(row, [float(x) for x in exact], rtol=0, atol=1e-15 * scale)
        if 0 <= s <= 1:
            reference = basis.bernstein_functions(degree, float(s))
            np.testing.assert_allclose(row, reference, rtol=0, atol=1e-15)


@pytest.mark.parametrize("degree", range(1, 8))
def test_linear_is_hat_functions_over_evenly_spaced_points(degree):
    weights = ffd.basis_functions("LINEAR", degree, PARAMETERS)
    hats = np.maximum(0.0, 1.0 - np.abs(degree * PARAMETERS[:, None] - np.arange(degree + 1)))
    np.testing.assert_allclose(weights, hats, rtol=0, atol=1e-15)


@pytest.mark.parametrize("degree", range(3, 9))
def test_bspline_inner_segments_are_the_uniform_cubic_of_the_notes(degree):
    segment_basis = basis.bspline()
    for segment in range(1, degree - 1):  # segments whose four points are all real ones
        for t in (F(0), F(1, 4), F(1, 2), F(5, 6)):
            s = (segment + t) / degree
            weights = ffd.basis_functions("BSPLINE", degree, [float(s)])[0]
            expected = np.zeros(degree + 1)
            expected[segment - 1 : segment + 3] = [float(w) for w in segment_basis.functions(t)]
            np.testing.assert_allclose(weights, expected, rtol=0, atol=1e-15)


@pytest.mark.parametrize("degree", range(3, 9))
def test_bspline_interpolates_the_corners_and_is_c2_with_zero_end_curvature(degree):
    ends = ffd.basis_functions("BSPLINE", degree, [0.0, 1.0])
    np.testing.assert_allclose(ends[:, [0, -1]], np.eye(2), rtol=0, atol=1e-15)
    # Each segment is a cubic in its local t: recover it from four samples, then compare value,
    # slope and curvature across every knot (derivatives in t, the same scale on both sides).
    pieces = []
    for segment in range(degree):
        t = np.array([0.1, 0.4, 0.6, 0.9])
        values = ffd.basis_functions("BSPLINE", degree, (segment + t) / degree)
        pieces.append([np.poly1d(np.polyfit(t, values[:, i], 3)) for i in range(degree + 1)])
    for left, right in zip(pieces, pieces[1:]):
        for order in range(3):
            ends = [poly.deriv(order)(1.0) if order else poly(1.0) for poly in left]
            starts = [poly.deriv(order)(0.0) if order else poly(0.0) for poly in right]
            np.testing.assert_allclose(ends, starts, rtol=0, atol=1e-9)
    assert max(abs(poly.deriv(2)(0.0)) for poly in pieces[0]) < 1e-9
    assert max(abs(poly.deriv(2)(1.0)) for poly in pieces[-1]) < 1e-9


@pytest.mark.parametrize("degree", [0, 1, 2])
def test_bspline_below_four_points_is_bernstein(degree):
    np.testing.assert_array_equal(
        ffd.basis_functions("BSPLINE", degree, PARAMETERS),
        ffd.basis_functions("BERNSTEIN", degree, PARAMETERS),
    )


# --- deform: identity and linear precision ----------------------------------------------------


@pytest.mark.parametrize("basis_name", BASES)
def test_an_untouched_cage_is_exactly_the_identity(basis_name):
    stu = np.concatenate([INSIDE, ON_FACES, OUTSIDE])
    frames = itertools.cycle(FRAMES)
    policies = itertools.cycle(POLICIES)
    for degrees in itertools.product(range(7), repeat=3):
        box = lattice(next(frames), degrees, basis_name)
        points = world(box, stu)
        moved = ffd.deform(box, box.rest_points(), points, *next(policies))
        np.testing.assert_array_equal(moved, points, err_msg=f"{degrees} {box}")


def test_an_untouched_cage_far_from_the_origin_is_still_exactly_the_identity():
    box = ffd.Lattice((1e6, -2e6, 3e6), FRAMES["mirrored"][1], (4, 3, 5))
    points = world(box, np.concatenate([INSIDE, ON_FACES, OUTSIDE]))
    np.testing.assert_array_equal(ffd.deform(box, box.rest_points(), points), points)


AFFINE = np.array([[1.1, 0.2, -0.3], [0.05, 0.9, 0.4], [-0.2, 0.3, 1.25]]), np.array([0.5, -1, 2])


@pytest.mark.parametrize("basis_name", BASES)
def test_an_affinely_moved_cage_moves_the_box_by_that_affine_map(basis_name):
    # Partition of unity and linear precision make Σ B·(A·rest + b) = A·P + b inside the box;
    # outside, CLAMP gives the displacement (A − I)·P_c + b of the nearest box point P_c.
    matrix, offset = AFFINE
    frames = itertools.cycle(FRAMES)
    for degrees in itertools.product([1, 2, 3, 6], repeat=3):
        box = lattice(next(frames), degrees, basis_name)
        cage = box.rest_points() @ matrix.T + offset
        inside = world(box, np.concatenate([INSIDE, ON_FACES]))
        expected = inside @ matrix.T + offset
        np.testing.assert_allclose(ffd.deform(box, cage, inside), expected, rtol=0, atol=1e-12)
        outside = world(box, OUTSIDE)
        nearest = world(box, np.clip(OUTSIDE, 0, 1))
        clamped = outside + nearest @ (matrix - np.eye(3)).T + offset
        np.testing.assert_allclose(ffd.deform(box, cage, outside), clamped, rtol=0, atol=1e-12)


def test_bernstein_extrapolation_keeps_an_affine_map_beyond_the_box():
    matrix, offset = AFFINE
    box = lattice("sheared", (3, 2, 4))
    cage = box.rest_points() @ matrix.T + offset
    points = world(box, OUTSIDE)
    moved = ffd.deform(box, cage, points, "EXTRAPOLATE")
    np.testing.assert_allclose(moved, points @ matrix.T + offset, rtol=0, atol=1e-11)


# --- deform: against the notes ----------------------------------------------------------------


@pytest.mark.parametrize("degrees", [(1, 1, 1), (2, 3, 1), (4, 0, 2), (3, 4, 4), (4, 4, 4)])
@pytest.mark.parametrize("outside", POLICIES, ids=[policy for policy, _ in POLICIES])
def test_bernstein_deform_is_the_notes_formula_on_random_rational_cages(degrees, outside):
    generator = random.Random(sum(degrees))
    box = lattice("mirrored", degrees)
    offsets = [[F(generator.randint(-32, 32), 64) for _ in range(3)] for _ in box.rest_points()]
    cage = box.rest_points() + np.array(offsets, dtype=float)
    stu = np.concatenate([INSIDE[:5], ON_FACES[::5], OUTSIDE])
    points = world(box, stu)
    expected = [notes_deform(box, cage, point, *outside) for point in points]
    error = np.max(np.abs(ffd.deform(box, cage, points, *outside) - expected), axis=1)
    # Beyond the box the weights stop being convex: Σ|b_i(s)| = (|1 − s| + |s|)^l multiplies the
    # rounding. It is 1 in the box (and for CLAMP), so there the bound is 1e-12 itself.
    if outside[0] == "EXTRAPOLATE":
        amplification = np.prod((np.abs(1 - stu) + np.abs(stu)) ** np.array(degrees), axis=1)
    else:
        amplification = np.ones(len(stu))
    assert np.all(error <= 1e-12 * amplification), error / amplification


FACE_PARAMETERS = [0.0, 1.0, 1 - 1e-12, 1 + 1e-9, -1e-9, 1 + 1e-4, -1e-4]


@pytest.mark.parametrize("outside", POLICIES, ids=[policy for policy, _ in POLICIES])
def test_points_on_and_just_beyond_the_faces_deform(outside):
    # PyGeM leaves points lying exactly on the box's faces undeformed (its issue #272).
    box = lattice("rotated", (2, 3, 2))
    cage = random_cage(box, seed=5)
    stu = np.array(
        [[face, 0.3, 0.6] for face in FACE_PARAMETERS]
        + [[0.4, face, 0.7] for face in FACE_PARAMETERS]
        + [[0.8, 0.1, face] for face in FACE_PARAMETERS]
    )
    points = world(box, stu)
    moved = ffd.deform(box, cage, points, *outside)
    expected = [notes_deform(box, cage, point, *outside) for point in points]
    np.testing.assert_allclose(moved, expected, rtol=0, atol=1e-12)
    # UNTOUCHED leaves the points beyond ON_FACE (the last two) alone, and deforms those nearer.
    moves = np.linalg.norm(moved - points, axis=1) > 1e-2
    beyond = np.isin(np.arange(len(points)) % len(FACE_PARAMETERS), [5, 6])
    assert np.all(moves == ~beyond) if outside[0] == "UNTOUCHED" else np.all(moves)


@pytest.mark.parametrize("basis_name", BASES)
def test_every_basis_is_continuous_through_the_faces(basis_name):
    box = lattice("sheared", (4, 3, 5), basis_name)
    cage = random_cage(box, seed=6)
    faces = world(box, [[1.0, 0.5, 0.5], [0.5, 0.0, 0.5], [0.5, 0.5, 1.0]])
    near = world(box, [[1 - 1e-12, 0.5, 0.5], [0.5, -1e-9, 0.5], [0.5, 0.5, 1 + 1e-9]])
    difference = ffd.deform(box, cage, near) - ffd.deform(box, cage, faces)
    assert np.max(np.abs(difference)) < 1e-8


def test_the_notes_bilinear_example():
    # Degrees (1, 1, 0): the notes' 2-D example, labelled P3 at (s, t) = (0, 0), P4 at (1, 0),
    # P1 at (0, 1), P2 at (1, 1); index (i·2 + j) puts them in the order P3, P1, P4, P2.
    p1, p2, p3, p4 = np.array(
        [[0.1, 1.2, 0.3], [1.4, 0.9, -0.2], [-0.2, 0.1, 0.0], [0.8, -0.3, 0.5]]
    )
    for basis_name in BASES:
        box = ffd.Lattice((0, 0, 0), np.eye(3), (1, 1, 0), basis_name)
        cage = np.array([p3, p1, p4, p2])
        for s, t in [(0.0, 0.0), (1.0, 1.0), (0.25, 0.75), (0.6, 0.1)]:
            notes = (1 - s) * t * p1 + s * t * p2 + (1 - s) * (1 - t) * p3 + s * (1 - t) * p4
            got = ffd.deform(box, cage, [[s, t, 0.0], [s, t, 0.4]])
            np.testing.assert_allclose(got[0], notes, rtol=0, atol=1e-15)
            # Degree 0 across u: the whole thickness takes the sheet's displacement.
            np.testing.assert_allclose(got[1] - [s, t, 0.4], notes - [s, t, 0.0], atol=1e-15)


def test_a_flat_box_with_degree_zero_across_it_moves_as_a_sheet():
    plane = np.random.default_rng(2).uniform(-1, 1, (50, 3)) * [2.0, 1.0, 0.0] + [0, 0, 4.0]
    box = ffd.fit_lattice(plane, (2, 2, 0))
    cage = random_cage(box, seed=3)
    sides = [plane + [0, 0, offset] for offset in (-0.5e-3, 0.0, 0.5e-3)]
    moves = [ffd.deform(box, cage, side) - side for side in sides]
    np.testing.assert_allclose(moves[0], moves[1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(moves[2], moves[1], rtol=0, atol=1e-15)
    assert np.max(np.abs(moves[1])) > 0.1


def test_linear_interpolates_its_control_points_in_the_public_order():
    box = lattice("mirrored", (2, 3, 1), "LINEAR")
    cage = random_cage(box, seed=7)
    np.testing.assert_allclose(ffd.deform(box, cage, box.rest_points()), cage, atol=1e-14)


def test_bspline_interpolates_its_corner_control_points():
    box = lattice("rotated", (4, 3, 5), "BSPLINE")
    cage = random_cage(box, seed=8)
    corners = [(i * 4 + j) * 6 + k for i, j, k in itertools.product([0, 4], [0, 3], [0, 5])]
    moved = ffd.deform(box, cage, box.rest_points()[corners])
    np.testing.assert_allclose(moved, cage[corners], rtol=0, atol=1e-14)


@pytest.mark.parametrize("basis_name", ["LINEAR", "BSPLINE"])
def test_extrapolate_is_clamp_for_the_piecewise_bases(basis_name):
    box = lattice("sheared", (4, 3, 5), basis_name)
    cage = random_cage(box, seed=9)
    points = world(box, OUTSIDE)
    clamped = ffd.deform(box, cage, points, "CLAMP")
    np.testing.assert_array_equal(ffd.deform(box, cage, points, "EXTRAPOLATE"), clamped)
    bernstein = lattice("sheared", (4, 3, 5))
    extrapolated = ffd.deform(bernstein, cage, points, "EXTRAPOLATE")
    assert np.max(np.abs(extrapolated - ffd.deform(bernstein, cage, points, "CLAMP"))) > 0.1


def test_deform_in_chunks_equals_deform_in_small_batches():
    box = lattice("rotated", (12, 12, 12))
    cage = random_cage(box, seed=10, scale=0.05)
    points = world(box, np.random.default_rng(11).uniform(-0.2, 1.2, (10_000, 3)))
    batches = np.concatenate([ffd.deform(box, cage, batch) for batch in np.split(points, 10)])
    np.testing.assert_allclose(ffd.deform(box, cage, points), batches, rtol=0, atol=1e-14)


def test_deform_of_no_points_is_an_empty_array():
    box = lattice("box", (2, 2, 2))
    for empty in ([], np.empty((0, 3))):
        moved = ffd.deform(box, random_cage(box, seed=12), empty)
        assert moved.shape == (0, 3)


# --- degree elevation and refitting -----------------------------------------------------------


def test_elevation_is_the_classic_formula_on_each_line():
    box = ffd.Lattice((0, 0, 0), np.eye(3), (2, 0, 0))
    cage = random_cage(box, seed=13)
    p0, p1, p2 = cage - box.rest_points()
    elevated, new_cage = ffd.elevate(box, cage, axis=0)
    assert elevated.degrees == (3, 0, 0)
    # math to illustrate: Q_i = i/3·P_{i−1} + (1 − i/3)·P_i on the displacements
    expected = [p0, p0 / 3 + 2 * p1 / 3, 2 * p1 / 3 + p2 / 3, p2]
    np.testing.assert_allclose(new_cage - elevated.rest_points(), expected, rtol=0, atol=1e-15)


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("times", [1, 3])
def test_elevation_keeps_the_deformation(axis, times):
    box = lattice("mirrored", (2, 0, 3))
    points = world(box, np.concatenate([INSIDE, ON_FACES, OUTSIDE]))
    for seed in range(3):
        cage = random_cage(box, seed=seed)
        elevated, new_cage = ffd.elevate(box, cage, axis, times)
        expected_degrees = list(box.degrees)
        expected_degrees[axis] += times
        assert elevated.degrees == tuple(expected_degrees)
        assert new_cage.shape == (math.prod(elevated.shape), 3)
        for outside in POLICIES:
            before = ffd.deform(box, cage, points, *outside)
            after = ffd.deform(elevated, new_cage, points, *outside)
            np.testing.assert_allclose(after, before, rtol=0, atol=1e-12)


def test_elevating_an_untouched_cage_gives_the_new_rest_cage():
    box = lattice("rotated", (1, 2, 3))
    elevated, new_cage = ffd.elevate(box, box.rest_points(), axis=1, times=2)
    np.testing.assert_array_equal(new_cage, elevated.rest_points())


@pytest.mark.parametrize("basis_name", ["BSPLINE", "LINEAR"])
def test_elevation_refuses_other_bases_naming_lattice(basis_name):
    box = lattice("box", (3, 3, 3), basis_name)
    with pytest.raises(ValueError, match="^lattice must use the BERNSTEIN basis"):
        ffd.elevate(box, box.rest_points(), axis=0)


def test_elevation_validates_axis_and_times():
    box = lattice("box", (3, 3, 11))
    with pytest.raises(ValueError, match="^axis must be an integer in"):
        ffd.elevate(box, box.rest_points(), axis=3)
    with pytest.raises(ValueError, match=r"^times must be an integer in \[0, 1\]"):
        ffd.elevate(box, box.rest_points(), axis=2, times=2)


def test_refit_to_a_higher_bernstein_degree_is_exact_and_equals_elevation():
    box = lattice("sheared", (2, 1, 3))
    cage = random_cage(box, seed=14)
    new_cage = ffd.refit(box, cage, (4, 3, 3))
    higher = ffd.Lattice(box.origin, box.axes, (4, 3, 3))
    _, elevated = ffd.elevate(*ffd.elevate(box, cage, axis=0, times=2), axis=1, times=2)
    np.testing.assert_allclose(new_cage, elevated, rtol=0, atol=1e-12)
    points = world(box, INSIDE)
    expected = ffd.deform(box, cage, points)
    np.testing.assert_allclose(ffd.deform(higher, new_cage, points), expected, atol=1e-12)


def test_refit_of_a_trilinear_cage_to_bsplines_is_exact():
    # A trilinear deformation is a product of linear functions, which the B-spline reproduces.
    box = lattice("rotated", (1, 1, 1), "LINEAR")
    cage = random_cage(box, seed=15)
    new_cage = ffd.refit(box, cage, (4, 5, 3), basis="BSPLINE")
    splines = ffd.Lattice(box.origin, box.axes, (4, 5, 3), "BSPLINE")
    points = world(box, np.concatenate([INSIDE, ON_FACES]))
    expected = ffd.deform(box, cage, points)
    np.testing.assert_allclose(ffd.deform(splines, new_cage, points), expected, atol=1e-12)


def test_refit_approximates_a_deformation_its_space_lacks():
    box = lattice("box", (5, 5, 5), "BSPLINE")
    cage = random_cage(box, seed=16)
    coarse = ffd.Lattice(box.origin, box.axes, (2, 2, 2))
    points = world(box, INSIDE)
    target = ffd.deform(box, cage, points)
    fitted = ffd.refit(box, cage, (2, 2, 2), "BERNSTEIN")
    error = np.abs(ffd.deform(coarse, fitted, points) - target)
    assert 1e-3 < np.max(error) < np.max(np.abs(points - target))
    untouched = ffd.refit(box, box.rest_points(), (2, 2, 2), "BERNSTEIN")
    np.testing.assert_array_equal(untouched, coarse.rest_points())


# --- fit_lattice ------------------------------------------------------------------------------

CLOUD = np.random.default_rng(17).uniform(-1, 1, (200, 3)) * [3.0, 1.0, 2.0] + [10.0, -5.0, 1.0]


def test_fit_lattice_spans_the_bounding_box_on_world_axes():
    box = ffd.fit_lattice(CLOUD, (2, 3, 1), "LINEAR")
    low, high = CLOUD.min(axis=0), CLOUD.max(axis=0)
    np.testing.assert_allclose(box.origin, low, rtol=0, atol=1e-15)
    np.testing.assert_allclose(box.axes, np.diag(high - low), rtol=0, atol=1e-14)
    assert box.degrees == (2, 3, 1) and box.basis == "LINEAR"


def test_fit_lattice_pads_each_extent_by_a_fraction_on_both_sides():
    box = ffd.fit_lattice(CLOUD, (1, 1, 1), padding=0.1)
    low, high = CLOUD.min(axis=0), CLOUD.max(axis=0)
    np.testing.assert_allclose(box.origin, low - 0.1 * (high - low), rtol=0, atol=1e-14)
    np.testing.assert_allclose(box.axes, np.diag(1.2 * (high - low)), rtol=0, atol=1e-14)


def test_fit_lattice_gives_a_flat_selection_the_minimum_thickness_about_its_plane():
    flat = CLOUD * [1.0, 1.0, 0.0] + [0.0, 0.0, 4.0]
    box = ffd.fit_lattice(flat, (2, 2, 1), min_thickness=0.01)
    assert box.axes[2, 2] == pytest.approx(0.01, abs=1e-15)
    assert box.origin[2] == pytest.approx(4.0 - 0.005, abs=1e-15)
    single = ffd.fit_lattice([[1.0, 2.0, 3.0]], (1, 1, 1))
    np.testing.assert_allclose(single.axes, 1e-3 * np.eye(3), rtol=0, atol=1e-18)
    np.testing.assert_allclose(single.origin + single.axes.sum(axis=0) / 2, [1, 2, 3], atol=1e-15)


def test_fit_lattice_measures_the_box_in_the_given_orientation():
    stu = np.random.default_rng(18).uniform(0, 1, (300, 3))
    stu[:3] = np.eye(3)
    stu[3] = 0.0  # the box's extreme points are in the cloud, so the fit is tight
    origin, extents = np.array([1.0, -2.0, 0.5]), np.array([2.0, 0.5, 3.0])
    points = origin + stu @ (extents[:, None] * ROTATION)
    box = ffd.fit_lattice(points, (1, 2, 3), orientation=ROTATION)
    np.testing.assert_allclose(box.axes, extents[:, None] * ROTATION, rtol=0, atol=1e-14)
    np.testing.assert_allclose(box.origin, origin, rtol=0, atol=1e-14)
    np.testing.assert_allclose(ffd.local_coordinates(box, points), stu, rtol=0, atol=1e-14)


# --- bad input --------------------------------------------------------------------------------

BAD_LATTICES = {
    "degree 13": (FRAMES["box"][1], (13, 1, 1), "BERNSTEIN", r"^degrees\[0\] must be an integer"),
    "degree -1": (FRAMES["box"][1], (1, -1, 1), "BERNSTEIN", r"^degrees\[1\] must be an integer"),
    "non-int degree": (FRAMES["box"][1], (1, 1, 2.5), "BERNSTEIN", r"^degrees\[2\] must be an"),
    "bool degree": (FRAMES["box"][1], (True, 1, 1), "BERNSTEIN", r"^degrees\[0\] must be an"),
    "two degrees": (FRAMES["box"][1], (1, 1), "BERNSTEIN", "^degrees must be three integers"),
    "unknown basis": (FRAMES["box"][1], (1, 1, 1), "NURBS", "^basis must be one of"),
    "coplanar axes": ([[1, 0, 0], [0, 1, 0], [1, 1, 0]], (1, 1, 1), "LINEAR", "^axes must be"),
    "zero axis": ([[1, 0, 0], [0, 0, 0], [0, 0, 1]], (1, 1, 1), "LINEAR", "^axes must be"),
    "NaN axis": ([[1, 0, 0], [0, math.nan, 0], [0, 0, 1]], (1, 1, 1), "LINEAR", "^axes must be"),
    "2x3 axes": ([[1, 0, 0], [0, 1, 0]], (1, 1, 1), "LINEAR", r"^axes must have shape \(3, 3\)"),
}


@pytest.mark.parametrize(
    "axes, degrees, basis_name, message", BAD_LATTICES.values(), ids=list(BAD_LATTICES)
)
def test_a_bad_lattice_is_refused_naming_the_argument(axes, degrees, basis_name, message):
    with pytest.raises(ValueError, match=message):
        ffd.Lattice((0, 0, 0), axes, degrees, basis_name)


def test_something_other_than_a_lattice_is_refused_naming_lattice():
    with pytest.raises(ValueError, match="^lattice must be an ffd.Lattice, got tuple"):
        ffd.deform(((0, 0, 0), np.eye(3)), np.zeros((8, 3)), INSIDE)


def test_a_nan_origin_is_refused_naming_origin():
    with pytest.raises(ValueError, match="^origin must be finite"):
        ffd.Lattice((0, math.inf, 0), np.eye(3), (1, 1, 1))


def test_an_unknown_outside_policy_is_refused():
    box = lattice("box", (1, 1, 1))
    with pytest.raises(ValueError, match="^outside must be one of CLAMP, EXTRAPOLATE"):
        ffd.deform(box, box.rest_points(), INSIDE, outside="WRAP")


def test_nan_points_are_refused_naming_points():
    box = lattice("box", (1, 1, 1))
    points = INSIDE.copy()
    points[3, 1] = math.nan
    with pytest.raises(ValueError, match=r"^points must be finite: points\[3, 1\] is nan"):
        ffd.deform(box, box.rest_points(), points)
    with pytest.raises(ValueError, match="^points must be finite"):
        ffd.local_coordinates(box, points)


def test_points_of_the_wrong_shape_are_refused_naming_points():
    box = lattice("box", (1, 1, 1))
    with pytest.raises(ValueError, match=r"^points must have shape \(N, 3\), got \(4, 2\)"):
        ffd.deform(box, box.rest_points(), np.zeros((4, 2)))


@pytest.mark.parametrize("shape", [(27, 3), (8, 2), (2, 2, 2, 3)])
def test_control_points_of_the_wrong_shape_are_refused(shape):
    box = lattice("box", (1, 1, 1))
    with pytest.raises(ValueError, match=r"^control_points must have shape \(8, 3\)"):
        ffd.deform(box, np.zeros(shape), INSIDE)


def test_nan_control_points_are_refused():
    box = lattice("box", (1, 1, 1))
    cage = box.rest_points()
    cage[5, 0] = math.nan
    with pytest.raises(ValueError, match="^control_points must be finite"):
        ffd.deform(box, cage, INSIDE)


def test_extrapolating_too_far_is_refused_rather_than_returning_infinities():
    box = lattice("box", (12, 12, 12))
    with pytest.raises(ValueError, match="^points lie too far outside the lattice"):
        ffd.deform(box, random_cage(box, seed=19), [[1e30, 0.5, 0.5]], "EXTRAPOLATE")


FIT_ERRORS = {
    "no points": (np.empty((0, 3)), {}, "^points must not be empty"),
    "NaN point": ([[0, 0, 0], [1, math.nan, 0]], {}, "^points must be finite"),
    "negative padding": (CLOUD, {"padding": -0.1}, "^padding must be >= 0"),
    "zero thickness": (CLOUD, {"min_thickness": 0.0}, "^min_thickness must be > 0"),
    "NaN thickness": (CLOUD, {"min_thickness": math.nan}, "^min_thickness must be a finite"),
    "scaled orientation": (CLOUD, {"orientation": 2 * np.eye(3)}, "^orientation rows must be"),
    "bad degrees": (CLOUD, {"degrees": (1, 1, 13)}, r"^degrees\[2\] must be an integer"),
}


@pytest.mark.parametrize("points, options, message", FIT_ERRORS.values(), ids=FIT_ERRORS)
def test_fit_lattice_refuses_bad_input_naming_the_argument(points, options, message):
    options = {"degrees": (1, 1, 1)} | options
    with pytest.raises(ValueError, match=message):
        ffd.fit_lattice(points, **options)


def test_basis_functions_refuse_a_bad_basis_degree_or_parameter():
    with pytest.raises(ValueError, match="^basis must be one of"):
        ffd.basis_functions("HERMITE", 3, [0.5])
    with pytest.raises(ValueError, match=r"^degree must be an integer in \[0, 12\]"):
        ffd.basis_functions("LINEAR", 13, [0.5])
    with pytest.raises(ValueError, match="^s must be finite"):
        ffd.basis_functions("BSPLINE", 4, [0.5, math.nan])
