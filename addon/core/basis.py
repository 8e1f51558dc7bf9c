"""Basis matrices and basis functions of polynomial curve segments, in exact rational arithmetic.

A segment is x(t) = T · M · G, the lecture notes' convention: T = [t^n, ..., t, 1] is the monomial
row (highest power first), M the (n+1)×(n+1) basis matrix whose rows follow T and whose columns
follow the geometry vector G (points, tangents or control points). Interpolating families come
from their constraints as M = B⁻¹, where each row of B is T or a derivative of T at a parameter
value; Bézier and cardinal (Catmull-Rom) cubics are M = M_H · C, with C converting their geometry
to Hermite geometry; the uniform B-spline is solved for from its C2 and partition-of-unity
conditions. Every basis matrix is derived here, exactly, with Fractions; only the Bézier-to-Hermite
conversion, a definition, is typed in.

Evaluating through the power basis loses float precision as the degree grows (at degree 64, T·M
in floats is off by ~5e-5), so Bernstein functions are evaluated with de Casteljau's triangle.

Standard library only: this module must import without bpy, mathutils or numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from numbers import Integral, Rational, Real
from typing import Any, Sequence, Union

Number = Union[Fraction, float]
RealLike = Union[int, float, Fraction]
Matrix = tuple[tuple[Fraction, ...], ...]
MatrixLike = Sequence[Sequence[RealLike]]
Point = Union[Number, tuple[Number, ...]]
PointLike = Union[RealLike, Sequence[RealLike]]
_Vectors = tuple[tuple[Number, ...], ...]

#: Highest Bernstein degree (and largest polynomial size minus one) accepted, so exact work,
#: n² to n³ operations on ever longer integers, stays bounded. 64 is far beyond any curve (cubic)
#: or FFD lattice (a handful of points per axis) in use, and a mistyped degree cannot stall Blender.
MAX_DEGREE = 64


# --- boundary validation ----------------------------------------------------------------------


def _real(value: object, name: str) -> Number:
    # Rationals stay exact and everything else becomes a float, so a result is exact exactly
    # when the caller's input was.
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    if isinstance(value, Rational):
        return Fraction(value.numerator, value.denominator)
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return number


def _integer(value: object, name: str, low: int, high: int | None = None) -> int:
    if (
        isinstance(value, bool)
        or not isinstance(value, Integral)
        or value < low
        or (high is not None and value > high)
    ):
        bounds = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise ValueError(f"{name} must be an integer {bounds}, got {value!r}")
    return int(value)


def _parameter(t: object) -> Number:
    value = _real(t, "t")
    if not 0 <= value <= 1:
        raise ValueError(f"t must be in [0, 1], got {t!r}")
    return value


def _items(value: Any, name: str, what: str) -> tuple[Any, ...]:
    try:
        return tuple(value)
    except TypeError:
        raise ValueError(f"{name} must be a sequence of {what}, got {value!r}") from None


def _matrix(value: object, name: str) -> Matrix:
    rows = tuple(_items(row, f"{name} row", "numbers") for row in _items(value, name, "rows"))
    if not rows or not rows[0]:
        raise ValueError(f"{name} must have at least one row and one column, got {value!r}")
    for index, row in enumerate(rows):
        if len(row) != len(rows[0]):
            raise ValueError(
                f"{name} is ragged: row 0 has {len(rows[0])} entries, row {index} has {len(row)}"
            )
    return tuple(
        tuple(Fraction(_real(entry, f"{name}[{i}][{j}]")) for j, entry in enumerate(row))
        for i, row in enumerate(rows)
    )


def _square(value: object, name: str) -> Matrix:
    matrix = _matrix(value, name)
    if len(matrix) != len(matrix[0]):
        raise ValueError(f"{name} must be square, got {len(matrix)}x{len(matrix[0])}")
    return matrix


def _points(values: object, name: str, count: int | None = None) -> tuple[_Vectors, bool]:
    """Validate numbers or equal-length vectors; return them as vectors, and whether numbers."""
    items = _items(values, name, "numbers or of equal-length vectors")
    if not items:
        raise ValueError(f"{name} must not be empty")
    if count is not None and len(items) != count:
        raise ValueError(f"{name} must have {count} entries, got {len(items)}")
    numbers = [isinstance(item, Real) for item in items]
    if all(numbers):
        return tuple((_real(item, f"{name}[{i}]"),) for i, item in enumerate(items)), True
    if any(numbers):
        first = numbers.index(False)
        raise ValueError(f"{name} mixes numbers and vectors: {name}[{first}] is {items[first]!r}")
    vectors = tuple(
        tuple(
            _real(x, f"{name}[{i}][{j}]")
            for j, x in enumerate(_items(item, f"{name}[{i}]", "numbers"))
        )
        for i, item in enumerate(items)
    )
    lengths = sorted({len(vector) for vector in vectors})
    if len(lengths) != 1 or lengths[0] == 0:
        raise ValueError(f"{name} entries must be vectors of one nonzero length, got {lengths}")
    return vectors, False


def _tension(tension: object) -> Fraction:
    value = Fraction(_real(tension, "tension"))
    if not -1 <= value <= 1:
        raise ValueError(f"tension must be in [-1, 1], got {tension!r}")
    return value


# --- exact linear algebra ---------------------------------------------------------------------


def _fractions(rows: Sequence[Sequence[RealLike]]) -> Matrix:
    return tuple(tuple(Fraction(entry) for entry in row) for row in rows)


def _product(a: Matrix, b: Matrix) -> Matrix:
    return tuple(tuple(sum(x * y for x, y in zip(row, column)) for column in zip(*b)) for row in a)


def _row_reduce(rows: list[list[Fraction]], columns: int) -> int:
    """Reduce rows in place to reduced row echelon form on their first columns; return the rank."""
    rank = 0
    for column in range(columns):
        # Exact arithmetic needs no partial pivoting: any nonzero pivot is as good as the largest.
        pivot = next((index for index in range(rank, len(rows)) if rows[index][column]), None)
        if pivot is None:
            continue
        rows[rank], rows[pivot] = rows[pivot], rows[rank]
        lead = rows[rank][column]
        rows[rank] = [entry / lead for entry in rows[rank]]
        for index, row in enumerate(rows):
            factor = row[column]
            if index != rank and factor:
                rows[index] = [entry - factor * top for entry, top in zip(row, rows[rank])]
        rank += 1
    return rank


def _inverse(matrix: Matrix, name: str) -> Matrix:
    size = len(matrix)
    rows = [list(row) + list(unit) for row, unit in zip(matrix, _identity(size))]
    if _row_reduce(rows, size) < size:
        raise ValueError(f"{name} is singular")
    return tuple(tuple(row[size:]) for row in rows)


def _solve(
    equations: Sequence[Sequence[Fraction]], rhs: Sequence[Fraction]
) -> tuple[Fraction, ...]:
    """The unique solution of an exact, possibly overdetermined, linear system, or ValueError."""
    unknowns = len(equations[0])
    rows = [list(equation) + [value] for equation, value in zip(equations, rhs)]
    rank = _row_reduce(rows, unknowns)
    if rank < unknowns:
        raise ValueError(f"linear system is underdetermined: rank {rank} of {unknowns}")
    if any(row[unknowns] for row in rows[rank:]):
        raise ValueError("linear system is inconsistent")
    return tuple(row[unknowns] for row in rows[:unknowns])


def _identity(size: int) -> Matrix:
    return tuple(tuple(Fraction(int(i == j)) for j in range(size)) for i in range(size))


def identity(n: int) -> Matrix:
    """The n×n identity matrix I of Fractions (n >= 1)."""
    return _identity(_integer(n, "n", 1))


def matrix_multiply(a: MatrixLike, b: MatrixLike) -> Matrix:
    """The exact product C = A·B, c_ij = Σ_k a_ik·b_kj; A's column count must equal B's row count.

    Entries may be ints, Fractions or finite floats (converted exactly with Fraction(x)).
    """
    left, right = _matrix(a, "a"), _matrix(b, "b")
    if len(left[0]) != len(right):
        raise ValueError(f"a has {len(left[0])} columns but b has {len(right)} rows")
    return _product(left, right)


def matrix_inverse(matrix: MatrixLike) -> Matrix:
    """The exact inverse M⁻¹ of a square, nonsingular matrix, by Gauss–Jordan elimination of [M | I]
    on Fractions, so M·M⁻¹ = I holds exactly. Floats are converted exactly with Fraction(x)."""
    return _inverse(_square(matrix, "matrix"), "matrix")


def to_float(matrix: MatrixLike) -> tuple[tuple[float, ...], ...]:
    """The matrix with every entry rounded to the nearest float, for numpy consumers elsewhere."""
    return tuple(tuple(float(entry) for entry in row) for row in _matrix(matrix, "matrix"))


# --- monomial rows and constraints ------------------------------------------------------------


def _power_row(t: Number, size: int, derivative: int) -> tuple[Number, ...]:
    zero = type(t)(0)
    return tuple(
        math.perm(power, derivative) * t ** (power - derivative) if power >= derivative else zero
        for power in range(size - 1, -1, -1)
    )


def monomial_row(t: RealLike, size: int, derivative: int = 0) -> tuple[Number, ...]:
    """The row T^(k)(t) = d^k/dt^k [t^(size-1), ..., t, 1]: the entry for power p is
    p!/(p−k)!·t^(p−k), and 0 when k > p. t may be any finite real (constraints may lie outside
    [0, 1]); rational t gives Fractions, float t floats. size is in [1, MAX_DEGREE + 1]."""
    return _power_row(
        _real(t, "t"),
        _integer(size, "size", 1, MAX_DEGREE + 1),
        _integer(derivative, "derivative", 0),
    )


def constraint_matrix(constraints: Sequence[tuple[RealLike, int]], size: int) -> Matrix:
    """The notes' B for G = B·A: constraint i = (t_i, k_i) says "x^(k_i)(t_i) is geometry entry i",
    so row i is monomial_row(t_i, size, k_i) and the basis matrix is M = B⁻¹. Exactly `size`
    constraints are needed; each t_i is any finite real, taken exactly."""
    size = _integer(size, "size", 1, MAX_DEGREE + 1)
    pairs = _items(constraints, "constraints", "(t, derivative) pairs")
    if len(pairs) != size:
        raise ValueError(f"constraints must have size = {size} entries, got {len(pairs)}")
    rows = []
    for index, pair in enumerate(pairs):
        name = f"constraints[{index}]"
        try:
            t, order = pair
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a (t, derivative) pair, got {pair!r}") from None
        exact_t = Fraction(_real(t, f"{name} t"))
        rows.append(_power_row(exact_t, size, _integer(order, f"{name} derivative", 0)))
    return tuple(rows)


# --- the basis matrices -----------------------------------------------------------------------


def _derive_bspline_matrix() -> Matrix:
    """Solve for the uniform cubic B-spline matrix from the properties that define it.

    The 16 unknowns are M's entries, m[r][c] at index 4r + c. Segment A weights g1..g4 with M's
    columns 0..3 and segment B weights g2..g5 the same way, so g_j (j = 0..4 here) has column j in
    A and column j − 1 in B. Requiring x_A^(d)(1) = x_B^(d)(0), d = 0, 1, 2, for every choice of
    control points equates each g_j's coefficient on both sides: 15 homogeneous equations. They
    fix M up to a scale, which partition of unity (T·M·[1 1 1 1]ᵀ = 1) sets: 4 more equations.
    """
    size = 4
    equations: list[list[Fraction]] = []
    rhs: list[Fraction] = []
    for derivative in range(3):
        end_of_a = _power_row(Fraction(1), size, derivative)
        start_of_b = _power_row(Fraction(0), size, derivative)
        for point in range(size + 1):
            equation = [Fraction(0)] * size * size
            for row in range(size):
                if point < size:
                    equation[size * row + point] += end_of_a[row]
                if point > 0:
                    equation[size * row + point - 1] -= start_of_b[row]
            equations.append(equation)
            rhs.append(Fraction(0))
    # The row sums of M are the power coefficients of the constant 1: (0, 0, 0, 1).
    for row in range(size):
        equations.append([Fraction(int(index // size == row)) for index in range(size * size)])
        rhs.append(Fraction(int(row == size - 1)))
    solution = _solve(equations, rhs)
    return tuple(solution[size * row : size * row + size] for row in range(size))


def _geometry_conversion(source: Matrix, target: Matrix) -> Matrix:
    return _product(_inverse(target, "to_matrix"), source)


def geometry_conversion(from_matrix: MatrixLike, to_matrix: MatrixLike) -> Matrix:
    """The matrix C with G_to = C·G_from describing the same segment in another family, i.e.
    T·M_to·G_to = T·M_from·G_from for all t: C = M_to⁻¹·M_from. Both matrices must be square and
    of one size, and to_matrix invertible."""
    source, target = _square(from_matrix, "from_matrix"), _square(to_matrix, "to_matrix")
    if len(source) != len(target):
        raise ValueError(f"to_matrix has size {len(target)} but from_matrix has size {len(source)}")
    return _geometry_conversion(source, target)


def cardinal_to_hermite(tension: RealLike) -> Matrix:
    """The C with G_H = C·(P1, P2, P3, P4) for a cardinal segment from P2 to P3: x(0) = P2,
    x(1) = P3, x'(0) = s(P3 − P1), x'(1) = s(P4 − P2) with s = (1 − τ)/2. τ is a finite real in
    [-1, 1], taken exactly: 0 is Catmull-Rom, 1 gives zero tangents, −1 doubles Catmull-Rom's."""
    s = (1 - _tension(tension)) / 2
    return _fractions(((0, 1, 0, 0), (0, 0, 1, 0), (-s, 0, s, 0), (0, -s, 0, s)))


#: Two-point linear, from x(0) = P1, x(1) = P2: M = B⁻¹ = [[-1, 1], [1, 0]], x = (1−t)P1 + tP2.
M_LINEAR = _inverse(constraint_matrix(((0, 0), (1, 0)), 2), "matrix")

#: Three-point quadratic through x(0) = P1, x(½) = P2, x(1) = P3: M = B⁻¹.
M_QUADRATIC = _inverse(constraint_matrix(((0, 0), (Fraction(1, 2), 0), (1, 0)), 3), "matrix")

#: Cubic Hermite, from x(0) = P1, x(1) = P2, x'(0) = P1', x'(1) = P2': M_H = B⁻¹.
M_HERMITE = _inverse(constraint_matrix(((0, 0), (1, 0), (0, 1), (1, 1)), 4), "matrix")

#: Bézier to Hermite geometry, by definition: X'(0) = 3(X2 − X1), X'(1) = 3(X4 − X3).
BEZIER_TO_HERMITE = _fractions(((1, 0, 0, 0), (0, 0, 0, 1), (-3, 3, 0, 0), (0, 0, -3, 3)))

#: Cubic Bézier: M_Bez = M_H · BEZIER_TO_HERMITE (the degree-3 Bernstein polynomials).
M_BEZIER = _product(M_HERMITE, BEZIER_TO_HERMITE)

#: Catmull-Rom to Hermite geometry: cardinal_to_hermite(0), tangents (P_{k+1} − P_{k−1})/2.
CATMULL_ROM_TO_HERMITE = cardinal_to_hermite(0)

#: Catmull-Rom: M_CR = M_H · CATMULL_ROM_TO_HERMITE.
M_CATMULL_ROM = _product(M_HERMITE, CATMULL_ROM_TO_HERMITE)

#: Uniform cubic B-spline, solved for from C2 joins and partition of unity (see above).
M_BSPLINE = _derive_bspline_matrix()

#: B-spline control points to the Bézier control points of the same segment: M_Bez⁻¹ · M_BS.
BSPLINE_TO_BEZIER = _geometry_conversion(M_BSPLINE, M_BEZIER)


def bernstein_matrix(degree: int) -> Matrix:
    """The power-basis matrix of the degree-n Bernstein polynomials: column i holds the coefficients
    of b_i(t) = C(n,i)·(1−t)^(n−i)·t^i, rows t^n..1. By the binomial theorem the entry in the row
    of t^p is C(n,i)·C(n−i, p−i)·(−1)^(p−i) for p >= i, else 0. Degree 3 gives M_BEZIER. degree is
    an int in [0, MAX_DEGREE]; evaluate high degrees with bernstein_functions, not through this."""
    n = _integer(degree, "degree", 0, MAX_DEGREE)
    return tuple(
        tuple(
            Fraction((-1) ** (p - i) * math.comb(n, i) * math.comb(n - i, p - i) if p >= i else 0)
            for i in range(n + 1)
        )
        for p in range(n, -1, -1)
    )


def bernstein_functions(degree: int, t: RealLike, derivative: int = 0) -> tuple[Number, ...]:
    """The k-th derivatives of b_{0,n}(t), ..., b_{n,n}(t) by de Casteljau's triangle: from
    B_{0,0} = 1, B_{i,m} = (1−t)·B_{i,m−1} + t·B_{i−1,m−1} up to m = n − k, then k times
    dB_{i,m} = m·(B_{i−1,m−1} − B_{i,m−1}), terms with i outside [0, m−1] being 0. Only convex
    combinations and differences, never the power basis, so floats stay accurate at any degree;
    rational t gives exact Fractions. t is in [0, 1], degree in [0, MAX_DEGREE], derivative >= 0."""
    n = _integer(degree, "degree", 0, MAX_DEGREE)
    t = _parameter(t)
    k = _integer(derivative, "derivative", 0)
    zero = type(t)(0)
    if k > n:
        return (zero,) * (n + 1)
    # Each step pairs B_{i,m-1} ("same") with B_{i-1,m-1} ("previous"), zero past either end.
    values: tuple[Number, ...] = (type(t)(1),)
    for _ in range(n - k):
        pairs = zip(values + (zero,), (zero,) + values)
        values = tuple((1 - t) * same + t * previous for same, previous in pairs)
    for m in range(n - k + 1, n + 1):
        pairs = zip(values + (zero,), (zero,) + values)
        values = tuple(m * (previous - same) for same, previous in pairs)
    return values


# --- basis families ---------------------------------------------------------------------------


def _combine(weights: Sequence[Number], vectors: _Vectors) -> tuple[Number, ...]:
    return tuple(sum(w * value for w, value in zip(weights, axis)) for axis in zip(*vectors))


@dataclass(frozen=True)
class Basis:
    """A family of polynomial segments x(t) = T·M·G on t in [0, 1]: `name` in the user's words, the
    exact square basis `matrix` M (rows follow T = [t^n, ..., 1], columns follow G) and
    `geometry`, one label per entry of G, e.g. ("P1", "P2", "P1'", "P2'"). Construction validates
    the matrix and stores it as Fractions."""

    name: str
    matrix: Matrix = field(repr=False)
    geometry: tuple[str, ...]
    _float_matrix: tuple[tuple[float, ...], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        matrix = _square(self.matrix, "matrix")
        labels = tuple(str(label) for label in _items(self.geometry, "geometry", "labels"))
        if len(labels) != len(matrix):
            raise ValueError(f"geometry must have {len(matrix)} labels, got {len(labels)}")
        object.__setattr__(self, "matrix", matrix)
        object.__setattr__(self, "geometry", labels)
        # Float t is evaluated against float entries: mixing floats into Fraction arithmetic is
        # correct but about ten times slower.
        object.__setattr__(self, "_float_matrix", to_float(matrix))

    @property
    def degree(self) -> int:
        """The polynomial degree n of the segments: M is (n+1)×(n+1)."""
        return len(self.matrix) - 1

    def functions(self, t: RealLike, derivative: int = 0) -> tuple[Number, ...]:
        """The basis functions (b_1(t), ..., b_m(t)) = T^(k)(t)·M, their k-th derivatives when
        derivative = k > 0. t is a finite real in [0, 1]: rational t gives exact Fractions, float
        t floats."""
        t = _parameter(t)
        row = _power_row(t, len(self.matrix), _integer(derivative, "derivative", 0))
        matrix = self._float_matrix if isinstance(t, float) else self.matrix
        return tuple(sum(x * m for x, m in zip(row, column)) for column in zip(*matrix))

    def evaluate(self, geometry: Sequence[PointLike], t: RealLike, derivative: int = 0) -> Point:
        """The point x^(k)(t) = Σ b_i^(k)(t)·g_i of the segment with geometry (g_1, ..., g_m): all
        numbers (the result is a number) or all vectors of one length (the result is a tuple)."""
        vectors, numbers = _points(geometry, "geometry", len(self.geometry))
        value = _combine(self.functions(t, derivative), vectors)
        return value[0] if numbers else value


class _BernsteinBasis(Basis):
    """A Bernstein basis, evaluated by de Casteljau's triangle rather than through its matrix."""

    def functions(self, t: RealLike, derivative: int = 0) -> tuple[Number, ...]:
        """The Bernstein functions (or k-th derivatives) at t: see bernstein_functions."""
        return bernstein_functions(self.degree, t, derivative)


def linear() -> Basis:
    """Two-point linear segment x(t) = (1 − t)·P1 + t·P2 (M_LINEAR)."""
    return Basis("Linear", M_LINEAR, ("P1", "P2"))


def quadratic() -> Basis:
    """Three-point quadratic through P1, P2, P3 at t = 0, ½, 1 (M_QUADRATIC)."""
    return Basis("Quadratic", M_QUADRATIC, ("P1", "P2", "P3"))


def hermite() -> Basis:
    """Cubic Hermite segment from P1 to P2 with end tangents P1', P2' (M_HERMITE)."""
    return Basis("Cubic Hermite", M_HERMITE, ("P1", "P2", "P1'", "P2'"))


def bezier() -> Basis:
    """Cubic Bézier segment from P1 to P4 with inner control points P2, P3 (M_BEZIER)."""
    return Basis("Cubic Bézier", M_BEZIER, ("P1", "P2", "P3", "P4"))


def cardinal(tension: RealLike) -> Basis:
    """Cardinal segment from P2 to P3 with tangents (1 − τ)/2·(P_{k+1} − P_{k−1}): M_H ·
    cardinal_to_hermite(τ), τ a finite real in [-1, 1]."""
    exact = _tension(tension)
    name = f"Cardinal (tension {float(exact):g})"
    return Basis(name, _product(M_HERMITE, cardinal_to_hermite(exact)), ("P1", "P2", "P3", "P4"))


def catmull_rom() -> Basis:
    """Catmull-Rom segment from P2 to P3, the cardinal of tension 0 (M_CATMULL_ROM)."""
    return Basis("Catmull-Rom", M_CATMULL_ROM, ("P1", "P2", "P3", "P4"))


def bspline() -> Basis:
    """Uniform cubic B-spline segment of control points P1..P4: C2, approximating (M_BSPLINE)."""
    return Basis("Cubic B-spline", M_BSPLINE, ("P1", "P2", "P3", "P4"))


def bernstein(degree: int) -> Basis:
    """Bernstein basis b_i(t) = C(n,i)·(1−t)^(n−i)·t^i of degree n in [0, MAX_DEGREE] (the FFD
    basis); its functions() use de Casteljau's triangle, so floats stay accurate at high degree."""
    n = _integer(degree, "degree", 0, MAX_DEGREE)
    labels = tuple(f"P{i}" for i in range(n + 1))
    return _BernsteinBasis(f"Bernstein degree {n}", bernstein_matrix(n), labels)


def families() -> tuple[Basis, ...]:
    """The standard families, in this order: linear, quadratic, Hermite, Bézier, Catmull-Rom and
    B-spline (as used by the demo plot)."""
    return (linear(), quadratic(), hermite(), bezier(), catmull_rom(), bspline())


def segment_coefficients(
    basis_or_matrix: Basis | MatrixLike, geometry: Sequence[PointLike]
) -> tuple[Point, ...]:
    """The power coefficients A = M·G of one segment, highest power first, so x(t) = T·A: numbers
    for numeric geometry, one vector per coefficient for vector geometry (continuity()'s input).
    geometry needs one entry per column of M."""
    if isinstance(basis_or_matrix, Basis):
        matrix = basis_or_matrix.matrix
    else:
        matrix = _matrix(basis_or_matrix, "basis_or_matrix")
    vectors, numbers = _points(geometry, "geometry", len(matrix[0]))
    rows = tuple(_combine(row, vectors) for row in matrix)
    return tuple(row[0] for row in rows) if numbers else rows


# --- continuity at a join ---------------------------------------------------------------------


@dataclass(frozen=True)
class Continuity:
    """How a segment L ending at t = 1 joins a segment R starting at t = 0. c0: positions agree;
    c1, c2: also the first, second derivatives. g1: C1, or C0 and R'(0) = k·L'(1) with k > 0 and
    neither tangent zero (both zero is C1; exactly one zero is not G1); g2: C2, or G1 with nonzero
    tangents and R''(0) − k²·L''(1) parallel to L'(1) (equal curvature vectors). So C_n ⇒ G_n."""

    c0: bool
    c1: bool
    c2: bool
    g1: bool
    g2: bool

    @property
    def parametric(self) -> int:
        """The highest n with C_n (0 to 2), or −1 when the segments do not meet."""
        return 2 if self.c2 else 1 if self.c1 else 0 if self.c0 else -1

    @property
    def geometric(self) -> int:
        """The highest n with G_n (0 to 2), or −1 when the segments do not meet."""
        return 2 if self.g2 else 1 if self.g1 else 0 if self.c0 else -1

    def __str__(self) -> str:
        return f"C{self.parametric} G{self.geometric}" if self.c0 else "disjoint"


def _derivatives(vectors: _Vectors, t: Fraction) -> list[tuple[Number, ...]]:
    return [_combine(_power_row(t, len(vectors), order), vectors) for order in range(3)]


def _dot(a: Sequence[Number], b: Sequence[Number]) -> Number:
    return sum(x * y for x, y in zip(a, b))


def _cross_squared(a: Sequence[Number], b: Sequence[Number]) -> Number:
    # |a|²|b|² − (a·b)² by Lagrange's identity, as a sum of squared 2×2 minors: equal in exact
    # arithmetic, but free of the cancellation that swamps a 1e-9 sine tolerance in floats.
    size = len(a)
    return sum((a[i] * b[j] - a[j] * b[i]) ** 2 for i in range(size) for j in range(i + 1, size))


def _agree(a: Sequence[Number], b: Sequence[Number], tolerance: Number) -> bool:
    # Squared norms throughout: no square root, so Fractions with tolerance 0 are decided exactly.
    difference = [x - y for x, y in zip(a, b)]
    return _dot(difference, difference) <= tolerance**2 * max(1, _dot(a, a), _dot(b, b))


def _same_direction(a: Sequence[Number], b: Sequence[Number], tolerance: Number) -> bool:
    # b = k·a with k > 0, up to an angle whose sine is at most the tolerance.
    return _dot(a, b) > 0 and _cross_squared(a, b) <= tolerance**2 * _dot(a, a) * _dot(b, b)


def _same_curvature(
    tangent: Sequence[Number],
    second: Sequence[Number],
    right_tangent: Sequence[Number],
    right_second: Sequence[Number],
    tolerance: Number,
) -> bool:
    # For R(s) = L(φ(s)): R' = φ'·L' and R'' = φ'²·L'' + φ''·L', so the curvature vectors agree
    # when R'' − k²·L'' (k = φ') has no part across L'; that part is judged at the scale of the
    # second derivatives, since it may be pure rounding noise.
    k = _dot(tangent, right_tangent) / _dot(tangent, tangent)
    scaled = [k * k * x for x in second]
    excess = [r - s for r, s in zip(right_second, scaled)]
    scale = max(1, _dot(right_second, right_second), _dot(scaled, scaled))
    return _cross_squared(tangent, excess) <= tolerance**2 * _dot(tangent, tangent) * scale


def continuity(
    left: Sequence[PointLike], right: Sequence[PointLike], tolerance: RealLike = 1e-9
) -> Continuity:
    """Classify the join of segment `left` at t = 1 with segment `right` at t = 0 (see Continuity).
    Each is given by its power coefficients, highest first: numbers (1-D) or equal-length vectors
    (n-D, e.g. (time, value) of an F-curve segment); degrees may differ. Values a, b agree when
    |a − b| <= tolerance·max(1, |a|, |b|) and directions when the sine of their angle is at most
    tolerance; tolerance >= 0, and 0 decides Fraction inputs exactly."""
    left_vectors, _ = _points(left, "left")
    right_vectors, _ = _points(right, "right")
    dimension = len(left_vectors[0])
    if len(right_vectors[0]) != dimension:
        raise ValueError(f"right has dimension {len(right_vectors[0])}, left has {dimension}")
    bound = _real(tolerance, "tolerance")
    if bound < 0:
        raise ValueError(f"tolerance must be >= 0, got {tolerance!r}")
    end, start = _derivatives(left_vectors, Fraction(1)), _derivatives(right_vectors, Fraction(0))
    c0 = _agree(end[0], start[0], bound)
    c1 = c0 and _agree(end[1], start[1], bound)
    c2 = c1 and _agree(end[2], start[2], bound)
    # A tangent that agrees with zero has no direction: G1 and G2 then need C1 and C2.
    origin = (0,) * dimension
    regular = not _agree(end[1], origin, bound) and not _agree(start[1], origin, bound)
    g1 = c1 or (c0 and regular and _same_direction(end[1], start[1], bound))
    g2 = c2 or (g1 and regular and _same_curvature(end[1], end[2], start[1], start[2], bound))
    return Continuity(c0=c0, c1=c1, c2=c2, g1=g1, g2=g2)
