"""How F-modifier settings measured in frames follow a retime.

A retime moves an F-curve's keys, but Blender's F-modifiers (Noise, Stepped, Generator, ...) keep
settings of their own in frames: a noise's scale and offset, a stepping's step, a generator's
polynomial in the frame. Under an affine time map A(t) = k·t + c each has an exact image, the
setting for which the modifier at A(t) gives what it gave at t:

- a frame x (a restricted range's ends, a limit, an envelope point, a stepping's start) goes to
  A(x), and a length L (a step, a noise's scale, a blend) to k·L;
- a function of k·t + φ (Function Generator: phase multiplier m, phase offset φ) gets m/k and
  φ − m·c/k;
- a polynomial p(t) (Generator) becomes p((t′ − c)/k), expanded or factor by factor.

Other maps bend time within a curve, which no modifier setting can follow: `affine_fit` gives the
affine map through f at the curve's first and last keys (f itself when f is affine), and frames
still go through f. numpy only; never bpy.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .timing import TimeMap


def affine_fit(time_map: TimeMap, frames: npt.ArrayLike) -> tuple[float, float]:
    """``(k, c)`` of the affine map A(t) = k·t + c equal to f at the first and last of ``frames``
    (a curve's key frames, increasing), or with A′ = f′ at a lone key: f itself when f is affine,
    the straight line through f over the curve otherwise."""
    keys = np.asarray(frames, dtype=float)
    if keys.ndim != 1 or not len(keys):
        raise ValueError(f"frames must be one or more key frames, got shape {keys.shape}")
    first, last = float(keys[0]), float(keys[-1])
    if last > first:
        new_first, new_last = (float(frame) for frame in time_map(np.array([first, last])))
        slope = (new_last - new_first) / (last - first)
    else:
        new_first = float(time_map(first))
        slope = float(time_map.derivative(first, "RIGHT"))
    return slope, new_first - slope * first


def polynomial_in_new_time(coefficients: npt.ArrayLike, slope: float, offset: float) -> np.ndarray:
    """The coefficients (lowest power first) of q(t′) = p((t′ − offset)/slope), where p has
    ``coefficients``: the Generator's expanded polynomial after a retime by t′ = slope·t + offset."""
    p = np.asarray(coefficients, dtype=float)
    inner = np.array([-offset / slope, 1.0 / slope])  # t as a polynomial in t′
    result = np.zeros(1)
    power = np.ones(1)
    for coefficient in p:
        result = np.polynomial.polynomial.polyadd(result, coefficient * power)
        power = np.polynomial.polynomial.polymul(power, inner)
    return np.pad(result, (0, max(0, len(p) - len(result))))[: len(p)]


def factors_in_new_time(coefficients: npt.ArrayLike, slope: float, offset: float) -> np.ndarray:
    """The Generator's factorised coefficients, pairs (a_i, b_i) of Π (a_i·t + b_i) as Blender
    stores them, after a retime by t′ = slope·t + offset: a_i·t + b_i = (a_i/slope)·t′ +
    (b_i − a_i·offset/slope)."""
    pairs = np.asarray(coefficients, dtype=float).reshape(-1, 2)
    a, b = pairs[:, 0], pairs[:, 1]
    return np.column_stack([a / slope, b - a * offset / slope]).ravel()
