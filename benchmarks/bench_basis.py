"""Basis-evaluation throughput: the pure-Python basis module against numpy on the same maths.

The pure module is what Blender-free code and exact work use; numpy is the floor the vectorised
core layers (interpolation, FFD) build on.  Both evaluate every basis function at the same t.
"""

from __future__ import annotations

import numpy as np

from core import basis
from timing import median_seconds, print_ratio

SAMPLES = 100_000
BERNSTEIN_DEGREE = 8


def _numpy_bernstein(degree: int, t: np.ndarray) -> np.ndarray:
    """All B_{i,degree}(t), by the same triangular recurrence as the pure module, vectorised over t."""
    values = np.zeros((degree + 1, t.size))
    values[0] = 1.0
    one_minus_t = 1.0 - t
    for k in range(1, degree + 1):
        values[1 : k + 1] = one_minus_t * values[1 : k + 1] + t * values[0:k]
        values[0] *= one_minus_t
    return values


def run() -> None:
    print(f"basis evaluation, {SAMPLES:,} parameter values, median of 7")
    ts = [index / (SAMPLES - 1) for index in range(SAMPLES)]
    t = np.array(ts)

    bspline = basis.bspline()
    matrix = np.array(basis.to_float(bspline.matrix))
    numpy_seconds = median_seconds(lambda: np.stack((t * t * t, t * t, t, np.ones_like(t)), axis=1) @ matrix)
    python_seconds = median_seconds(lambda: [bspline.functions(value) for value in ts])
    print_ratio("cubic B-spline, numpy T @ M", numpy_seconds, "numpy", numpy_seconds)
    print_ratio("cubic B-spline, pure Python Basis.functions", python_seconds, "numpy", numpy_seconds)

    numpy_seconds = median_seconds(lambda: _numpy_bernstein(BERNSTEIN_DEGREE, t))
    python_seconds = median_seconds(lambda: [basis.bernstein_functions(BERNSTEIN_DEGREE, value) for value in ts])
    print_ratio(f"Bernstein degree {BERNSTEIN_DEGREE}, numpy recurrence", numpy_seconds, "numpy", numpy_seconds)
    print_ratio(f"Bernstein degree {BERNSTEIN_DEGREE}, pure Python", python_seconds, "numpy", numpy_seconds)
