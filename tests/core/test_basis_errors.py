"""Bad input: core.basis rejects it with a ValueError whose message names the argument."""

from __future__ import annotations

import re

import pytest

from core import basis

NAN, INF = float("nan"), float("inf")
LINE = ((1, 0), (0, 0))  # the 2-D segment L(t) = (t, 0), for continuity()


def rejects(message):
    """pytest.raises for a ValueError whose message starts with `message`."""
    return pytest.raises(ValueError, match="^" + re.escape(message))


# --- degree -----------------------------------------------------------------------------------

DEGREE_USERS = {
    "bernstein": basis.bernstein,
    "bernstein_matrix": basis.bernstein_matrix,
    "bernstein_functions": lambda degree: basis.bernstein_functions(degree, 0.5),
}


@pytest.mark.parametrize("function", DEGREE_USERS.values(), ids=DEGREE_USERS)
@pytest.mark.parametrize("degree", [-1, 65, 2.5, True, "3", None], ids=repr)
def test_degree_must_be_an_integer_from_0_to_64(function, degree):
    with rejects(f"degree must be an integer in [0, 64], got {degree!r}"):
        function(degree)


# --- tension ----------------------------------------------------------------------------------

TENSION_USERS = {"cardinal": basis.cardinal, "cardinal_to_hermite": basis.cardinal_to_hermite}


@pytest.mark.parametrize("function", TENSION_USERS.values(), ids=TENSION_USERS)
@pytest.mark.parametrize("tension", [NAN, INF, -INF], ids=repr)
def test_tension_must_be_finite(function, tension):
    with rejects(f"tension must be finite, got {tension!r}"):
        function(tension)


@pytest.mark.parametrize("function", TENSION_USERS.values(), ids=TENSION_USERS)
@pytest.mark.parametrize("tension", [1.5, -1.01, 2], ids=repr)
def test_tension_must_be_in_minus_one_to_one(function, tension):
    with rejects(f"tension must be in [-1, 1], got {tension!r}"):
        function(tension)


@pytest.mark.parametrize("function", TENSION_USERS.values(), ids=TENSION_USERS)
@pytest.mark.parametrize("tension", ["x", True, None, 1j], ids=repr)
def test_tension_must_be_a_real_number(function, tension):
    with rejects(f"tension must be a real number, got {tension!r}"):
        function(tension)


# --- t and derivative -------------------------------------------------------------------------

T_USERS = {
    "Basis.functions": lambda t: basis.hermite().functions(t),
    "Basis.evaluate": lambda t: basis.linear().evaluate([0, 1], t),
    "bernstein().functions": lambda t: basis.bernstein(4).functions(t),
    "bernstein_functions": lambda t: basis.bernstein_functions(4, t),
}


@pytest.mark.parametrize("function", T_USERS.values(), ids=T_USERS)
@pytest.mark.parametrize("t", [-0.1, 1.1, 1.5, -1, 2], ids=repr)
def test_t_must_be_in_zero_to_one(function, t):
    with rejects(f"t must be in [0, 1], got {t!r}"):
        function(t)


@pytest.mark.parametrize(
    "function",
    [*T_USERS.values(), lambda t: basis.monomial_row(t, 4)],
    ids=[*T_USERS, "monomial_row"],
)
@pytest.mark.parametrize("t", [NAN, INF], ids=repr)
def test_t_must_be_finite(function, t):
    with rejects(f"t must be finite, got {t!r}"):
        function(t)


@pytest.mark.parametrize("t", ["0.5", True, None], ids=repr)
def test_t_must_be_a_real_number(t):
    with rejects(f"t must be a real number, got {t!r}"):
        basis.bezier().functions(t)


DERIVATIVE_USERS = {
    "Basis.functions": lambda derivative: basis.hermite().functions(0.5, derivative),
    "Basis.evaluate": lambda derivative: basis.linear().evaluate([0, 1], 0.5, derivative),
    "bernstein_functions": lambda derivative: basis.bernstein_functions(3, 0.5, derivative),
    "monomial_row": lambda derivative: basis.monomial_row(0.5, 4, derivative),
}


@pytest.mark.parametrize("function", DERIVATIVE_USERS.values(), ids=DERIVATIVE_USERS)
@pytest.mark.parametrize("derivative", [-1, 1.0, True], ids=repr)
def test_derivative_must_be_a_non_negative_integer(function, derivative):
    with rejects(f"derivative must be an integer >= 0, got {derivative!r}"):
        function(derivative)


# --- matrices ---------------------------------------------------------------------------------


def test_ragged_matrix():
    with rejects("matrix is ragged: row 0 has 2 entries, row 1 has 1"):
        basis.matrix_inverse([[1, 2], [3]])


@pytest.mark.parametrize("matrix", [[], [[]], ()], ids=repr)
def test_empty_matrix(matrix):
    with rejects("matrix must have at least one row and one column"):
        basis.matrix_inverse(matrix)


def test_matrix_that_is_not_a_sequence():
    with rejects("matrix must be a sequence of rows, got 5"):
        basis.matrix_inverse(5)


def test_matrix_rows_that_are_not_sequences():
    with rejects("matrix row must be a sequence of numbers, got 1"):
        basis.matrix_inverse([1, 2])


def test_non_square_matrix_has_no_inverse():
    with rejects("matrix must be square, got 3x4"):
        basis.matrix_inverse([[1, 2, 3, 4]] * 3)


def test_singular_matrix_has_no_inverse():
    with rejects("matrix is singular"):
        basis.matrix_inverse([[1, 2], [2, 4]])  # the second row is twice the first


@pytest.mark.parametrize("entry", ["x", True, None, 1j], ids=repr)
def test_matrix_entry_must_be_a_real_number(entry):
    with rejects(f"matrix[0][1] must be a real number, got {entry!r}"):
        basis.matrix_inverse([[1, entry], [0, 1]])


@pytest.mark.parametrize("entry", [NAN, INF], ids=repr)
def test_matrix_entry_must_be_finite(entry):
    with rejects(f"matrix[1][0] must be finite, got {entry!r}"):
        basis.matrix_inverse([[1, 0], [entry, 1]])


def test_matrix_multiply_ragged_left_factor():
    with rejects("a is ragged"):
        basis.matrix_multiply([[1, 2], [3]], [[1], [2]])


def test_matrix_multiply_non_finite_right_factor():
    with rejects("b[1][0] must be finite"):
        basis.matrix_multiply([[1, 2]], [[1], [NAN]])


def test_matrix_multiply_mismatched_factors():
    with rejects("a has 2 columns but b has 3 rows"):
        basis.matrix_multiply([[1, 2]], [[1], [2], [3]])


def test_geometry_conversion_to_a_singular_matrix():
    # Tension 1 means zero tangents: every such segment is a blend of P2 and P3 alone.
    with rejects("to_matrix is singular"):
        basis.geometry_conversion(basis.M_BEZIER, basis.cardinal(1).matrix)


def test_geometry_conversion_between_sizes():
    with rejects("to_matrix has size 3 but from_matrix has size 4"):
        basis.geometry_conversion(basis.M_BEZIER, basis.M_QUADRATIC)


def test_geometry_conversion_from_a_non_square_matrix():
    with rejects("from_matrix must be square, got 1x2"):
        basis.geometry_conversion([[1, 2]], basis.M_LINEAR)


def test_to_float_of_a_non_numeric_matrix():
    with rejects("matrix[0][0] must be a real number, got 'x'"):
        basis.to_float([["x"]])


@pytest.mark.parametrize("n", [0, -1, 2.0, True], ids=repr)
def test_identity_size(n):
    with rejects(f"n must be an integer >= 1, got {n!r}"):
        basis.identity(n)


def test_basis_with_a_non_square_matrix():
    with rejects("matrix must be square, got 1x2"):
        basis.Basis("Bad", [[1, 2]], ("P1", "P2"))


def test_basis_with_too_few_geometry_labels():
    with rejects("geometry must have 2 labels, got 1"):
        basis.Basis("Bad", basis.M_LINEAR, ("P1",))


# --- constraints and monomial rows ------------------------------------------------------------


def test_constraints_of_the_wrong_count():
    with rejects("constraints must have size = 3 entries, got 2"):
        basis.constraint_matrix([(0, 0), (1, 0)], 3)


def test_constraints_that_are_not_a_sequence():
    with rejects("constraints must be a sequence of (t, derivative) pairs, got 3"):
        basis.constraint_matrix(3, 1)


def test_constraint_that_is_not_a_pair():
    with rejects("constraints[1] must be a (t, derivative) pair, got (1,)"):
        basis.constraint_matrix([(0, 0), (1,)], 2)


def test_constraint_parameter_must_be_finite():
    with rejects("constraints[1] t must be finite, got nan"):
        basis.constraint_matrix([(0, 0), (NAN, 0)], 2)


def test_constraint_derivative_must_be_a_non_negative_integer():
    with rejects("constraints[0] derivative must be an integer >= 0, got -1"):
        basis.constraint_matrix([(0, -1)], 1)


SIZE_USERS = {
    "constraint_matrix": lambda size: basis.constraint_matrix([], size),
    "monomial_row": lambda size: basis.monomial_row(0.5, size),
}


@pytest.mark.parametrize("function", SIZE_USERS.values(), ids=SIZE_USERS)
@pytest.mark.parametrize("size", [0, 66, 2.0, True], ids=repr)
def test_size_must_be_an_integer_from_1_to_65(function, size):
    with rejects(f"size must be an integer in [1, 65], got {size!r}"):
        function(size)


# --- geometry ---------------------------------------------------------------------------------


def test_evaluate_with_too_few_geometry_entries():
    with rejects("geometry must have 4 entries, got 3"):
        basis.hermite().evaluate([0, 1, 2], 0.5)


def test_segment_coefficients_with_too_many_geometry_entries():
    with rejects("geometry must have 4 entries, got 5"):
        basis.segment_coefficients(basis.bezier(), [0, 1, 2, 3, 4])


def test_segment_coefficients_with_a_ragged_matrix():
    with rejects("basis_or_matrix is ragged"):
        basis.segment_coefficients([[1, 2], [3]], [0, 1])


def test_geometry_entry_must_be_finite():
    with rejects("geometry[1] must be finite, got nan"):
        basis.linear().evaluate([0, NAN], 0.5)


def test_geometry_component_must_be_a_real_number():
    with rejects("geometry[1][0] must be a real number, got 'x'"):
        basis.linear().evaluate([(0, 0), ("x", 1)], 0.5)


def test_geometry_must_not_mix_numbers_and_vectors():
    with rejects("geometry mixes numbers and vectors: geometry[1] is (1, 2)"):
        basis.linear().evaluate([0, (1, 2)], 0.5)


def test_geometry_vectors_must_share_one_length():
    with rejects("geometry entries must be vectors of one nonzero length, got [2, 3]"):
        basis.linear().evaluate([(0, 0), (1, 1, 1)], 0.5)


def test_geometry_vectors_must_not_be_empty():
    with rejects("geometry entries must be vectors of one nonzero length, got [0]"):
        basis.linear().evaluate([(), ()], 0.5)


# --- continuity -------------------------------------------------------------------------------


def test_continuity_of_segments_in_different_dimensions():
    with rejects("right has dimension 3, left has 2"):
        basis.continuity(LINE, ((1, 0, 0), (1, 0, 0)))


def test_continuity_of_an_empty_left_segment():
    with rejects("left must not be empty"):
        basis.continuity((), LINE)


def test_continuity_of_an_empty_right_segment():
    with rejects("right must not be empty"):
        basis.continuity(LINE, [])


def test_continuity_of_a_non_finite_vector_coefficient():
    with rejects("left[1][0] must be finite, got inf"):
        basis.continuity(((1, 0), (INF, 0)), LINE)


def test_continuity_of_a_non_finite_number_coefficient():
    with rejects("right[0] must be finite, got nan"):
        basis.continuity((1, 0), (NAN, 1))


def test_continuity_of_a_ragged_segment():
    with rejects("right entries must be vectors of one nonzero length, got [1, 2]"):
        basis.continuity(LINE, ((1, 0), (1,)))


@pytest.mark.parametrize("tolerance", [-1e-9, -1], ids=repr)
def test_continuity_tolerance_must_not_be_negative(tolerance):
    with rejects(f"tolerance must be >= 0, got {tolerance!r}"):
        basis.continuity(LINE, LINE, tolerance)


@pytest.mark.parametrize("tolerance", [NAN, INF], ids=repr)
def test_continuity_tolerance_must_be_finite(tolerance):
    with rejects(f"tolerance must be finite, got {tolerance!r}"):
        basis.continuity(LINE, LINE, tolerance)


def test_continuity_tolerance_must_be_a_number():
    with rejects("tolerance must be a real number, got True"):
        basis.continuity(LINE, LINE, True)
