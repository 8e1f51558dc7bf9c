"""Motion retiming: time maps from old frames to new frames, and what they do to an F-curve's keys.

A time map f is strictly increasing and invertible. Retiming a curve sends every key frame t_k
through f and scales each handle's frame offset from its key by f′(t_k): the left handle by the
derivative from the left, the right handle by the derivative from the right (they differ at a
speed-ramp boundary). No value changes, so a slope in value per frame becomes slope/f′, and for a
frame-rate conversion (f′ = rate_to/rate_from) the slope in value per second is kept. Under an
affine map a Bézier segment maps exactly (its frame coordinate is an affine function of the
segment parameter), so after(f(t)) = before(t) everywhere; other maps are exact at the keys and
in the slopes there, and `max_deviation` measures what keeping cubic keys costs between them.

Frames are float64 here; Blender stores float32 (spacing 1/16 frame at 1,000,000), so
`retime_keys` refuses results Blender would merge or reorder. Data flows as in
core.interpolation: `Keys` in, new `Keys` out, nothing written until the operator does it.

numpy and fractions only; never bpy or mathutils.
"""

from __future__ import annotations

import abc
import dataclasses
import math
from dataclasses import dataclass
from fractions import Fraction
from numbers import Integral, Rational
from typing import Sequence, Union

import numpy as np
import numpy.typing as npt

from . import basis, checks, interpolation

RateLike = Union[int, float, Fraction]

SIDES = ("LEFT", "RIGHT")
SNAP_POLICIES = ("KEEP", "SNAP")
COLLISION_POLICIES = ("REFUSE", "KEEP_SUBFRAME")

#: The notes' frame rates (film 24, broadcast 30 "really 29.97", games 60+) and their companions,
#: exact: the NTSC rates are 1000/1001 of the whole ones.
FRAME_RATES: tuple[Fraction, ...] = (
    Fraction(24000, 1001),
    Fraction(24),
    Fraction(25),
    Fraction(30000, 1001),
    Fraction(30),
    Fraction(48),
    Fraction(50),
    Fraction(60000, 1001),
    Fraction(60),
    Fraction(120),
)

#: A float rate this close to 23.976, 29.97 or 59.94 means the exact NTSC rate.
NTSC_TOLERANCE = 1e-3

#: KeyRig writes scene.render.fps (an int in Blender) in 1..MAX_FPS.
MAX_FPS = 1000

_NTSC_RATES = (Fraction(24000, 1001), Fraction(30000, 1001), Fraction(60000, 1001))

_M_HERMITE = np.array(basis.to_float(basis.M_HERMITE))

#: PCHIP's one-sided end slope falls to 0 when the next span is much steeper; a time map must keep
#: moving (and extrapolate beyond its end pins), so an end slope is at least this fraction of its
#: span's chord. Any value in (0, 3) keeps the span monotone; 1/2 stays close to PCHIP's shape.
_END_SLOPE_FLOOR = 0.5

#: One-sided derivatives this close (relatively) are one derivative: the key is not broken.
_SAME_SLOPE = 1e-12

#: PinMap.inverse stops when a Newton step moves less than this many frames.
_INVERSE_TOLERANCE = 1e-12

#: Safeguarded Newton steps at most: bisection alone reaches float resolution in u within 53.
_INVERSE_STEPS = 64


# --- boundary validation ----------------------------------------------------------------------


def _frames(frames: npt.ArrayLike, name: str = "frames") -> np.ndarray:
    try:
        array = np.asarray(frames, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numbers, got {frames!r}") from None
    if not np.all(np.isfinite(array)):
        bad = float(array[~np.isfinite(array)].flat[0])
        raise ValueError(f"{name} must be finite, got {bad!r}")
    return array


def _time_map(time_map: object) -> TimeMap:
    if not isinstance(time_map, TimeMap):
        raise ValueError(f"time_map must be a TimeMap, got {type(time_map).__name__}")
    return time_map


def _text(frame: float) -> str:
    """A frame as typed: 10.4, 10, 1000000.0625 (shortest round-trip digits, no exponent)."""
    return np.format_float_positional(frame, trim="-")


def _keys(keys: object) -> interpolation.Keys:
    """A validated deep copy with float64 coordinates. Unlike interpolation's curves, one key (or
    none) is fine: retiming a single key moves it."""
    if not isinstance(keys, interpolation.Keys):
        raise ValueError(f"keys must be an interpolation.Keys, got {type(keys).__name__}")
    out = keys.copy()
    co = np.asarray(out.co, dtype=float)
    if co.ndim != 2 or co.shape[1] != 2:
        raise ValueError(f"keys: co must have shape (n, 2), got {co.shape}")
    count = len(co)
    for name in ("co", "handle_left", "handle_right"):
        array = np.asarray(getattr(out, name), dtype=float)
        if array.shape != (count, 2):
            raise ValueError(f"keys: {name} must have shape ({count}, 2), got {array.shape}")
        if not np.all(np.isfinite(array)):
            index = int(np.flatnonzero(~np.isfinite(array).all(axis=1))[0])
            raise ValueError(f"keys: {name} must be finite; key {index} has {array[index]}")
        setattr(out, name, array)
    for name in ("interpolation", "easing", "handle_left_type", "handle_right_type", "select"):
        if np.shape(getattr(out, name)) != (count,):
            shape = np.shape(getattr(out, name))
            raise ValueError(f"keys: {name} must have shape ({count},), got {shape}")
    steps = np.diff(co[:, 0])
    if np.any(steps <= 0):
        index = int(np.argmax(steps <= 0))
        raise ValueError(
            f"keys: frames must be strictly increasing; frames {_text(co[index, 0])} and "
            f"{_text(co[index + 1, 0])} are not"
        )
    return out


# --- frame rates ------------------------------------------------------------------------------


def _rate(value: object, name: str) -> Fraction:
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a frame rate > 0 and finite, got {value!r}")
    if isinstance(value, Integral):
        exact = Fraction(int(value))
    elif isinstance(value, Rational):
        exact = Fraction(value.numerator, value.denominator)
    else:
        number = checks.real(value, name)
        if not (math.isfinite(number) and number > 0):
            raise ValueError(f"{name} must be a frame rate > 0 and finite, got {number!r}")
        ntsc = [rate for rate in _NTSC_RATES if abs(number - float(rate)) <= NTSC_TOLERANCE]
        # str() is the shortest decimal that reads back as this float: 12.5, not its binary value.
        exact = ntsc[0] if ntsc else Fraction(str(number))
    if exact <= 0:
        raise ValueError(f"{name} must be a frame rate > 0 and finite, got {value!r}")
    return exact


def frame_rate(value: RateLike) -> Fraction:
    """The exact frame rate meant by a number: a float within NTSC_TOLERANCE (1e-3) of 23.976,
    29.97 or 59.94 is the NTSC rate 24000/1001, 30000/1001 or 60000/1001 (so Blender's
    fps/fps_base, read back in float32, is recognised); any other positive finite float is taken
    as written, Fraction(str(value)) (12.5 → 25/2); ints and Fractions are exact already.
    ValueError naming `value` for 0, negative, NaN or infinite rates."""
    return _rate(value, "value")


def blender_fps(rate: RateLike) -> tuple[int, float]:
    """Blender's (scene.render.fps, scene.render.fps_base) for a rate (see frame_rate): fps is the
    nearest whole rate clamped to 1..MAX_FPS and fps_base = fps/rate, so fps/fps_base = rate:
    30000/1001 → (30, 1.001), 24000/1001 → (24, 1.001), 24 → (24, 1.0), 25 → (25, 1.0)."""
    exact = _rate(rate, "rate")
    fps = min(max(round(exact), 1), MAX_FPS)
    return fps, float(fps / exact)


# --- time maps --------------------------------------------------------------------------------


class TimeMap(abc.ABC):
    """A strictly increasing, invertible map f from old frames to new frames, f′ > 0 everywhere.
    Every method takes a frame or an array of frames (finite; ValueError naming `frames`) and
    returns a float64 array of the same shape. Maps are values: build a new one to change one."""

    def __call__(self, frames: npt.ArrayLike) -> np.ndarray:
        """f(t): the new frame of each old frame."""
        return np.asarray(self._map(_frames(frames)), dtype=float)

    def derivative(self, frames: npt.ArrayLike, side: str = "RIGHT") -> np.ndarray:
        """f′(t) from the RIGHT, lim h→0⁺ (f(t + h) − f(t))/h, or from the LEFT, lim h→0⁺
        (f(t) − f(t − h))/h. They differ only where the map changes speed abruptly (SpeedRamp
        boundaries); both are > 0."""
        left = checks.choice(side, "side", SIDES) == "LEFT"
        return np.asarray(self._derivative(_frames(frames), left), dtype=float)

    def inverse(self, frames: npt.ArrayLike) -> np.ndarray:
        """f⁻¹(t′): the old frame that maps to each new frame t′."""
        return np.asarray(self._inverse(_frames(frames)), dtype=float)

    def inverted(self) -> TimeMap:
        """f⁻¹ as a TimeMap, with (f⁻¹)′(t′) = 1/f′(f⁻¹(t′)) from the same side (f increases), so
        retiming by it undoes retiming by f."""
        return _InverseMap(self)

    def pieces(self) -> tuple[np.ndarray, int] | None:
        """``(breakpoints, degree)``: f is one polynomial of at most that degree between consecutive
        breakpoints (and beyond the outer ones), or None when no such structure is known. An
        affine map is ``([], 1)``; max_deviation uses it to sample only key segments that a
        retime cannot reproduce exactly."""
        return None

    def _sides(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(f′ from the left, f′ from the right) on validated frames; C1 maps compute it once."""
        return self._derivative(frames, True), self._derivative(frames, False)

    @abc.abstractmethod
    def _map(self, frames: np.ndarray) -> np.ndarray:
        """f on validated frames."""

    @abc.abstractmethod
    def _derivative(self, frames: np.ndarray, left: bool) -> np.ndarray:
        """The one-sided f′ on validated frames."""

    @abc.abstractmethod
    def _inverse(self, frames: np.ndarray) -> np.ndarray:
        """f⁻¹ on validated frames."""


class _InverseMap(TimeMap):
    """f⁻¹ for maps whose inverse is not of their own kind (PinMap)."""

    def __init__(self, forward: TimeMap) -> None:
        self._forward = forward

    def __repr__(self) -> str:
        return f"{self._forward!r}.inverted()"

    def _map(self, frames: np.ndarray) -> np.ndarray:
        return self._forward._inverse(frames)

    def _derivative(self, frames: np.ndarray, left: bool) -> np.ndarray:
        forward = self._forward
        return 1.0 / forward._derivative(forward._inverse(frames), left)

    def _inverse(self, frames: np.ndarray) -> np.ndarray:
        return self._forward._map(frames)

    def inverted(self) -> TimeMap:
        """The forward map itself."""
        return self._forward


class AffineMap(TimeMap):
    """f(t) = pivot + factor·(t − pivot) + offset: scale time about `pivot` (factor 1.25 makes the
    move 25 % slower, 0.8 makes it 20 % faster), then shift by `offset`; f′ = factor on both sides
    and f⁻¹(t′) = pivot + (t′ − pivot − offset)/factor. factor is finite and > 0 (time reversal
    is not a retime), pivot and offset finite; ValueError naming the argument otherwise."""

    def pieces(self) -> tuple[np.ndarray, int]:
        return np.empty(0), 1

    def __init__(self, factor: float, pivot: float = 0.0, offset: float = 0.0) -> None:
        self.factor = checks.positive(factor, "factor")
        self.pivot = checks.finite(pivot, "pivot")
        self.offset = checks.finite(offset, "offset")

    def __repr__(self) -> str:
        return f"AffineMap({self.factor!r}, pivot={self.pivot!r}, offset={self.offset!r})"

    def _map(self, frames: np.ndarray) -> np.ndarray:
        return self.pivot + self.factor * (frames - self.pivot) + self.offset

    def _derivative(self, frames: np.ndarray, left: bool) -> np.ndarray:
        return np.full(frames.shape, self.factor)

    def _inverse(self, frames: np.ndarray) -> np.ndarray:
        return self.pivot + (frames - self.pivot - self.offset) / self.factor

    def inverted(self) -> AffineMap:
        """The affine f⁻¹: factor 1/factor about pivot + offset, offset −offset."""
        return AffineMap(1.0 / self.factor, self.pivot + self.offset, -self.offset)


class FrameRateMap(AffineMap):
    """Frame-rate conversion keeping the motion in seconds: frame t at rate r is (t − pivot)/r
    seconds after the pivot frame, so f(t) = pivot + (t − pivot)·rate_to/rate_from, an AffineMap
    whose pivot stays where it is (a shot starting at 1001 keeps starting at 1001; the default
    pivot 0 counts seconds from frame 0). The rates go through frame_rate (29.97 is 30000/1001)
    and `exact_factor` is the exact Fraction p/q; f(t) is computed as pivot + (t − pivot)·p/q in
    float64: for whole frames and a whole pivot one exact product (while |(t − pivot)·p| < 2⁵³),
    one correctly rounded division and one exact sum, so whole frames that map to whole frames
    map exactly and 24 → 30 → 24 is bit-exact on them."""

    def __init__(self, rate_from: RateLike, rate_to: RateLike, pivot: float = 0.0) -> None:
        self.rate_from = _rate(rate_from, "rate_from")
        self.rate_to = _rate(rate_to, "rate_to")
        self.exact_factor = self.rate_to / self.rate_from
        super().__init__(float(self.exact_factor), pivot)
        self._numerator = float(self.exact_factor.numerator)
        self._denominator = float(self.exact_factor.denominator)

    def __repr__(self) -> str:
        return f"FrameRateMap({self.rate_from}, {self.rate_to}, pivot={self.pivot!r})"

    def _map(self, frames: np.ndarray) -> np.ndarray:
        return self.pivot + (frames - self.pivot) * self._numerator / self._denominator

    def _inverse(self, frames: np.ndarray) -> np.ndarray:
        return self.pivot + (frames - self.pivot) * self._denominator / self._numerator

    def inverted(self) -> FrameRateMap:
        """The conversion back about the same pivot, FrameRateMap(rate_to, rate_from, pivot)."""
        return FrameRateMap(self.rate_to, self.rate_from, self.pivot)


class LocalTimeMap(TimeMap):
    """A time map given in scene frames, acting on frames of another clock: g = m⁻¹ ∘ f ∘ m with
    m(t) = scale·t + offset taking local frames to scene frames (an NLA strip's action time in
    tweak mode: Blender's own mapping is affine there). So a key shown at scene frame m(t) lands
    where f puts that scene frame. g′(t) = f′(m(t)) (the scales cancel), from the same side when
    scale > 0 and from the other side when scale < 0 (a reversed strip runs its clock backwards),
    so g is strictly increasing whenever f is. scale is finite and non-zero, offset finite;
    ValueError naming the argument otherwise."""

    def __init__(self, time_map: TimeMap, scale: float, offset: float) -> None:
        self.time_map = _time_map(time_map)
        self.scale = checks.finite(scale, "scale")
        if self.scale == 0.0:
            raise ValueError("scale must be non-zero, got 0.0")
        self.offset = checks.finite(offset, "offset")

    def __repr__(self) -> str:
        return f"LocalTimeMap({self.time_map!r}, scale={self.scale!r}, offset={self.offset!r})"

    def pieces(self) -> tuple[np.ndarray, int] | None:
        pieces = self.time_map.pieces()
        if pieces is None:
            return None
        breakpoints, degree = pieces
        return np.sort(self._local(np.asarray(breakpoints, dtype=float))), degree

    def _scene(self, frames: np.ndarray) -> np.ndarray:
        return self.scale * frames + self.offset

    def _local(self, frames: np.ndarray) -> np.ndarray:
        return (frames - self.offset) / self.scale

    def _map(self, frames: np.ndarray) -> np.ndarray:
        return self._local(self.time_map._map(self._scene(frames)))

    def _derivative(self, frames: np.ndarray, left: bool) -> np.ndarray:
        return self.time_map._derivative(self._scene(frames), left == (self.scale > 0))

    def _inverse(self, frames: np.ndarray) -> np.ndarray:
        return self._local(self.time_map._inverse(self._scene(frames)))


def _pins(pins: object) -> np.ndarray:
    try:
        array = np.array(pins, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"pins must be (old_frame, new_frame) pairs, got {pins!r}") from None
    if array.ndim != 2 or array.shape[1] != 2 or len(array) < 1:
        raise ValueError(f"pins must be one or more (old_frame, new_frame) pairs, got {pins!r}")
    if not np.all(np.isfinite(array)):
        index = int(np.flatnonzero(~np.isfinite(array).all(axis=1))[0])
        raise ValueError(f"pins must be finite; pin {index} is {tuple(array[index].tolist())}")
    for column, which in ((0, "old"), (1, "new")):
        steps = np.diff(array[:, column])
        if np.any(steps <= 0):
            k = int(np.argmax(steps <= 0))
            problem = "repeat" if steps[k] == 0 else "are out of order"
            raise ValueError(
                f"pins must be strictly increasing in both frames; the {which} frames of pins {k} "
                f"and {k + 1} ({_text(array[k, column])}, {_text(array[k + 1, column])}) {problem}"
            )
    return array


class PinMap(TimeMap):
    """A timing curve through pins (old_k, new_k), strictly increasing in both frames (ValueError
    naming `pins` otherwise: out of order, repeated old or new frames, non-finite, none). One pin
    is a pure offset, f(t) = t + new_0 − old_0. Two or more: the monotone piecewise-cubic Hermite
    through the pins, on span k with h_k = old_{k+1} − old_k and u = (t − old_k)/h_k,
    f(t) = [u³ u² u 1]·M_H·[new_k, new_{k+1}, h_k·m_k, h_k·m_{k+1}] (M_H = basis.M_HERMITE),
    with pin slopes m_k = (1 − ease)·s_k, s_k from interpolation.monotone_slopes (Fritsch–Butland)
    and the end slopes first raised to at least half their span's chord (PCHIP may zero them).
    Then 0 < m_k/Δ_k < 3 on every span, so f′ > 0: strictly increasing by construction. Beyond the
    first and last pins f continues linearly with the end slopes (C1). `ease` in [0, 1) eases each
    span into and out of its pins: the pins keep their frames, their speed drops by (1 − ease),
    and the Hermite shape makes up the time in the middle of the spans (up to 1.5× the span's
    average speed at ease → 1); ease 0 is plain monotone. f′ is the Hermite derivative (the same
    from both sides) and f⁻¹ solves f(t) = t′ by safeguarded Newton (bisection fallback) to 1e-12
    frames."""

    def pieces(self) -> tuple[np.ndarray, int]:
        return self._olds, 1 if len(self._olds) == 1 else 3

    def __init__(self, pins: Sequence[tuple[float, float]], ease: float = 0.0) -> None:
        array = _pins(pins)
        self.ease = checks.real(ease, "ease")
        if not 0.0 <= self.ease < 1.0:
            raise ValueError(f"ease must be in [0, 1), got {self.ease!r}")
        self.pins: tuple[tuple[float, float], ...] = tuple(map(tuple, array.tolist()))
        self._olds, self._news = array[:, 0].copy(), array[:, 1].copy()
        if len(array) == 1:
            self._slopes = np.ones(1)
            self._pieces = self._pieces_with_ends(np.zeros(0), np.zeros((0, 4)))
            return
        durations = np.diff(self._olds)
        chords = np.diff(self._news) / durations
        slopes = interpolation.monotone_slopes(self._olds, self._news)
        ends = [0, -1]
        slopes[ends] = np.maximum(slopes[ends], _END_SLOPE_FLOOR * chords[ends])
        self._slopes = (1.0 - self.ease) * slopes
        self._durations = durations
        geometry = np.stack(
            [
                self._news[:-1],
                self._news[1:],
                durations * self._slopes[:-1],
                durations * self._slopes[1:],
            ],
            axis=-1,
        )
        # Power coefficients per span, highest first: A = M_H·G, i.e. f = ((a·u + b)·u + c)·u + d.
        self._coefficients = geometry @ _M_HERMITE.T
        self._pieces = self._pieces_with_ends(durations, self._coefficients)

    def _pieces_with_ends(self, durations: np.ndarray, spans: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every piece of f as (origin, duration, power coefficients): the spans between pins
        (``durations``, ``spans``' coefficients), and the lines before the first pin and after the
        last. Piece p holds the frames searchsorted(olds, t, "right") gives p for, at
        u = (t − origin_p)/duration_p."""
        lines = [[0.0, 0.0, self._slopes[end], self._news[end]] for end in (0, -1)]
        return (np.concatenate([self._olds[:1], self._olds]), np.concatenate([[1.0], durations, [1.0]]),
                np.concatenate([lines[:1], spans, lines[1:]]))

    def __repr__(self) -> str:
        return f"PinMap({list(self.pins)!r}, ease={self.ease!r})"

    def _spans(self, frames: np.ndarray, knots: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(knots, frames, side="right") - 1, 0, len(knots) - 2)

    def _piece_of(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each frame's piece (see _pieces_with_ends): its duration, coefficients and u."""
        origins, durations, coefficients = self._pieces
        piece = np.searchsorted(self._olds, frames, side="right")
        duration = durations[piece]
        return duration, np.moveaxis(coefficients[piece], -1, 0), (frames - origins[piece]) / duration

    def _map(self, frames: np.ndarray) -> np.ndarray:
        _, (a, b, c, d), u = self._piece_of(frames)
        return ((a * u + b) * u + c) * u + d

    def _derivative(self, frames: np.ndarray, left: bool) -> np.ndarray:
        duration, (a, b, c, _), u = self._piece_of(frames)
        return ((3.0 * a * u + 2.0 * b) * u + c) / duration

    def _sides(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        slopes = self._derivative(frames, False)
        return slopes, slopes

    def _inverse(self, frames: np.ndarray) -> np.ndarray:
        olds, news, slopes = self._olds, self._news, self._slopes
        result = np.where(
            frames < news[0],
            olds[0] + (frames - news[0]) / slopes[0],
            olds[-1] + (frames - news[-1]) / slopes[-1],
        )
        inside = (frames >= news[0]) & (frames < news[-1])
        if inside.any():
            targets = frames[inside]
            span = self._spans(targets, news)
            a, b, c, d = self._coefficients[span].T
            duration = self._durations[span]
            low, high = np.zeros(targets.shape), np.ones(targets.shape)
            u = (targets - news[span]) / (news[span + 1] - news[span])
            for _ in range(_INVERSE_STEPS):
                residual = ((a * u + b) * u + c) * u + d - targets
                low = np.where(residual < 0.0, u, low)
                high = np.where(residual > 0.0, u, high)
                newton = u - residual / ((3.0 * a * u + 2.0 * b) * u + c)
                # A step too small to move u means converged; one leaving the bracket bisects.
                keep = (newton == u) | ((newton > low) & (newton < high))
                step = np.where(keep, newton, 0.5 * (low + high))
                done = np.all(np.abs(step - u) * duration <= _INVERSE_TOLERANCE)
                u = step
                if done:
                    break
            result[inside] = olds[span] + u * duration
        return result


class _PiecewiseLinearMap(TimeMap):
    """f through breakpoints (olds_j, news_j) with slopes[j + 1] on [olds_j, olds_{j+1}),
    slopes[0] before olds_0 and slopes[-1] after the last breakpoint."""

    def __init__(self, olds: np.ndarray, news: np.ndarray, slopes: np.ndarray) -> None:
        self._olds, self._news, self._slopes = olds, news, slopes

    def pieces(self) -> tuple[np.ndarray, int]:
        return self._olds, 1

    def _map(self, frames: np.ndarray) -> np.ndarray:
        piece = np.searchsorted(self._olds, frames, side="right")
        anchor = np.maximum(piece - 1, 0)
        return self._news[anchor] + self._slopes[piece] * (frames - self._olds[anchor])

    def _derivative(self, frames: np.ndarray, left: bool) -> np.ndarray:
        # From the left a breakpoint still belongs to the piece that ends there.
        return self._slopes[np.searchsorted(self._olds, frames, side="left" if left else "right")]

    def _inverse(self, frames: np.ndarray) -> np.ndarray:
        piece = np.searchsorted(self._news, frames, side="right")
        anchor = np.maximum(piece - 1, 0)
        return self._olds[anchor] + (frames - self._news[anchor]) / self._slopes[piece]

    def inverted(self) -> TimeMap:
        """f⁻¹, piecewise linear through the swapped breakpoints with reciprocal slopes."""
        return _PiecewiseLinearMap(self._news, self._olds, 1.0 / self._slopes)


def _ranges(ranges: Sequence[Sequence[float]]) -> list[tuple[float, float, float]]:
    try:
        items = [tuple(item) for item in ranges]
    except TypeError:
        raise ValueError(
            f"ranges must be (start_frame, end_frame, speed) triples, got {ranges!r}"
        ) from None
    if not items:
        raise ValueError("ranges must hold at least one (start_frame, end_frame, speed) triple")
    spans = []
    for index, item in enumerate(items):
        name = f"ranges[{index}]"
        if len(item) != 3:
            raise ValueError(f"{name} must be (start_frame, end_frame, speed), got {item!r}")
        start, end = checks.finite(item[0], f"{name} start_frame"), checks.finite(item[1], f"{name} end_frame")
        if not start < end:
            raise ValueError(f"{name} must end after it starts, got {_text(start)}..{_text(end)}")
        spans.append((start, end, checks.positive(item[2], f"{name} speed")))
    spans.sort()
    for earlier, later in zip(spans, spans[1:]):
        if later[0] < earlier[1]:
            raise ValueError(
                f"ranges must not overlap: {_text(earlier[0])}..{_text(earlier[1])} and "
                f"{_text(later[0])}..{_text(later[1])} do"
            )
    return spans


class SpeedRamp(_PiecewiseLinearMap):
    """Play frame ranges at other speeds: within [start, end) of each (start_frame, end_frame,
    speed) the motion plays `speed` times as fast (2 is double speed: half the frames), elsewhere
    at `rest` (1: unchanged), so f is piecewise linear with f′ = 1/speed inside a range and 1/rest
    outside, continuous, and fixed at the earliest range's start, f(start_0) = start_0: only later
    timing moves (earlier frames shift, by (start_0 − t)·(1 − 1/rest), only when rest ≠ 1). At a
    range boundary the one-sided derivatives differ (derivative(side=...)). Ranges may come in
    any order and may touch but not overlap; speeds and rest are finite and > 0 (ValueError
    naming `ranges` or `rest`)."""

    def __init__(self, ranges: Sequence[tuple[float, float, float]], rest: float = 1.0) -> None:
        spans = _ranges(ranges)
        self.rest = checks.positive(rest, "rest")
        self.ranges: tuple[tuple[float, float, float], ...] = tuple(spans)
        olds, slopes = [spans[0][0]], [1.0 / self.rest]
        for start, end, speed in spans:
            if start > olds[-1]:
                olds.append(start)
                slopes.append(1.0 / self.rest)
            olds.append(end)
            slopes.append(1.0 / speed)
        slopes.append(1.0 / self.rest)
        old_frames, piece_slopes = np.array(olds), np.array(slopes)
        steps = np.diff(old_frames) * piece_slopes[1:-1]
        new_frames = old_frames[0] + np.concatenate([[0.0], np.cumsum(steps)])
        super().__init__(old_frames, new_frames, piece_slopes)

    def __repr__(self) -> str:
        return f"SpeedRamp({list(self.ranges)!r}, rest={self.rest!r})"


# --- retiming keys ----------------------------------------------------------------------------

#: Past 2**24 frames float32, as Blender stores keys, cannot even hold whole frames.
MAX_FRAME = 2**24


def _check_spacing(frames: np.ndarray, new_frames: np.ndarray, seams: np.ndarray | None = None) -> None:
    """Refuse new frames beyond ±MAX_FRAME, or that Blender would merge (closer than
    KEY_MERGE_DISTANCE), or that float32, as Blender stores them, would merge or leave that close.
    ``seams`` (n − 1,) marks the gaps between curves laid end to end: no gaps between keys."""
    beyond = np.abs(new_frames) > MAX_FRAME
    if np.any(beyond):
        k = int(np.argmax(beyond))
        raise ValueError(
            f"keys: the key at frame {_text(frames[k])} would land at frame {new_frames[k]:.6g}, "
            f"beyond ±{MAX_FRAME} where float32 cannot hold whole frames"
        )
    gaps = np.diff(new_frames)
    stored_gaps = np.diff(new_frames.astype(np.float32).astype(float))
    limit = interpolation.KEY_MERGE_DISTANCE
    if seams is not None:
        gaps[seams] = stored_gaps[seams] = np.inf
    for gap, why in (
        (gaps, ""),
        (stored_gaps, " once stored as float32 like Blender does (large frames step coarsely)"),
    ):
        if np.any(gap < limit):
            k = int(np.argmax(gap < limit))
            problem = "out of order" if gap[k] < 0 else f"closer than {limit:g} frames{why}"
            raise ValueError(
                f"keys: the keys at frames {_text(frames[k])} and {_text(frames[k + 1])} would "
                f"land at frames {_text(new_frames[k])} and {_text(new_frames[k + 1])}, "
                f"{problem}; Blender would merge or reorder them"
            )


def _moving(moving: npt.ArrayLike | None, count: int) -> np.ndarray:
    if moving is None:
        return np.ones(count, dtype=bool)
    mask = np.asarray(moving)
    if mask.shape != (count,) or mask.dtype != bool:
        got = f"{mask.dtype} {mask.shape}"
        raise ValueError(f"moving must be {count} bools, one per key, got {got}")
    return mask


def _meet_new_overlaps(keys: interpolation.Keys, before: np.ndarray, moving: np.ndarray) -> None:
    """Where a segment's right handle now passes the next key's left handle in time and did not
    before, shorten the handles along their own direction (slopes kept) until they meet: Blender
    only clamps each handle to its segment (BKE_fcurve_correct_bezpart), so crossing handles would
    make its curve run back in time. Two moving keys shrink by one factor, span/(r + l); next to a
    key that is not moving, only the moving key's handle shrinks, unless the other handle alone
    already reaches past the moving key (then both shrink by that one factor)."""
    frames = keys.co[:, 0]
    crossing = (keys.handle_right[:-1, 0] > keys.handle_left[1:, 0]) & ~before
    if not crossing.any():
        return
    k = np.flatnonzero(crossing)
    span = frames[k + 1] - frames[k]
    right = keys.handle_right[k, 0] - frames[k]
    left = frames[k + 1] - keys.handle_left[k + 1, 0]
    together = span / (right + left)
    # r + l > span, so the handle that makes room alone has a positive length.
    alone_right = moving[k] & ~moving[k + 1] & (left < span)
    alone_left = moving[k + 1] & ~moving[k] & (right < span)
    right_alone = (span - left) / np.where(alone_right, right, 1.0)
    left_alone = (span - right) / np.where(alone_left, left, 1.0)
    right_factor = np.where(alone_right, right_alone, np.where(alone_left, 1.0, together))
    left_factor = np.where(alone_left, left_alone, np.where(alone_right, 1.0, together))
    for handles, key, factor in (
        (keys.handle_right, k, right_factor),
        (keys.handle_left, k + 1, left_factor),
    ):
        handles[key] = keys.co[key] + factor[:, None] * (handles[key] - keys.co[key])


def retime_keys(
    keys: interpolation.Keys, time_map: TimeMap, moving: npt.ArrayLike | None = None
) -> interpolation.Keys:
    """The keys of one F-curve retimed by f (new arrays; the input is untouched): key frame t_k →
    f(t_k); left handle frame → f(t_k) + f′₋(t_k)·(x_left − t_k), right handle frame →
    f(t_k) + f′₊(t_k)·(x_right − t_k) (one-sided derivatives); every value unchanged. `moving`
    (n bools; default all) picks the keys to retime; the others keep their frames and handles.
    So Blender keeps the retimed handles, automatic ones (AUTO, AUTO_CLAMPED: collinear) become
    ALIGNED and VECTOR ones FREE; where f′₋ ≠ f′₊ the key is broken in time and its ALIGNED sides
    become FREE. Handles the retime makes cross their neighbour's in time are shortened to meet
    (slopes kept; beside a key that does not move, only the moving key's handle when that is
    enough). ValueError naming `keys` for invalid keys, or when two
    new frames would come closer than interpolation.KEY_MERGE_DISTANCE (or cross), in float64 or
    once rounded to float32 as Blender stores them (it merges such keys); naming `time_map` or
    `moving` for those arguments."""
    out = _keys(keys)
    time_map = _time_map(time_map)
    _retime(out, time_map, _moving(moving, len(out.co)))
    return out


def retime_laid_out(keys: interpolation.Keys, offsets: npt.ArrayLike, time_map: TimeMap) -> interpolation.Keys:
    """retime_keys of every key of many curves at once: ``keys`` hold them laid end to end (curve
    c at rows ``offsets[c]:offsets[c + 1]``); the result is laid out alike, each curve as
    retime_keys(its keys, time_map) makes it. ValueError naming `keys` as retime_keys does (but
    not the curve: the caller retimes the curves one by one to find it), or the bad argument."""
    offsets = _offsets(offsets)
    keys, seams = _laid_out(keys, offsets, "keys")
    out = keys.copy()
    for name in ("co", "handle_left", "handle_right"):
        setattr(out, name, np.asarray(getattr(out, name), dtype=float))
    _retime(out, _time_map(time_map), np.ones(len(out.co), dtype=bool), seams)
    return out


def _retime(out: interpolation.Keys, time_map: TimeMap, moving: np.ndarray, seams: np.ndarray | None = None) -> None:
    """retime_keys on ``out`` in place (validated float64 keys), curves laid end to end meeting
    at ``seams`` (see _check_spacing)."""
    # Whole curves (the common case) index by slice: views, not boolean-mask copies.
    rows = slice(None) if moving.all() else moving
    frames = out.co[:, 0].copy()
    old, new = frames[rows], time_map(frames[rows])
    new_frames = frames.copy()
    new_frames[rows] = new
    _check_spacing(frames, new_frames, seams)
    left, right = time_map._sides(old)
    crossing_before = out.handle_right[:-1, 0] > out.handle_left[1:, 0]
    if seams is not None:
        # A seam is no segment: counted as crossing already, it is never "newly" crossing.
        crossing_before |= seams
    out.co[rows, 0] = new
    out.handle_left[rows, 0] = new + left * (out.handle_left[rows, 0] - old)
    out.handle_right[rows, 0] = new + right * (out.handle_right[rows, 0] - old)
    broken = np.abs(left - right) > _SAME_SLOPE * np.maximum(left, right)
    for all_types in (out.handle_left_type, out.handle_right_type):
        types = all_types[rows]
        vector = types == interpolation.HANDLE_VECTOR
        smooth = (types == interpolation.HANDLE_AUTO) | (types == interpolation.HANDLE_AUTO_CLAMPED)
        types[smooth] = interpolation.HANDLE_ALIGNED
        aligned = types == interpolation.HANDLE_ALIGNED
        types[vector | (broken & aligned)] = interpolation.HANDLE_FREE
        all_types[rows] = types
    _meet_new_overlaps(out, crossing_before, moving)


class KeyCollision(ValueError):
    """Keys that snapping would bring onto one frame (or closer than KEY_MERGE_DISTANCE): `frames`
    are their frames, `frame` the whole frame they would snap to."""

    def __init__(self, frames: Sequence[float], frame: int, all_snap: bool = True) -> None:
        self.frames = tuple(float(x) for x in frames)
        self.frame = frame
        shown = [_text(x) for x in self.frames]
        listed = ", ".join(shown[:-1]) + f" and {shown[-1]}"
        if all_snap:
            both = "both" if len(shown) == 2 else "all"
            message = f"keys at frames {listed} would {both} snap to frame {frame}"
        else:
            message = f"keys at frames {listed} would collide at frame {frame} (only some snap)"
        super().__init__(message)


@dataclass(frozen=True)
class SnapResult:
    """What snap_keys made of a curve's keys."""

    keys: interpolation.Keys
    """The new keys, as many as before, in the same order."""
    moved: int
    """How many keys changed frame."""
    kept_subframe: int
    """How many moving keys were left on a sub-frame: every such key under KEEP, the colliding
    ones under SNAP with KEEP_SUBFRAME."""


def _collision(
    frames: np.ndarray, target: np.ndarray, moving: np.ndarray, close: np.ndarray
) -> KeyCollision:
    """The KeyCollision of the first run of keys that snapping brings too close together."""
    first = int(np.argmax(close))
    last = first
    while last + 1 < len(close) and close[last + 1]:
        last += 1
    group = slice(first, last + 2)
    frame = int(target[group][moving[group]][0])
    return KeyCollision(frames[group].tolist(), frame, bool(moving[group].all()))


def snap_keys(
    keys: interpolation.Keys,
    policy: str,
    collisions: str = "REFUSE",
    moving: npt.ArrayLike | None = None,
) -> SnapResult:
    """The sub-frame policy after a retime. "KEEP" returns the keys as they are. "SNAP" moves each
    moving key (`moving`: n bools, default all) to the nearest whole frame, floor(t + 1/2) (halves
    go up, as in Blender's snapping), and both its handles by the same amount; values unchanged.
    Keys that snapping would bring closer than interpolation.KEY_MERGE_DISTANCE (two onto one
    frame, or one onto or past a key that does not move) collide: collisions="REFUSE" raises
    KeyCollision (a ValueError) naming their frames; "KEEP_SUBFRAME" leaves the colliding keys
    where they were, and whatever that makes collide next, until nothing does. The key count
    never changes and two keys are never merged. Handles the shift makes cross are shortened to
    meet, as in retime_keys. ValueError naming `keys`, `policy`, `collisions` or `moving`."""
    out = _keys(keys)
    checks.choice(policy, "policy", SNAP_POLICIES)
    checks.choice(collisions, "collisions", COLLISION_POLICIES)
    moving = _moving(moving, len(out.co))
    frames = out.co[:, 0].copy()
    whole = np.floor(frames + 0.5)
    if policy == "KEEP":
        return SnapResult(out, 0, int(np.count_nonzero(moving & (whole != frames))))
    kept = np.zeros(len(frames), dtype=bool)
    while True:
        target = np.where(moving & ~kept, whole, frames)
        shifted = target != frames
        # Only closeness that snapping causes counts; the input's own spacing is not ours to judge.
        close = (np.diff(target) < interpolation.KEY_MERGE_DISTANCE) & (shifted[:-1] | shifted[1:])
        if not close.any():
            break
        if collisions == "REFUSE":
            raise _collision(frames, target, moving, close)
        kept[:-1] |= close & shifted[:-1]
        kept[1:] |= close & shifted[1:]
    shift = (target - frames)[:, None] * np.array([1.0, 0.0])
    crossing_before = out.handle_right[:-1, 0] > out.handle_left[1:, 0]
    out.co += shift
    out.handle_left += shift
    out.handle_right += shift
    _meet_new_overlaps(out, crossing_before, shifted)
    return SnapResult(out, int(np.count_nonzero(shifted)), int(np.count_nonzero(kept)))


# --- measuring and other frames ---------------------------------------------------------------


#: At most this many samples on one inexact segment, its keys included: the deviation there is a
#: smooth function of the frame, so the largest sample is within ~h²/8·|f″| of the true maximum,
#: under 1e-5 of it at this spacing; more samples only cost time.
_SEGMENT_SAMPLES = 128
#: And at least this many, its keys included: three inside, at the quarters. The deviation
#: vanishes at both keys (they map exactly), so on a segment it is a bump whose largest value
#: these three catch within ~3 % for a parabola-shaped one, before the refinement below. (16 made
#: a 1000-key curve whose every segment is inexact cost 16,000 evaluations, 90 % of a retime.)
_SEGMENT_SAMPLES_MIN = 5


#: A curve whose every segment may deviate is sampled at most this many points inside each
#: segment (fewer where the curve would take more than max_deviation's `samples`): the deviation
#: there is a bump vanishing at both keys, found coarsely, then refined below.
_EVEN_SAMPLES = 4
#: The segments whose coarse samples come within this fraction of their curve's largest deviation
#: are sampled again at _REFINED_SAMPLES points inside: a pin inside a segment kinks its
#: deviation, whose peak coarse points may straddle (8 points came 3 % short on the dense-check
#: test's curves; the refined ones within 0.2 %).
_REFINE_WITHIN = 0.7
_REFINED_SAMPLES = 32
#: max_deviations evaluates this many samples at a time.
_EVALUATION_CHUNK = 1 << 18
#: A key of `after` within this many frames of where the map takes its old frame comes from that
#: frame: f⁻¹ moves it by this over f′, far under interpolation.KEY_SNAP.
_MAPPED_EXACTLY = 1e-9


def max_deviation(
    before: interpolation.Keys,
    after: interpolation.Keys,
    time_map: TimeMap,
    samples: int = 2000,
) -> float:
    """max |after(f(t)) − before(t)|, as Blender evaluates both curves (interpolation.evaluate),
    over about `samples` points t of `before`, plus the key frames t′ of `after` (against
    before(f⁻¹(t′))). The points lie evenly inside each segment, in its Bézier parameter (in its
    frames if it is not Bézier): at most _EVEN_SAMPLES in each when every segment may deviate;
    otherwise spread over the segments the retime cannot reproduce exactly (the map says which),
    at most _SEGMENT_SAMPLES on each; then the segments that come close to the largest are
    sampled again, finely. A lone key (or none) is the whole curve: the result is its value's
    change, 0 for a retime. Points within interpolation.KEY_SNAP of a key of either curve (in new
    frames) are skipped: there Blender shows the key's own value, an artifact of its evaluator
    rather than of the retime. Float rounding (~1e-12 of the value
    range) for affine and frame-rate maps; for pin maps and speed ramps with boundaries between
    keys, the real cost of keeping cubic keys, for the operator to report. samples is an
    int >= 2; `before` and `after` have as many keys (ValueError naming `after` otherwise)."""
    before, after = _keys(before), _keys(after)
    time_map = _time_map(time_map)
    if len(before.co) != len(after.co):
        raise ValueError(f"after: must have as many keys as before ({len(before.co)}), got {len(after.co)}")
    deviations, _ = max_deviations(before, after, [0, len(before.co)], [time_map], samples)
    return float(deviations[0])


def _offsets(offsets: npt.ArrayLike) -> np.ndarray:
    """Curves' offsets (each curve's first row, then the number of keys), checked."""
    offsets = np.asarray(offsets)
    if offsets.ndim != 1 or len(offsets) < 1 or not np.issubdtype(offsets.dtype, np.integer) \
            or offsets[0] != 0 or np.any(np.diff(offsets) < 0):
        raise ValueError("offsets must rise from 0: each curve's first row, then the number of keys")
    return offsets


def _laid_out(keys: object, offsets: np.ndarray, name: str) -> tuple[interpolation.Keys, np.ndarray]:
    """``keys`` of many curves laid end to end, checked as _keys checks one curve (frames
    increasing within each curve), and their seams (interpolation.data.curve_seams);
    ValueError naming ``name``."""
    if not isinstance(keys, interpolation.Keys):
        raise ValueError(f"{name} must be an interpolation.Keys, got {type(keys).__name__}")
    count = len(keys.co)
    if offsets[-1] != count:
        raise ValueError(f"{name}: offsets end at {int(offsets[-1])}, but there are {count} keys")
    for field in ("co", "handle_left", "handle_right"):
        array = np.asarray(getattr(keys, field), dtype=float)
        if array.shape != (count, 2) or not np.isfinite(array).all():
            raise ValueError(f"{name}: {field} must be finite, shape ({count}, 2)")
    steps = np.diff(np.asarray(keys.co, dtype=float)[:, 0])
    seams = interpolation.data.curve_seams(offsets, count)
    if np.any((steps <= 0) & ~seams):
        raise ValueError(f"{name}: frames must be strictly increasing within each curve")
    return keys, seams


def max_deviations(
    before: interpolation.Keys,
    after: interpolation.Keys,
    offsets: npt.ArrayLike,
    time_maps: Sequence[TimeMap],
    samples: int = 2000,
) -> tuple[np.ndarray, np.ndarray]:
    """max_deviation and unmeasured_segments of many curves at once: ``before`` and ``after`` hold
    the curves laid end to end (curve c at rows ``offsets[c]:offsets[c + 1]``, as many keys in
    both), curve c retimed by ``time_maps[c]``. Returns (deviation per curve, unmeasured segments
    per curve). Every curve's samples are chosen as max_deviation chooses them. A sample needs no
    solve on `before` (its frame follows from its parameter) and, on `after`, one from the same
    parameter, on the segment between the same two keys where the sample's new frame lies there;
    Bézier segments are evaluated as grids of segments by samples, their polynomials worked out
    once a segment. ValueError naming the bad argument."""
    if isinstance(samples, bool) or not isinstance(samples, Integral) or samples < 2:
        raise ValueError(f"samples must be an integer >= 2, got {samples!r}")
    offsets = _offsets(offsets)
    (before, seams), (after, _) = _laid_out(before, offsets, "before"), _laid_out(after, offsets, "after")
    curves = len(offsets) - 1
    maps = [_time_map(time_map) for time_map in time_maps]
    if len(maps) != curves:
        raise ValueError(f"time_maps: need one per curve ({curves}), got {len(maps)}")
    lengths = np.diff(offsets)
    deviation, unmeasured = np.zeros(curves), np.zeros(curves, dtype=np.int64)
    curve_of_key = np.repeat(np.arange(curves), lengths)
    # A lone key (or none) is the whole curve: the retime moves it and keeps its value.
    lone = np.flatnonzero(lengths == 1)
    deviation[lone] = np.abs(after.co[offsets[lone], 1] - before.co[offsets[lone], 1])
    if not np.any(lengths >= 2):
        return deviation, unmeasured
    curve_of_segment = curve_of_key[:-1]
    segment = ~seams
    old_frames = before.co[:, 0]
    mapped = np.empty(len(old_frames))
    inexact = np.zeros(len(segment), dtype=bool)
    groups: dict[int, tuple[TimeMap, np.ndarray]] = {}
    for index, time_map in enumerate(maps):
        groups.setdefault(id(time_map), (time_map, np.zeros(curves, dtype=bool)))[1][index] = True
    for time_map, members in groups.values():
        keys_of = members[curve_of_key]
        mapped[keys_of] = time_map(old_frames[keys_of])
        of_segment = segment & members[curve_of_segment]
        inexact[of_segment] = _inexact_segments(before, time_map)[of_segment]
    unevaluated = segment & ~np.isin(before.interpolation[:-1], interpolation.EVALUATED)
    np.add.at(unmeasured, curve_of_segment[inexact & unevaluated], 1)
    # Easings evaluate() does not compute: sampled nowhere, and evaluated as LINEAR so that the
    # rest of the curve can be.
    sides = []
    for keys in (before, after):
        kinds = np.array(keys.interpolation)
        kinds[:-1][unevaluated] = interpolation.INTERPOLATION_LINEAR
        sides.append(dataclasses.replace(keys, interpolation=kinds))
    inexact &= ~unevaluated
    inexact_count = np.bincount(curve_of_segment[inexact], minlength=curves)
    every = (inexact_count == lengths - 1) & (lengths >= 2)
    new_frames = after.co[:, 0]
    # Samples: on each segment of `before` to measure, parameters evenly inside it (its keys are
    # checked below). Every segment inexact: _EVEN_SAMPLES a segment, fewer where the curve would
    # take more than `samples`; otherwise spread over the inexact segments, the others checked at
    # their keys only.
    whole = every[curve_of_segment] & segment
    spread = inexact & ~whole
    inside = np.zeros(len(segment), dtype=np.int64)
    inside[whole] = np.maximum(1, np.minimum(_EVEN_SAMPLES, int(samples) // np.maximum(1, lengths - 1)))[
        curve_of_segment[whole]]
    inside[spread] = np.minimum(_SEGMENT_SAMPLES, np.maximum(
        _SEGMENT_SAMPLES_MIN, int(samples) // np.maximum(1, inexact_count)))[curve_of_segment[spread]] - 2
    # Each segment's largest sampled deviation; then the segments that may hold their curve's
    # largest are sampled again, finely (a pin inside a segment puts a kink in its deviation,
    # which the coarse points may straddle).
    segment_max = np.zeros(len(segment))
    measuring = _Measuring(*sides, offsets, mapped, groups, curve_of_segment, segment_max)
    _measure_segments(measuring, inside)
    np.maximum.at(deviation, curve_of_segment, segment_max)
    close = (inside > 0) & (inside < _REFINED_SAMPLES) \
        & (segment_max >= _REFINE_WITHIN * deviation[curve_of_segment]) & (segment_max > 0)
    _measure_segments(measuring, np.where(close, _REFINED_SAMPLES, 0))
    np.maximum.at(deviation, curve_of_segment, segment_max)
    # The keys: after's own values there, beside before's at the old frames they come from.
    key_rows = np.flatnonzero((lengths >= 2)[curve_of_key])
    frames = new_frames[key_rows]
    # A key the retime put where the map takes its old frame comes from that frame exactly, where
    # before has its key's own value; any other (a snapped key, another curve) is evaluated.
    from_key = np.abs(frames - mapped[key_rows]) <= _MAPPED_EXACTLY
    old_values = before.co[key_rows, 1].copy()
    elsewhere = np.flatnonzero(~from_key)
    if len(elsewhere):
        curve = curve_of_key[key_rows[elsewhere]]
        old = _by_curve(groups, frames[elsewhere], curve, inverse=True)
        old_values[elsewhere] = interpolation.evaluate_many(sides[0], offsets, old, curve)
    np.maximum.at(deviation, curve_of_key[key_rows], np.abs(after.co[key_rows, 1] - old_values))
    return deviation, unmeasured


def _by_curve(groups: dict, frames: np.ndarray, curve: np.ndarray, inverse: bool = False) -> np.ndarray:
    """``frames`` (rows of any length, one a curve) through their curve's map (its inverse if
    ``inverse``): ``groups`` holds each map with the curves it maps, ``curve`` each row's curve."""
    if len(groups) == 1:
        (time_map, _), = groups.values()
        return time_map.inverse(frames) if inverse else time_map(frames)
    out = np.empty(frames.shape)
    for time_map, members in groups.values():
        of_map = members[curve]
        out[of_map] = time_map.inverse(frames[of_map]) if inverse else time_map(frames[of_map])
    return out


@dataclasses.dataclass(frozen=True)
class _Measuring:
    """One max_deviations call's curves, as its samples need them: `before` and `after` (easings
    evaluate() cannot compute made LINEAR), their ``offsets``, each key's old frame through its
    map (``mapped``), the maps with their curves (``groups``), each segment's curve, and each
    segment's largest deviation so far (``segment_max``, raised in place)."""

    before: interpolation.Keys
    after: interpolation.Keys
    offsets: np.ndarray
    mapped: np.ndarray
    groups: dict
    curve_of_segment: np.ndarray
    segment_max: np.ndarray


def _measure_segments(measuring: _Measuring, inside: np.ndarray) -> None:
    """Raise measuring.segment_max to the deviation at ``inside[k]`` evenly spaced points inside
    each segment k (none where 0): Bézier segments (on both sides) as grids of segments by points,
    in chunks of about _EVALUATION_CHUNK points; any other segment point by point."""
    bezier = (measuring.before.interpolation[:-1] == interpolation.INTERPOLATION_BEZIER) \
        & (measuring.after.interpolation[:-1] == interpolation.INTERPOLATION_BEZIER)
    for count in np.unique(inside[bezier & (inside > 0)]).tolist():
        chosen = np.flatnonzero(bezier & (inside == count))
        rows = max(1, _EVALUATION_CHUNK // count)
        for first in range(0, len(chosen), rows):
            _measure_grid(measuring, chosen[first:first + rows], count)
    chosen = np.flatnonzero(~bezier & (inside > 0))
    counts = inside[chosen]
    sample_segment = np.repeat(chosen, counts)
    first_sample = np.cumsum(counts) - counts
    parameter = (np.arange(len(sample_segment)) - np.repeat(first_sample, counts) + 1.0) / np.repeat(counts + 1.0, counts)
    for start in range(0, len(sample_segment), _EVALUATION_CHUNK):
        chunk = slice(start, start + _EVALUATION_CHUNK)
        _measure_samples(measuring, sample_segment[chunk], parameter[chunk])


def _kept(measuring: _Measuring, frames: np.ndarray, segment: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Of points at new ``frames`` taken from `before`'s ``segment`` (arrays of one shape, or
    segment one a row): those to measure, away from where the map takes the segment's keys, and
    of those, those inside the segment of `after` with the same keys."""
    mapped, keys, snap = measuring.mapped, measuring.after.co[:, 0], interpolation.KEY_SNAP
    if frames.ndim == 2:
        segment = segment[:, None]
    keep = np.minimum(np.abs(frames - mapped[segment]), np.abs(mapped[segment + 1] - frames)) >= snap
    return keep, keep & (frames - keys[segment] >= snap) & (keys[segment + 1] - frames >= snap)


def _measure_elsewhere(measuring: _Measuring, frames: np.ndarray, old_values: np.ndarray,
                       segment: np.ndarray) -> None:
    """The points whose new ``frames`` lie outside the segment of `after` with the same keys (a
    snapped key, another curve), found among all of their curve's keys; those within
    interpolation.KEY_SNAP of one are skipped."""
    curve = measuring.curve_of_segment[segment]
    far = interpolation.evaluation.key_distance_many(measuring.after, measuring.offsets, frames, curve) \
        >= interpolation.KEY_SNAP
    values = interpolation.evaluate_many(measuring.after, measuring.offsets, frames[far], curve[far])
    np.maximum.at(measuring.segment_max, segment[far], np.abs(values - old_values[far]))


def _measure_grid(measuring: _Measuring, segment: np.ndarray, count: int) -> None:
    """_measure_samples on Bézier segments ``segment`` (Bézier on both sides), ``count`` points
    each, at the parameters j/(count + 1), as a grid (segments × points): each segment's
    polynomials are worked out once, not once a point."""
    parameter = np.arange(1.0, count + 1.0) / (count + 1.0)
    old_x, old_y, new_x, new_y = (tuple(column[:, None] for column in polynomial)
                                  for side in (measuring.before, measuring.after)
                                  for polynomial in interpolation.evaluation.bezier_polynomials(side, segment))
    old_frames = interpolation.evaluation.horner(old_x, parameter)
    old_values = interpolation.evaluation.horner(old_y, parameter)
    frames = _by_curve(measuring.groups, old_frames, measuring.curve_of_segment[segment])
    keep, same = _kept(measuring, frames, segment)
    solved = interpolation.evaluation.solve_near(*new_x, frames, parameter)
    difference = np.where(same, np.abs(interpolation.evaluation.horner(new_y, solved) - old_values), 0.0)
    np.maximum.at(measuring.segment_max, segment, difference.max(axis=1))
    rows, columns = np.nonzero(keep & ~same)
    if len(rows):
        _measure_elsewhere(measuring, frames[rows, columns], old_values[rows, columns], segment[rows])


def _measure_samples(measuring: _Measuring, segment: np.ndarray, parameter: np.ndarray) -> None:
    """Raise measuring.segment_max to |after(f(t)) − before(t)| at the points of `before`'s
    segments ``segment`` at ``parameter``: t and before(t) follow from the parameter with no
    solve, f(t) by the curve's map, and after is solved there from the same parameter, on the
    segment with the same keys, where f(t) lies. A point within interpolation.KEY_SNAP of a key of
    either curve (in new frames) is skipped: there Blender shows the key's own value, an artifact
    of its evaluator rather than of the retime."""
    old_frames, old_values = interpolation.evaluation.segment_points(measuring.before, segment, parameter)
    frames = _by_curve(measuring.groups, old_frames, measuring.curve_of_segment[segment])
    keep, same = _kept(measuring, frames, segment)
    new_values = interpolation.evaluation.segment_values(measuring.after, frames[same], segment[same], parameter[same])
    np.maximum.at(measuring.segment_max, segment[same], np.abs(new_values - old_values[same]))
    other = keep & ~same
    if other.any():
        _measure_elsewhere(measuring, frames[other], old_values[other], segment[other])


def _unevaluated(keys: interpolation.Keys) -> np.ndarray:
    """Which segments have an easing interpolation.evaluate does not compute (BACK, ELASTIC, ...)."""
    return ~np.isin(keys.interpolation[:-1], interpolation.EVALUATED)


def unmeasured_segments(keys: interpolation.Keys, time_map: TimeMap) -> int:
    """How many of the key segments max_deviation leaves unmeasured: those whose easing
    interpolation.evaluate does not compute (BACK, BOUNCE, ELASTIC, ...) where the retime may not
    reproduce them exactly (the map is not affine over them). Under an affine map every easing
    maps exactly: Blender evaluates it at the fraction of its segment's duration, which the map
    keeps (ELASTIC's period, in frames, follows with stretched_lengths)."""
    keys = _keys(keys)
    if len(keys.co) < 2:
        return 0
    return int(np.count_nonzero(_inexact_segments(keys, _time_map(time_map)) & _unevaluated(keys)))


def stretched_lengths(before: interpolation.Keys, after: interpolation.Keys, lengths: npt.ArrayLike) -> np.ndarray:
    """Frame lengths that belong to each key's segment (an ELASTIC key's period) once the keys
    `before` are retimed to `after`: each scaled by its segment's stretch,
    (t′_{k+1} − t′_k)/(t_{k+1} − t_k); the last key's, which has no segment, stays. Exact where
    the segment's map is affine, as it then is for every easing."""
    before, after = _keys(before), _keys(after)
    if len(after.co) != len(before.co):
        raise ValueError(f"after: must have as many keys as before ({len(before.co)}), got {len(after.co)}")
    values = _frames(lengths, "lengths")
    if values.shape != (len(before.co),):
        raise ValueError(f"lengths must be one per key ({len(before.co)}), got shape {values.shape}")
    stretch = np.ones(len(values))
    stretch[:-1] = np.diff(after.co[:, 0]) / np.diff(before.co[:, 0])
    return values * stretch


def _inexact_segments(keys: interpolation.Keys, time_map: TimeMap) -> np.ndarray:
    """Which key segments a retime by ``time_map`` may not reproduce exactly.

    Retiming writes each Bézier segment's frames as the cubic Hermite interpolant of f at its two
    keys (key frames through f, handle offsets scaled by f′). That is f itself when f is affine on
    the segment, and also when f is one cubic there and the segment's frame runs linearly in its
    Bézier parameter (handles at thirds, the Hermite case). Constant segments are always exact;
    other interpolations (linear, easing) only where f is affine."""
    frames = keys.co[:, 0]
    pieces = time_map.pieces()
    if pieces is None:
        return np.ones(len(frames) - 1, dtype=bool)
    breakpoints, degree = pieces
    start, end = frames[:-1], frames[1:]
    inside = np.searchsorted(breakpoints, end, side="left") > np.searchsorted(breakpoints, start, side="right")
    duration = end - start
    # Keys come back from Blender in float32: "at thirds" allows that rounding at these frames.
    slack = 1e-6 * duration + 4 * np.finfo(np.float32).eps * np.maximum(np.abs(start), np.abs(end))
    thirds = (np.abs(keys.handle_right[:-1, 0] - (start + duration / 3)) <= slack) & (
        np.abs(keys.handle_left[1:, 0] - (end - duration / 3)) <= slack
    )
    interpolation_kind = keys.interpolation[:-1]
    cubic_exact = (degree <= 3) & (interpolation_kind == interpolation.INTERPOLATION_BEZIER) & thirds
    exact = (interpolation_kind == interpolation.INTERPOLATION_CONSTANT) | (~inside & ((degree == 1) | cubic_exact))
    return ~exact


def retimed_range(start: float, end: float, time_map: TimeMap) -> tuple[float, float]:
    """(f(start), f(end)) for a scene or preview range (end >= start, both finite); the caller
    rounds them if it writes Blender's integer frame_start/frame_end."""
    first, last = checks.finite(start, "start"), checks.finite(end, "end")
    if last < first:
        raise ValueError(f"end must be >= start, got {_text(first)}..{_text(last)}")
    new_start, new_end = _time_map(time_map)(np.array([first, last]))
    return float(new_start), float(new_end)


def retime_frames(frames: npt.ArrayLike, time_map: TimeMap) -> np.ndarray:
    """f(t) for loose frames (markers, NLA strip ends): time_map(frames), with time_map checked."""
    return _time_map(time_map)(frames)
