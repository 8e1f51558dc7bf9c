"""Specification of core.basis: the notes' matrices, derived exactly, and what each family promises.

Expected values are either the matrices printed in the lecture notes, typed in here as printed, or
computed in the test from first principles. Everything is exact (Fractions, compared with ==)
unless a test is about floats.
"""

from __future__ import annotations

import dataclasses
import math
import random
from fractions import Fraction as F

import pytest

from core import basis

#: Parameter values with awkward denominators, both ends included.
TIMES = (F(0), F(1, 7), F(1, 3), F(1, 2), F(5, 6), F(1))

#: Four 2-D points in general position: no three collinear, no symmetry to hide a swapped column.
POINTS = ((F(1), F(2)), (F(-3), F(5)), (F(4), F(-1)), (F(7, 2), F(3)))


def exact(rows, factor=1):
    """The matrix `rows` times `factor`, as Fractions (the notes print ½[...] and ⅙[...])."""
    return tuple(tuple(F(entry) * factor for entry in row) for row in rows)


def add(*vectors):
    return tuple(sum(axis) for axis in zip(*vectors))


def scale(k, vector):
    return tuple(k * x for x in vector)


def minus(p, q):
    return add(p, scale(-1, q))


def combination(weights, points):
    """Σ w_i·P_i."""
    return add(*(scale(w, p) for w, p in zip(weights, points)))


def random_points(count, seed):
    """`count` 2-D points with random rational coordinates, reproducible from `seed`."""
    rng = random.Random(seed)

    def coordinate():
        return F(rng.randint(-99, 99), rng.randint(1, 9))

    return tuple((coordinate(), coordinate()) for _ in range(count))


def multiply(p, q):
    """Product of two polynomials, coefficients lowest power first."""
    product = [0] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(q):
            product[i + j] += a * b
    return product


def differentiate(coefficients):
    """Derivative of a polynomial, coefficients lowest power first."""
    return [power * c for power, c in enumerate(coefficients)][1:] or [0]


def horner(coefficients, t):
    """Value of a polynomial, coefficients lowest power first."""
    value = 0
    for c in reversed(coefficients):
        value = value * t + c
    return value


def column_polynomials(matrix):
    """Each column of a basis matrix as a polynomial, lowest power first (rows run t^n .. 1)."""
    return [list(reversed(column)) for column in zip(*matrix)]


# --- the notes' matrices ----------------------------------------------------------------------

NOTES_MATRICES = {
    "M_LINEAR": exact([[-1, 1], [1, 0]]),
    "M_QUADRATIC": exact([[2, -4, 2], [-3, 4, -1], [1, 0, 0]]),
    "M_HERMITE": exact([[2, -2, 1, 1], [-3, 3, -2, -1], [0, 0, 1, 0], [1, 0, 0, 0]]),
    "M_BEZIER": exact([[-1, 3, -3, 1], [3, -6, 3, 0], [-3, 3, 0, 0], [1, 0, 0, 0]]),
    "M_CATMULL_ROM": exact([[-1, 3, -3, 1], [2, -5, 4, -1], [-1, 0, 1, 0], [0, 2, 0, 0]], F(1, 2)),
    "M_BSPLINE": exact([[-1, 3, -3, 1], [3, -6, 3, 0], [-3, 0, 3, 0], [1, 4, 1, 0]], F(1, 6)),
    "BEZIER_TO_HERMITE": exact([[1, 0, 0, 0], [0, 0, 0, 1], [-3, 3, 0, 0], [0, 0, -3, 3]]),
    "CATMULL_ROM_TO_HERMITE": exact(
        [[0, 1, 0, 0], [0, 0, 1, 0], [F(-1, 2), 0, F(1, 2), 0], [0, F(-1, 2), 0, F(1, 2)]]
    ),
}


@pytest.mark.parametrize("name", NOTES_MATRICES)
def test_derived_matrix_equals_the_one_printed_in_the_notes(name):
    matrix = getattr(basis, name)
    assert matrix == NOTES_MATRICES[name]
    assert all(type(entry) is F for row in matrix for entry in row)


def test_bspline_to_bezier_puts_inner_points_at_thirds_and_ends_at_one_four_one_averages():
    # The Bézier points of a uniform B-spline segment: P2, P3 trisect the leg g2–g3, and the ends
    # are the segment's end points (g1 + 4·g2 + g3)/6 and (g2 + 4·g3 + g4)/6.
    expected = exact([[1, 4, 1, 0], [0, 4, 2, 0], [0, 2, 4, 0], [0, 1, 4, 1]], F(1, 6))
    assert basis.BSPLINE_TO_BEZIER == expected


# (constraints (t, derivative order), B as printed in the notes, the basis matrix M = B⁻¹)
CONSTRAINED = {
    "linear": ([(0, 0), (1, 0)], [[0, 1], [1, 1]], "M_LINEAR"),
    "quadratic": (
        [(0, 0), (F(1, 2), 0), (1, 0)],
        [[0, 0, 1], [F(1, 4), F(1, 2), 1], [1, 1, 1]],
        "M_QUADRATIC",
    ),
    "hermite": (
        [(0, 0), (1, 0), (0, 1), (1, 1)],
        [[0, 0, 0, 1], [1, 1, 1, 1], [0, 0, 1, 0], [3, 2, 1, 0]],
        "M_HERMITE",
    ),
}


@pytest.mark.parametrize("family", CONSTRAINED)
def test_constraint_matrix_is_the_notes_b_and_the_basis_matrix_is_its_inverse(family):
    constraints, printed_b, name = CONSTRAINED[family]
    b = basis.constraint_matrix(constraints, len(constraints))
    m = getattr(basis, name)
    assert b == exact(printed_b)
    assert basis.matrix_multiply(b, m) == basis.identity(len(b))
    assert basis.matrix_multiply(m, b) == basis.identity(len(b))


def test_constraint_matrix_takes_float_parameters_exactly():
    # 0.5 is a binary fraction, so its rows are exactly those of 1/2.
    assert basis.constraint_matrix([(0.5, 0), (0.5, 1)], 2) == exact([[F(1, 2), 1], [1, 0]])


# The notes' basis-function formulas, checked against T·M at every sample time.
PRINTED_FUNCTIONS = {
    "linear": (basis.linear, lambda t: (1 - t, t)),
    "quadratic": (
        basis.quadratic,
        lambda t: (2 * t**2 - 3 * t + 1, -4 * t**2 + 4 * t, 2 * t**2 - t),
    ),
    "hermite": (
        basis.hermite,
        lambda t: (2 * t**3 - 3 * t**2 + 1, -2 * t**3 + 3 * t**2, t**3 - 2 * t**2 + t, t**3 - t**2),
    ),
    "bezier": (
        basis.bezier,
        lambda t: (
            -(t**3) + 3 * t**2 - 3 * t + 1,
            3 * t**3 - 6 * t**2 + 3 * t,
            -3 * t**3 + 3 * t**2,
            t**3,
        ),
    ),
}


@pytest.mark.parametrize("name", PRINTED_FUNCTIONS)
def test_basis_functions_are_the_notes_polynomials(name):
    factory, printed = PRINTED_FUNCTIONS[name]
    family = factory()
    for t in TIMES:
        assert family.functions(t) == printed(t), f"t = {t}"


# --- partition of unity and interpolation -----------------------------------------------------

PARTITION_OF_UNITY = [
    basis.linear(),
    basis.quadratic(),
    basis.bezier(),
    basis.catmull_rom(),
    basis.bspline(),
    *(basis.cardinal(tension) for tension in (-1, F(-1, 2), 0.3, F(1, 2), 1)),
    *(basis.bernstein(degree) for degree in range(21)),
]


@pytest.mark.parametrize("family", PARTITION_OF_UNITY, ids=lambda family: family.name)
def test_basis_functions_sum_to_exactly_one(family):
    for t in TIMES:
        values = family.functions(t)
        assert all(type(value) is F for value in values)
        assert sum(values) == 1, f"t = {t}"


def test_hermite_point_weights_sum_to_one_and_tangent_weights_vanish_at_both_ends():
    hermite = basis.hermite()
    for t in TIMES:
        b1, b2, _, _ = hermite.functions(t)
        assert b1 + b2 == 1, f"t = {t}"
    assert hermite.functions(0)[2:] == (0, 0)
    assert hermite.functions(1)[2:] == (0, 0)


def points(count):
    """`count` distinct 2-D rational points (for families with any number of geometry entries)."""
    return tuple((F(i * i - 3, i + 1), F(5 - 2 * i, 3)) for i in range(count))


@pytest.mark.parametrize(
    "family, t, index",
    [
        (basis.linear(), 0, 0),
        (basis.linear(), 1, 1),
        (basis.quadratic(), 0, 0),
        (basis.quadratic(), F(1, 2), 1),
        (basis.quadratic(), 1, 2),
        (basis.hermite(), 0, 0),
        (basis.hermite(), 1, 1),
        (basis.bezier(), 0, 0),
        (basis.bezier(), 1, 3),
        (basis.catmull_rom(), 0, 1),
        (basis.catmull_rom(), 1, 2),
        (basis.cardinal(F(1, 2)), 0, 1),
        (basis.cardinal(-1), 1, 2),
        (basis.bernstein(0), 0, 0),
        (basis.bernstein(0), 1, 0),
        (basis.bernstein(7), 0, 0),
        (basis.bernstein(7), 1, 7),
    ],
    ids=lambda value: getattr(value, "name", str(value)),
)
def test_interpolating_family_passes_through_its_point(family, t, index):
    geometry = points(len(family.geometry))
    assert family.evaluate(geometry, t) == geometry[index]


def test_bspline_starts_and_ends_at_one_four_one_averages_not_at_its_control_points():
    p1, p2, p3, p4 = POINTS
    bspline = basis.bspline()
    assert bspline.evaluate(POINTS, 0) == scale(F(1, 6), add(p1, scale(4, p2), p3))
    assert bspline.evaluate(POINTS, 1) == scale(F(1, 6), add(p2, scale(4, p3), p4))
    assert bspline.evaluate(POINTS, 0) != p2


def test_evaluate_takes_numbers_and_returns_a_number():
    # Linear precision: control values spaced evenly along a line reproduce the line itself.
    assert basis.bezier().evaluate([0, F(1, 3), F(2, 3), 1], F(2, 7)) == F(2, 7)
    assert basis.bspline().evaluate([-1, 0, 1, 2], F(2, 7)) == F(2, 7)


# --- derivatives ------------------------------------------------------------------------------


def test_hermite_end_derivatives_are_its_tangents():
    geometry = POINTS  # P1, P2, P1', P2'
    hermite = basis.hermite()
    assert hermite.evaluate(geometry, 0, derivative=1) == geometry[2]
    assert hermite.evaluate(geometry, 1, derivative=1) == geometry[3]


def test_bezier_end_derivatives_are_three_times_the_end_legs():
    p1, p2, p3, p4 = POINTS
    bezier = basis.bezier()
    assert bezier.evaluate(POINTS, 0, derivative=1) == scale(3, minus(p2, p1))
    assert bezier.evaluate(POINTS, 1, derivative=1) == scale(3, minus(p4, p3))


def test_catmull_rom_end_derivatives_are_half_the_neighbour_chords():
    p1, p2, p3, p4 = POINTS
    catmull_rom = basis.catmull_rom()
    assert catmull_rom.evaluate(POINTS, 0, derivative=1) == scale(F(1, 2), minus(p3, p1))
    assert catmull_rom.evaluate(POINTS, 1, derivative=1) == scale(F(1, 2), minus(p4, p2))


@pytest.mark.parametrize("tension", [-1, F(-1, 3), 0, F(1, 2), 1])
def test_cardinal_end_derivatives_scale_the_chords_by_one_minus_tension_over_two(tension):
    p1, p2, p3, p4 = POINTS
    s = (1 - F(tension)) / 2
    cardinal = basis.cardinal(tension)
    assert cardinal.evaluate(POINTS, 0, derivative=1) == scale(s, minus(p3, p1))
    assert cardinal.evaluate(POINTS, 1, derivative=1) == scale(s, minus(p4, p2))


def test_cardinal_of_tension_zero_is_catmull_rom():
    assert basis.cardinal(0).matrix == basis.M_CATMULL_ROM
    assert basis.cardinal_to_hermite(0) == basis.CATMULL_ROM_TO_HERMITE


def test_derivatives_beyond_the_degree_vanish():
    assert basis.hermite().functions(F(1, 3), derivative=4) == (0, 0, 0, 0)
    assert basis.bezier().functions(F(1, 3), derivative=3) == (-6, 18, -18, 6)  # d³/dt³ of b_i


@pytest.mark.parametrize("seed", range(5))
def test_consecutive_bspline_segments_join_c2(seed):
    g = random_points(5, seed)
    segment_a = basis.segment_coefficients(basis.bspline(), g[0:4])
    segment_b = basis.segment_coefficients(basis.bspline(), g[1:5])
    assert str(basis.continuity(segment_a, segment_b, tolerance=0)) == "C2 G2"


@pytest.mark.parametrize("seed", range(5))
def test_consecutive_catmull_rom_segments_join_c1_but_not_c2(seed):
    # The notes' comparison table: Catmull-Rom interpolates with local control, but is only C1.
    p = random_points(5, seed)
    segment_a = basis.segment_coefficients(basis.catmull_rom(), p[0:4])
    segment_b = basis.segment_coefficients(basis.catmull_rom(), p[1:5])
    join = basis.continuity(segment_a, segment_b, tolerance=0)
    assert join.c1 and not join.c2


# --- Bernstein --------------------------------------------------------------------------------


def bernstein_by_expansion(n, i):
    """C(n,i)·(1 − t)^(n−i)·t^i multiplied out; coefficients highest power first."""
    polynomial = [math.comb(n, i)]
    for _ in range(n - i):
        polynomial = multiply(polynomial, [1, -1])  # 1 − t
    for _ in range(i):
        polynomial = multiply(polynomial, [0, 1])  # t
    return tuple(reversed(polynomial))


@pytest.mark.parametrize("n", range(21))
def test_bernstein_matrix_columns_are_the_expanded_binomial_terms(n):
    columns = tuple(zip(*basis.bernstein_matrix(n)))
    assert columns == tuple(bernstein_by_expansion(n, i) for i in range(n + 1))


@pytest.mark.parametrize("n", range(21))
def test_bernstein_recurrence_equals_the_matrix_evaluator_exactly(n):
    labels = [f"P{i}" for i in range(n + 1)]
    through_matrix = basis.Basis("power basis", basis.bernstein_matrix(n), labels)
    for t in TIMES:
        for derivative in range(4):
            recurrence = basis.bernstein_functions(n, t, derivative)
            where = f"t = {t}, derivative {derivative}"
            assert recurrence == through_matrix.functions(t, derivative), where
            assert basis.bernstein(n).functions(t, derivative) == recurrence, where


@pytest.mark.parametrize("n", range(21))
def test_bernstein_derivatives_are_the_derivatives_of_the_matrix_polynomials(n):
    polynomials = column_polynomials(basis.bernstein_matrix(n))
    for derivative in range(n + 2):
        for t in TIMES:
            expected = tuple(horner(polynomial, t) for polynomial in polynomials)
            where = f"t = {t}, derivative {derivative}"
            assert basis.bernstein_functions(n, t, derivative) == expected, where
        polynomials = [differentiate(polynomial) for polynomial in polynomials]


def test_bernstein_of_degree_three_is_bezier():
    assert basis.bernstein_matrix(3) == basis.M_BEZIER
    for t in TIMES:
        assert basis.bernstein(3).functions(t) == basis.bezier().functions(t)


def test_bernstein_of_degree_zero_is_the_constant_one():
    assert basis.bernstein_matrix(0) == ((1,),)
    assert basis.bernstein_functions(0, F(1, 3)) == (1,)
    assert basis.bernstein_functions(0, F(1, 3), derivative=1) == (0,)


def test_bernstein_floats_stay_accurate_at_the_highest_degree():
    # At degree 64 the power-basis route (T·M in floats) is off by about 5e-5 at t = 0.3;
    # de Casteljau's convex combinations keep every value within a few ulps.
    exact_values = basis.bernstein(64).functions(F(0.3))
    float_values = basis.bernstein(64).functions(0.3)
    assert all(type(value) is float for value in float_values)
    assert max(abs(x - float(y)) for x, y in zip(float_values, exact_values)) < 1e-14


# --- conversions and coefficients -------------------------------------------------------------


def test_bspline_to_bezier_describes_the_same_curve():
    bezier_points = tuple(combination(row, POINTS) for row in basis.BSPLINE_TO_BEZIER)
    for t in TIMES:
        assert basis.bezier().evaluate(bezier_points, t) == basis.bspline().evaluate(POINTS, t), t


def test_geometry_conversion_reproduces_the_named_conversions():
    conversion = basis.geometry_conversion
    assert conversion(basis.M_BEZIER, basis.M_HERMITE) == basis.BEZIER_TO_HERMITE
    assert conversion(basis.M_CATMULL_ROM, basis.M_HERMITE) == basis.CATMULL_ROM_TO_HERMITE
    assert conversion(basis.M_BSPLINE, basis.M_BEZIER) == basis.BSPLINE_TO_BEZIER


@pytest.mark.parametrize(
    "first, second",
    [
        ("M_HERMITE", "M_BEZIER"),
        ("M_BSPLINE", "M_BEZIER"),
        ("M_CATMULL_ROM", "M_HERMITE"),
        ("M_BSPLINE", "M_CATMULL_ROM"),
    ],
)
def test_geometry_conversion_there_and_back_is_the_identity(first, second):
    a, b = getattr(basis, first), getattr(basis, second)
    there, back = basis.geometry_conversion(a, b), basis.geometry_conversion(b, a)
    assert basis.matrix_multiply(there, back) == basis.identity(4)
    assert basis.matrix_multiply(back, there) == basis.identity(4)


def test_segment_coefficients_of_evenly_spaced_bezier_values_are_the_line_t():
    assert basis.segment_coefficients(basis.bezier(), [0, F(1, 3), F(2, 3), 1]) == (0, 0, 1, 0)


def test_segment_coefficients_are_per_axis_and_reproduce_the_segment():
    for family in basis.families():
        geometry = points(len(family.geometry))
        coefficients = basis.segment_coefficients(family.matrix, geometry)
        assert coefficients == basis.segment_coefficients(family, geometry)
        for t in TIMES:
            row = basis.monomial_row(t, len(coefficients))
            where = f"{family.name}, t = {t}"
            assert combination(row, coefficients) == family.evaluate(geometry, t), where


# --- monomial rows and linear algebra ---------------------------------------------------------


def test_monomial_row_and_its_derivatives():
    t = F(1, 2)
    assert basis.monomial_row(t, 4) == (F(1, 8), F(1, 4), F(1, 2), 1)  # t³ t² t 1
    assert basis.monomial_row(t, 4, derivative=1) == (F(3, 4), 1, 1, 0)  # 3t² 2t 1 0
    assert basis.monomial_row(t, 4, derivative=2) == (3, 2, 0, 0)  # 6t 2 0 0
    assert basis.monomial_row(t, 4, derivative=4) == (0, 0, 0, 0)
    assert basis.monomial_row(-2, 3) == (4, -2, 1)  # constraints may lie outside [0, 1]


def test_monomial_row_of_a_float_is_floats():
    row = basis.monomial_row(0.5, 3, derivative=1)
    assert row == (1.0, 1.0, 0.0)
    assert all(type(value) is float for value in row)


def test_matrix_inverse_by_hand():
    # [[2, 1], [7, 4]] has determinant 1, so its inverse is [[4, -1], [-7, 2]].
    assert basis.matrix_inverse([[2, 1], [7, 4]]) == exact([[4, -1], [-7, 2]])
    # A zero in the first pivot position needs a row swap.
    assert basis.matrix_inverse([[0, 1], [1, 0]]) == exact([[0, 1], [1, 0]])
    # Floats are taken exactly: 0.1 is the double nearest 1/10, so its inverse is not quite 10.
    inverse = basis.matrix_inverse([[0.5, 0], [0, 0.1]])
    assert inverse == ((2, 0), (0, 1 / F(0.1)))
    assert inverse[1][1] != 10


def test_matrix_multiply_by_hand():
    assert basis.matrix_multiply([[1, 2, 3]], [[4], [5], [6]]) == ((32,),)  # 4 + 10 + 18
    assert basis.matrix_multiply([[1], [2]], [[3, 4]]) == exact([[3, 4], [6, 8]])


def test_identity():
    assert basis.identity(3) == exact([[1, 0, 0], [0, 1, 0], [0, 0, 1]])


def test_to_float_rounds_every_entry():
    floats = basis.to_float(basis.M_CATMULL_ROM)
    assert floats == (
        (-0.5, 1.5, -1.5, 0.5),
        (1.0, -2.5, 2.0, -0.5),
        (-0.5, 0.0, 0.5, 0.0),
        (0.0, 1.0, 0.0, 0.0),
    )
    assert all(type(value) is float for row in floats for value in row)


# --- the Basis type ---------------------------------------------------------------------------


def test_families_in_demo_plot_order():
    names = [family.name for family in basis.families()]
    assert names == [
        "Linear",
        "Quadratic",
        "Cubic Hermite",
        "Cubic Bézier",
        "Catmull-Rom",
        "Cubic B-spline",
    ]
    assert [family.degree for family in basis.families()] == [1, 2, 3, 3, 3, 3]


def test_basis_describes_its_geometry_and_is_immutable():
    hermite = basis.hermite()
    assert hermite.geometry == ("P1", "P2", "P1'", "P2'")
    assert basis.bernstein(2).geometry == ("P0", "P1", "P2")
    with pytest.raises(dataclasses.FrozenInstanceError):
        hermite.name = "changed"


def test_basis_stores_a_user_matrix_as_fractions():
    family = basis.Basis("Half", [[0.5]], ["P"])
    assert family.matrix == ((F(1, 2),),)
    assert type(family.matrix[0][0]) is F
    assert family.evaluate([4], 0.25) == 2.0


@pytest.mark.parametrize(
    "family",
    [*basis.families(), basis.cardinal(0.25), basis.bernstein(9)],
    ids=lambda family: family.name,
)
def test_float_parameter_gives_floats_matching_the_exact_values(family):
    for derivative in range(3):
        floats = family.functions(0.25, derivative)
        exact_values = family.functions(F(1, 4), derivative)
        assert all(type(value) is float for value in floats)
        assert all(abs(x - y) <= 1e-15 * max(1, abs(y)) for x, y in zip(floats, exact_values))


# --- continuity -------------------------------------------------------------------------------

# Left segment for the 2-D cases: the parabola L(t) = (t, t²), coefficients of t², t, 1.
# At its end L(1) = (1, 1), L'(1) = (1, 2), L''(1) = (0, 2).
PARABOLA = ((0, 1), (1, 0), (0, 0))

JOINS = {
    # R(t) = L(1 + t): the same parabola continued; given as a cubic, to mix degrees.
    "continued": (((0, 0), (0, 1), (1, 2), (1, 1)), "C2 G2"),
    # R(t) = L(1) + t·L'(1): the tangent line; equal tangent, but the curvature drops to zero.
    "tangent line": (((1, 2), (1, 1)), "C1 G1"),
    # R(t) = L(1 + 2t): the same parabola at twice the speed, R' = 2L', R'' = 4L''.
    "faster": (((0, 4), (2, 4), (1, 1)), "C0 G2"),
    # R(t) = L(1) + 2t·L'(1): tangent doubled, no curvature.
    "faster line": (((2, 4), (1, 1)), "C0 G1"),
    # R' = L', R'' = L'' + 3L' = (3, 8): the second derivative differs only along the tangent.
    "reparametrised, k = 1": (((F(3, 2), 4), (1, 2), (1, 1)), "C1 G2"),
    # R' = 2L', R'' = 4L'' + L' = (1, 10).
    "reparametrised, k = 2": (((F(1, 2), 5), (2, 4), (1, 1)), "C0 G2"),
    # R' = (2, -1): a kink.
    "kink": (((2, -1), (1, 1)), "C0 G0"),
    # R' = -L': parallel but reversed, a cusp (k < 0).
    "cusp": (((-1, -2), (1, 1)), "C0 G0"),
    # R(t) = (5, 5) + t·L'(1): a gap, however well the tangent matches.
    "gap": (((1, 2), (5, 5)), "disjoint"),
}


@pytest.mark.parametrize("name", JOINS)
def test_continuity_of_a_join(name):
    right, expected = JOINS[name]
    assert str(basis.continuity(PARABOLA, right, tolerance=0)) == expected
    assert str(basis.continuity(PARABOLA, right)) == expected


def test_continuity_flags_and_levels():
    join = basis.continuity(PARABOLA, JOINS["reparametrised, k = 2"][0])
    assert (join.c0, join.c1, join.c2, join.g1, join.g2) == (True, False, False, True, True)
    assert (join.parametric, join.geometric) == (0, 2)
    gap = basis.continuity(PARABOLA, JOINS["gap"][0])
    assert (gap.c0, gap.c1, gap.c2, gap.g1, gap.g2) == (False,) * 5
    assert (gap.parametric, gap.geometric) == (-1, -1)


def test_exact_fractions_with_zero_tolerance_are_decided_exactly():
    # The continued parabola, moved by 10⁻³⁰: a gap only exact arithmetic can see.
    nudged = ((0, 0), (0, 1), (1, 2), (1 + F(1, 10**30), 1))
    assert str(basis.continuity(PARABOLA, nudged, tolerance=0)) == "disjoint"
    assert str(basis.continuity(PARABOLA, nudged)) == "C2 G2"


def test_continuity_of_one_dimensional_segments_with_stationary_tangents():
    # L(t) = 2t − t² stops at its end: L(1) = 1, L'(1) = 0, L''(1) = -2.
    stopping = (-1, 2, 0)
    # R(t) = 1 + t² also starts at rest: both tangents zero count as G1 (it is C1).
    assert str(basis.continuity(stopping, (1, 0, 1), tolerance=0)) == "C1 G1"
    # R(t) = 1 + t moves off at once: only one tangent is zero, so no common direction.
    assert str(basis.continuity(stopping, (1, 1), tolerance=0)) == "C0 G0"
    # L(t) = 10⁻¹²·t barely moves: its tangent agrees with zero, so it has no direction either.
    assert str(basis.continuity((1e-12, 0), (1, 1e-12))) == "C0 G0"


def test_agreement_is_relative_for_large_values_and_absolute_near_zero():
    # |a − b| <= tolerance·max(1, |a|, |b|), here between constant segments: one unit in 10¹²
    # agrees, and so does 10⁻¹² with 0, but 10⁻⁸ does not.
    assert basis.continuity((1e12,), (1e12 + 1,)).c0
    assert basis.continuity((0,), (1e-12,)).c0
    assert not basis.continuity((0,), (1e-8,)).c0


def test_float_joins_are_judged_within_the_tolerance():
    g = tuple((float(x), float(y)) for x, y in random_points(5, seed=11))
    segment_a = basis.segment_coefficients(basis.bspline(), g[0:4])
    segment_b = basis.segment_coefficients(basis.bspline(), g[1:5])
    assert str(basis.continuity(segment_a, segment_b)) == "C2 G2"


def test_parallel_float_tangents_are_g1_whatever_their_rounding():
    # |a|²|b|² − (a·b)² computed directly cancels to ~1e-16 relative noise, far above the 1e-18
    # a 1e-9 sine tolerance allows; the classification must not depend on that noise.
    rng = random.Random(3)
    for _ in range(200):
        tangent = (rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5))
        k = rng.uniform(0.01, 10)
        left = (tangent, (0.0, 0.0, 0.0))  # L(t) = t·a, so L(1) = a and L'(1) = a
        right = (scale(k, tangent), tangent)  # R(t) = a + t·k·a
        assert basis.continuity(left, right).g1, (tangent, k)
