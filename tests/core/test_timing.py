"""Specification of core.timing: time maps, retimed keys, frame rates, the sub-frame policy.

Expected values are worked out here from first principles: the affine formula typed out, exact
Fractions for frame rates, hand-computed piecewise-linear speed ramps, Fritsch–Butland's weighted
harmonic mean for pin slopes, central differences for derivatives, and Blender's own evaluation of
the curves (interpolation.evaluate) before and after. Key spacing is uneven throughout.
"""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction as F

import numpy as np
import pytest

from core import interpolation, timing

#: Uneven frames, negative ones included, with a peak, a dip and a fall.
FRAMES = np.array([-3.0, 1.0, 2.5, 7.0, 8.0, 15.5, 21.0, 30.0])
VALUES = np.array([0.0, 2.0, 1.5, 4.0, 3.0, -1.0, 0.5, 2.0])
VALUE_RANGE = float(np.ptp(VALUES))

#: Pins (old, new) with uneven spans and speeds: 1.5x slower, then 2x faster, then 2x slower.
PINS = [(0.0, 0.0), (10.0, 15.0), (30.0, 30.0), (45.0, 60.0)]


def catmull_rom(frames: np.ndarray = FRAMES, values: np.ndarray = VALUES) -> interpolation.Keys:
    """A Catmull-Rom curve planned by the interpolation core: ALIGNED handles at thirds."""
    return interpolation.plan("CATMULL_ROM", interpolation.Keys.from_points(frames, values)).keys


def dense_keys(landmarks: list[float], start: float, stop: float) -> interpolation.Keys:
    """Uneven keys about 0.7–2 frames apart from start to stop, with a key on every landmark (pin
    or ramp boundary), so no key segment straddles one and every segment's time map is smooth."""
    grid = start + np.cumsum(np.random.default_rng(7).uniform(0.7, 2.0, 200))
    grid = grid[grid <= stop]
    if landmarks:
        grid = grid[np.min(np.abs(grid[:, None] - np.array(landmarks)[None, :]), axis=1) > 0.3]
    frames = np.union1d(grid, landmarks)
    return catmull_rom(frames, np.sin(0.4 * frames) + 0.1 * frames)


def float32_steps(frames: np.ndarray) -> np.ndarray:
    """The float32 spacing at each frame: what Blender can tell apart there."""
    return np.spacing(np.abs(frames).astype(np.float32)).astype(float)


def away_from_keys(frames: np.ndarray, *key_frame_sets: np.ndarray) -> np.ndarray:
    """Blender shows a key's own value within KEY_SNAP of it; comparing two timings there would
    compare that snap, not the curves, so samples that close to any key are dropped."""
    keep = np.ones(frames.shape, dtype=bool)
    for key_frames in key_frame_sets:
        keep &= np.min(np.abs(frames[:, None] - key_frames[None, :]), axis=1) > 1e-3
    return keep


def assert_same_keys_within_float32(restored: interpolation.Keys, original: interpolation.Keys):
    for name in ("co", "handle_left", "handle_right"):
        got, want = getattr(restored, name), getattr(original, name)
        error = np.abs(got[:, 0] - want[:, 0])
        worst = int(np.argmax(error / float32_steps(want[:, 0])))
        assert np.all(error <= float32_steps(want[:, 0])), (
            f"{name} frame of key {worst}: {got[worst, 0]!r} != {want[worst, 0]!r}"
        )
        # Values never change, so they come back bit for bit.
        np.testing.assert_array_equal(got[:, 1], want[:, 1], err_msg=f"{name} values")


# --- AffineMap --------------------------------------------------------------------------------


def test_affine_map_is_pivot_plus_scaled_distance_plus_offset():
    time_map = timing.AffineMap(1.25, pivot=10.0, offset=-4.0)
    t = np.array([-30.0, 0.0, 10.0, 17.5, 1e6])
    # math to illustrate: f(t) = 10 + 1.25·(t − 10) − 4
    np.testing.assert_allclose(time_map(t), 10.0 + 1.25 * (t - 10.0) - 4.0, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(time_map.derivative(t, "LEFT"), np.full(5, 1.25))
    np.testing.assert_allclose(time_map.inverse(time_map(t)), t, rtol=1e-15, atol=1e-12)
    inverse = time_map.inverted()
    assert isinstance(inverse, timing.AffineMap)
    np.testing.assert_allclose(inverse(time_map(t)), t, rtol=1e-15, atol=1e-12)


def test_time_maps_accept_scalars_and_keep_array_shapes():
    for time_map in (
        timing.AffineMap(2.0),
        timing.PinMap(PINS),
        timing.SpeedRamp([(0, 10, 2)]),
        timing.PinMap(PINS).inverted(),
    ):
        value = time_map(5.0)
        assert isinstance(value, np.ndarray) and value.shape == ()
        assert time_map.derivative(5.0).shape == () and time_map.inverse(5.0).shape == ()
        grid = np.arange(12.0).reshape(3, 4)
        assert time_map(grid).shape == time_map.derivative(grid, "LEFT").shape == (3, 4)


# --- frame rates ------------------------------------------------------------------------------


def test_frame_rates_are_the_notes_rates_made_exact():
    assert timing.FRAME_RATES == (
        F(24000, 1001), F(24), F(25), F(30000, 1001), F(30),
        F(48), F(50), F(60000, 1001), F(60), F(120),
    )  # fmt: skip
    assert all(isinstance(rate, F) for rate in timing.FRAME_RATES)


@pytest.mark.parametrize(
    ("typed", "exact"),
    [
        (23.976, F(24000, 1001)),
        (29.97, F(30000, 1001)),
        (59.94, F(60000, 1001)),
        (29.9705, F(30000, 1001)),  # within 1e-3 of 29.97002997...
        (float(F(30000, 1001)), F(30000, 1001)),
        (np.float32(29.97), F(30000, 1001)),  # Blender's float32 fps_base read back
        (24, F(24)),
        (30.0, F(30)),
        (12.5, F(25, 2)),
        (23.5, F(47, 2)),  # 0.476 from 23.976: not NTSC
        (F(2997, 100), F(2997, 100)),  # a Fraction is exact already
    ],
)
def test_frame_rate_maps_typed_rates_to_exact_ones(typed, exact):
    assert timing.frame_rate(typed) == exact


def test_frame_rate_map_factor_is_exact():
    time_map = timing.FrameRateMap(24, F(30000, 1001))
    assert time_map.exact_factor == F(30000, 1001 * 24)
    assert time_map.factor == float(F(30000, 1001 * 24))
    assert timing.FrameRateMap(29.97, 23.976).exact_factor == F(4, 5)
    assert isinstance(time_map, timing.AffineMap) and time_map.pivot == time_map.offset == 0.0


def test_24_to_30_and_back_is_bit_exact_on_integer_frames():
    forward, back = timing.FrameRateMap(24, 30), timing.FrameRateMap(30, 24)
    frames = np.arange(-200_000, 200_001, dtype=float)
    np.testing.assert_array_equal(back(forward(frames)), frames)
    # Integer frames that map to integers map exactly: every 4th 24 fps frame is a 30 fps frame.
    np.testing.assert_array_equal(forward(frames[::4]), frames[::4] * 5 // 4)
    ntsc = timing.FrameRateMap(F(30000, 1001), F(24000, 1001))
    np.testing.assert_array_equal(ntsc(frames[::5]), frames[::5] * 4 // 5)
    # 24 → 29.97 is ×1250/1001 (no float is that factor): frame 1001·k is frame 1250·k.
    k = np.arange(-150, 151, dtype=float)
    to_ntsc, from_ntsc = timing.FrameRateMap(24, 29.97), timing.FrameRateMap(29.97, 24)
    np.testing.assert_array_equal(to_ntsc(1001 * k), 1250 * k)
    np.testing.assert_array_equal(from_ntsc(1250 * k), 1001 * k)
    # And on an F-curve's keys.
    keys = catmull_rom(np.array([-48.0, -7.0, 0.0, 3.0, 11.0, 40.0, 97.0, 1000.0]), VALUES)
    restored = timing.retime_keys(timing.retime_keys(keys, forward), back)
    np.testing.assert_array_equal(restored.co, keys.co)


def test_frame_rate_map_keeps_its_pivot_and_real_time_after_it():
    # A shot starting at 1001: converting 24 → 30 keeps 1001 and stretches the time after it.
    time_map = timing.FrameRateMap(24, 30, pivot=1001.0)
    frames = np.arange(1001.0, 1300.0)
    np.testing.assert_array_equal(time_map(frames[::4]), 1001 + (frames[::4] - 1001) * 5 // 4)
    np.testing.assert_array_equal(time_map.inverted()(time_map(frames)), frames)
    # Math to illustrate: seconds after the pivot are kept, (t − 1001)/24 = (f(t) − 1001)/30.
    np.testing.assert_allclose((time_map(frames) - 1001) / 30, (frames - 1001) / 24, rtol=0, atol=1e-12)
    assert time_map.inverted().pivot == 1001.0


def test_local_time_map_is_the_scene_map_seen_through_the_strip():
    # A strip that plays action frame t at scene frame 100 + 2t (scale 2, starting at 100).
    scene_map = timing.AffineMap(2.0, pivot=101.0)
    local = timing.LocalTimeMap(scene_map, 2.0, 100.0)
    t = np.array([0.5, 5.5, 10.5])
    # Math to illustrate: action 0.5 shows at scene 101 (the pivot: stays), 5.5 at 111 → 121,
    # which is action 10.5; 10.5 at 121 → 141, action 20.5.
    np.testing.assert_allclose(local(t), [0.5, 10.5, 20.5])
    np.testing.assert_allclose(local.inverse(local(t)), t)
    np.testing.assert_allclose(local.derivative(t), 2.0)
    # Pieces come back in local frames, in order even for a reversed clock.
    pins = timing.PinMap(PINS)
    reversed_clock = timing.LocalTimeMap(pins, -0.5, 20.0)
    breakpoints, degree = reversed_clock.pieces()
    np.testing.assert_allclose(breakpoints, sorted((np.array(PINS)[:, 0] - 20.0) / -0.5))
    assert degree == 3
    frames = np.linspace(-100.0, 60.0, 50)
    assert np.all(np.diff(reversed_clock(frames)) > 0)


def test_local_time_map_swaps_the_sides_of_a_reversed_clock():
    ramp = timing.SpeedRamp([(10.0, 20.0, 2.0)])
    forward, backward = timing.LocalTimeMap(ramp, 1.0, 0.0), timing.LocalTimeMap(ramp, -1.0, 0.0)
    # At scene frame 10 the ramp is 1 from the left, 1/2 from the right; local frame −10 of a
    # reversed clock is scene frame 10, approached from the right when coming from the left.
    assert forward.derivative(10.0, "LEFT") == 1.0 and forward.derivative(10.0, "RIGHT") == 0.5
    assert backward.derivative(-10.0, "LEFT") == 0.5 and backward.derivative(-10.0, "RIGHT") == 1.0


@pytest.mark.parametrize("scale, offset, argument", [(0.0, 1.0, "scale"), (math.nan, 1.0, "scale"),
                                                      (1.0, math.inf, "offset")])
def test_local_time_map_refuses_a_clock_that_is_not_one(scale, offset, argument):
    with pytest.raises(ValueError, match=argument):
        timing.LocalTimeMap(timing.AffineMap(2.0), scale, offset)


@pytest.mark.parametrize("rate", timing.FRAME_RATES, ids=str)
def test_blender_fps_gives_fps_over_base_equal_to_the_rate(rate):
    fps, fps_base = timing.blender_fps(rate)
    assert isinstance(fps, int) and 1 <= fps <= timing.MAX_FPS
    assert abs(fps / fps_base - float(rate)) <= 1e-12


def test_blender_fps_matches_blenders_presets():
    assert timing.blender_fps(29.97) == (30, 1.001)
    assert timing.blender_fps(F(30000, 1001)) == (30, 1.001)
    assert timing.blender_fps(F(24000, 1001)) == (24, 1.001)
    assert timing.blender_fps(24) == (24, 1.0)
    assert timing.blender_fps(25) == (25, 1.0)


@pytest.mark.parametrize(
    ("rate_from", "rate_to"),
    [(24, 30), (24, F(30000, 1001)), (25, 24), (F(30000, 1001), 60), (59.94, 23.976)],
    ids=str,
)
def test_frame_rate_conversion_keeps_the_motion_in_seconds(rate_from, rate_to):
    before = catmull_rom()
    after = timing.retime_keys(before, timing.FrameRateMap(rate_from, rate_to))
    old_rate, new_rate = float(timing.frame_rate(rate_from)), float(timing.frame_rate(rate_to))
    # math to illustrate: a frame f at rate r is f/r seconds, so second s is frame s·r.
    seconds = np.linspace(FRAMES[0] / old_rate - 0.05, FRAMES[-1] / old_rate + 0.05, 4001)
    seconds = seconds[away_from_keys(seconds, FRAMES / old_rate)]
    old = interpolation.evaluate(before, seconds * old_rate)
    new = interpolation.evaluate(after, seconds * new_rate)
    assert np.max(np.abs(new - old)) <= 1e-9 * VALUE_RANGE


def test_affine_retime_keeps_the_motion_exactly():
    before = catmull_rom()
    after = timing.retime_keys(before, timing.AffineMap(0.8, pivot=4.0, offset=-10.0))
    t = np.linspace(FRAMES[0] - 1, FRAMES[-1] + 1, 4001)
    new_t = 4.0 + 0.8 * (t - 4.0) - 10.0
    t, new_t = t[away_from_keys(t, FRAMES)], new_t[away_from_keys(t, FRAMES)]
    error = interpolation.evaluate(after, new_t) - interpolation.evaluate(before, t)
    assert np.max(np.abs(error)) <= 1e-9 * VALUE_RANGE


# --- round trips ------------------------------------------------------------------------------

ROUND_TRIP_CASES = {
    "affine": (timing.AffineMap(0.8, pivot=5.0, offset=-3.0), []),
    "fps": (timing.FrameRateMap(24, F(30000, 1001)), []),
    "pins-3-ease": (timing.PinMap([(0, 2), (18, 30), (50, 55)], ease=0.3), [0, 18, 50]),
    "pins-4": (timing.PinMap(PINS), [0, 10, 30, 45]),
    "pins-5-ease": (
        timing.PinMap([(-5, -5), (8, 2), (20, 25), (33, 31), (50, 70)], ease=0.9),
        [-5, 8, 20, 33, 50],
    ),
    "ramp": (timing.SpeedRamp([(4, 12, 2.0), (20, 26, 0.5), (26, 31, 3.0)]), [4, 12, 20, 26, 31]),
}


@pytest.mark.parametrize("case", ROUND_TRIP_CASES, ids=str)
def test_retime_then_inverted_map_restores_every_key_and_handle(case):
    time_map, landmarks = ROUND_TRIP_CASES[case]
    keys = dense_keys(landmarks, -8.0, 55.0)
    there = timing.retime_keys(keys, time_map)
    back = timing.retime_keys(there, time_map.inverted())
    assert_same_keys_within_float32(back, keys)
    # The trip really went somewhere.
    assert np.max(np.abs(there.co[:, 0] - keys.co[:, 0])) > 1.0


def test_retime_keeps_values_scales_handles_and_leaves_the_input_alone():
    keys = catmull_rom()
    snapshot = keys.copy()
    after = timing.retime_keys(keys, timing.AffineMap(3.0, pivot=1.0))
    for name in ("co", "handle_left", "handle_right"):
        np.testing.assert_array_equal(getattr(keys, name), getattr(snapshot, name))
        np.testing.assert_array_equal(getattr(after, name)[:, 1], getattr(keys, name)[:, 1])
    new_frames = 1.0 + 3.0 * (FRAMES - 1.0)
    np.testing.assert_allclose(after.co[:, 0], new_frames, rtol=0, atol=1e-12)
    # math to illustrate: handle offsets from the key scale by f′ = 3.
    for name in ("handle_left", "handle_right"):
        offset = getattr(keys, name)[:, 0] - FRAMES
        expected = new_frames + 3.0 * offset
        np.testing.assert_allclose(getattr(after, name)[:, 0], expected, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(after.interpolation, keys.interpolation)
    np.testing.assert_array_equal(after.select, keys.select)


def test_negative_frames_retime_like_any_others():
    frames = np.array([-20.0, -17.0, -12.5, -11.0, -5.0])
    keys = catmull_rom(frames, np.array([1.0, 0.0, 2.0, 1.5, -1.0]))
    after = timing.retime_keys(keys, timing.AffineMap(2.0, pivot=-20.0))
    np.testing.assert_allclose(after.co[:, 0], -20.0 + 2.0 * (frames + 20.0), atol=1e-12)
    fps = timing.retime_keys(keys, timing.FrameRateMap(24, 30))
    np.testing.assert_array_equal(fps.co[:, 0], frames * 1.25)
    assert max(
        timing.max_deviation(keys, after, timing.AffineMap(2.0, pivot=-20.0)),
        timing.max_deviation(keys, fps, timing.FrameRateMap(24, 30)),
    ) <= 1e-9


def test_a_single_key_moves_with_its_handles():
    keys = interpolation.Keys.from_points(np.array([4.0, 8.0]), np.array([1.0, 3.0]))
    single = interpolation.Keys(**{name: getattr(keys, name)[:1] for name in vars(keys)})
    after = timing.retime_keys(single, timing.AffineMap(1.0, offset=6.0))
    np.testing.assert_array_equal(after.co, [[10.0, 1.0]])
    np.testing.assert_allclose(after.handle_right[:, 0], single.handle_right[:, 0] + 6.0)


def test_automatic_handles_are_frozen_so_blender_keeps_them():
    keys = catmull_rom()
    auto, clamped, vector = (
        interpolation.HANDLE_AUTO, interpolation.HANDLE_AUTO_CLAMPED, interpolation.HANDLE_VECTOR
    )
    aligned, free = interpolation.HANDLE_ALIGNED, interpolation.HANDLE_FREE
    keys.handle_left_type[:] = [auto, clamped, vector, free, aligned, auto, auto, auto]
    after = timing.retime_keys(keys, timing.AffineMap(1.5))
    # Blender would recompute automatic handles from the moved keys (a different curve): AUTO and
    # AUTO_CLAMPED are collinear, so ALIGNED; VECTOR handles are not, so FREE.
    assert after.handle_left_type.tolist() == [aligned, aligned, free, free] + [aligned] * 4


# --- PinMap -----------------------------------------------------------------------------------


@pytest.mark.parametrize("ease", [0.0, 0.5, 0.9])
def test_pin_map_passes_through_every_pin_and_always_moves_forward(ease):
    olds, news = np.array(PINS).T
    time_map = timing.PinMap(PINS, ease=ease)
    np.testing.assert_array_equal(time_map(olds), news)
    t = np.linspace(-40.0, 90.0, 200_001)
    assert np.all(np.diff(time_map(t)) > 0)
    assert np.all(time_map.derivative(t) > 0)
    np.testing.assert_allclose(time_map.inverse(time_map(t)), t, rtol=0, atol=1e-9)
    np.testing.assert_allclose(time_map(time_map.inverse(t)), t, rtol=0, atol=1e-9)


@pytest.mark.parametrize("ease", [0.0, 0.6])
def test_pin_map_derivative_is_the_derivative_of_the_map(ease):
    time_map = timing.PinMap(PINS, ease=ease)
    t = np.linspace(-10.0, 55.0, 1301)
    step = 1e-5
    central = (time_map(t + step) - time_map(t - step)) / (2 * step)
    # Off by ~step·f″ jump where a difference straddles a pin (f is C1, not C2), else ~1e-10.
    np.testing.assert_allclose(time_map.derivative(t), central, rtol=1e-5)
    # C1: the same from both sides, at the pins too.
    np.testing.assert_array_equal(time_map.derivative(t, "LEFT"), time_map.derivative(t, "RIGHT"))
    inverse = time_map.inverted()
    np.testing.assert_allclose(inverse.derivative(time_map(t)) * time_map.derivative(t), 1.0)


def test_pin_slopes_are_fritsch_butland_scaled_by_one_minus_ease():
    # math to illustrate: at pin 1, chords Δ0 = 15/10, Δ1 = 15/20 over h0 = 10, h1 = 20;
    # w1 = 2h1 + h0 = 50, w2 = h1 + 2h0 = 40, m = (w1 + w2)/(w1/Δ0 + w2/Δ1).
    interior = (50 + 40) / (50 / 1.5 + 40 / 0.75)
    for ease in (0.0, 0.25, 0.9):
        time_map = timing.PinMap(PINS, ease=ease)
        assert time_map.derivative(10.0) == pytest.approx((1 - ease) * interior, rel=1e-12)
        # Slower at the pins, so faster between them: the span still takes its pinned time.
        assert time_map(20.0) - time_map(10.0) > 0 and time_map(30.0) == 30.0


def test_pin_map_end_slope_stays_positive_and_extends_linearly():
    # PCHIP's end slope ((2h0 + h1)Δ0 − h0Δ1)/(h0 + h1) = (30·0.1 − 10·2.9)/20 < 0 is zeroed;
    # a time map must keep moving, so it is floored at half the end chord: 0.05.
    time_map = timing.PinMap([(0, 0), (10, 1), (20, 30)])
    assert time_map.derivative(0.0) == pytest.approx(0.05, rel=1e-12)
    assert time_map(-10.0) == pytest.approx(-0.5, rel=1e-12)
    assert time_map.inverse(-0.5) == pytest.approx(-10.0, rel=1e-12)
    # The other end keeps PCHIP's own slope ((2·10 + 10)·2.9 − 10·0.1)/20 = 4.3 (below 3Δ1 = 8.7).
    assert time_map.derivative(20.0) == pytest.approx(4.3, rel=1e-12)
    assert time_map(25.0) == pytest.approx(30.0 + 5 * 4.3, rel=1e-12)


def test_one_pin_is_an_offset_and_two_pins_a_straight_line():
    offset = timing.PinMap([(10.0, 25.0)])
    t = np.array([-100.0, 0.0, 10.0, 1e5])
    np.testing.assert_array_equal(offset(t), t + 15.0)
    np.testing.assert_array_equal(offset.derivative(t), np.ones(4))
    line = timing.PinMap([(0.0, 5.0), (20.0, 35.0)])
    np.testing.assert_allclose(line(t), 5.0 + 1.5 * t, rtol=1e-14)
    np.testing.assert_allclose(line.inverse(5.0 + 1.5 * t), t, rtol=1e-14, atol=1e-12)


@pytest.mark.parametrize(
    "pins",
    [
        [(0, 0), (20, 10), (10, 30)],  # old frames out of order
        [(0, 0), (10, 30), (20, 20)],  # new frames out of order
        [(0, 0), (0, 10)],  # an old frame twice
        [(0, 5), (10, 5)],  # a new frame twice
        [(0, 0), (math.nan, 10)],
        [(0, 0), (10, math.inf)],
        [],
        [(0, 1, 2)],
        "pins",
    ],
    ids=["old-order", "new-order", "old-twice", "new-twice", "nan", "inf", "none", "triple", "str"],
)
def test_bad_pins_are_refused_naming_pins(pins):
    with pytest.raises(ValueError, match="pins"):
        timing.PinMap(pins)


@pytest.mark.parametrize("ease", [1.0, -0.1, math.nan, "0.5"])
def test_bad_ease_is_refused(ease):
    with pytest.raises(ValueError, match="ease"):
        timing.PinMap(PINS, ease=ease)


# --- SpeedRamp --------------------------------------------------------------------------------

RAMP = [(10.0, 20.0, 2.0), (30.0, 40.0, 0.5)]


def test_speed_ramp_is_piecewise_linear_and_fixes_the_first_start():
    time_map = timing.SpeedRamp(RAMP)
    # math to illustrate: 10 frames at double speed take 5, 10 at half speed take 20.
    t = np.array([0.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 50.0])
    expected = [0.0, 10.0, 12.5, 15.0, 20.0, 25.0, 35.0, 45.0, 55.0]
    np.testing.assert_array_equal(time_map(t), expected)
    np.testing.assert_array_equal(time_map.inverse(time_map(t)), t)
    # Ranges in any order describe the same ramp.
    np.testing.assert_array_equal(timing.SpeedRamp(RAMP[::-1])(t), time_map(t))
    # Resting at double speed moves the frames before the first range too, half as far from it:
    # 0 → 5; after it 20..30 takes 5 frames and 40..50 another 5: 50 → 15 + 5 + 20 + 5 = 45.
    np.testing.assert_array_equal(timing.SpeedRamp(RAMP, rest=2.0)([0.0, 10.0, 50.0]), [5, 10, 45])


def test_speed_ramp_derivative_is_one_over_speed_and_one_sided_at_boundaries():
    time_map = timing.SpeedRamp(RAMP)
    np.testing.assert_array_equal(time_map.derivative(np.linspace(10.5, 19.5, 7)), 0.5)
    np.testing.assert_array_equal(time_map.derivative(np.linspace(30.5, 39.5, 7)), 2.0)
    np.testing.assert_array_equal(time_map.derivative(np.array([0.0, 25.0, 45.0])), 1.0)
    boundaries = np.array([10.0, 20.0, 30.0, 40.0])
    np.testing.assert_array_equal(time_map.derivative(boundaries, "LEFT"), [1.0, 0.5, 1.0, 2.0])
    np.testing.assert_array_equal(time_map.derivative(boundaries, "RIGHT"), [0.5, 1.0, 2.0, 1.0])
    inverse = time_map.inverted()
    np.testing.assert_array_equal(inverse.derivative(time_map(boundaries), "LEFT"), [1, 2, 1, 0.5])


def test_retime_uses_the_left_derivative_for_left_handles_and_right_for_right():
    frames = np.array([5.0, 20.0, 27.0])
    keys = catmull_rom(frames, np.array([0.0, 1.0, -1.0]))
    keys.handle_left[1] = [17.0, 0.4]
    keys.handle_right[1] = [23.0, 1.6]
    after = timing.retime_keys(keys, timing.SpeedRamp(RAMP))
    # Key 20 → 15; its left handle sits 3 frames back at f′₋ = 0.5, its right 3 ahead at f′₊ = 1.
    assert after.co[1].tolist() == [15.0, 1.0]
    assert after.handle_left[1].tolist() == [15.0 - 0.5 * 3.0, 0.4]
    assert after.handle_right[1].tolist() == [15.0 + 1.0 * 3.0, 1.6]
    # Its two sides now have different slopes per frame: no longer ALIGNED, the others stay.
    free, aligned = interpolation.HANDLE_FREE, interpolation.HANDLE_ALIGNED
    assert keys.handle_left_type.tolist() == [aligned] * 3
    assert after.handle_left_type.tolist() == after.handle_right_type.tolist() == [
        aligned, free, aligned
    ]


def test_ramp_boundaries_on_keys_retime_exactly_and_between_keys_do_not():
    keys = dense_keys([10.0, 20.0, 30.0, 40.0], 0.0, 50.0)
    on_keys = timing.SpeedRamp(RAMP)
    exact = timing.max_deviation(keys, timing.retime_keys(keys, on_keys), on_keys)
    between = timing.SpeedRamp([(10.3, 20.3, 2.0), (30.3, 40.3, 0.5)])
    approximate = timing.max_deviation(keys, timing.retime_keys(keys, between), between)
    assert exact <= 1e-9 < 1e-3 < approximate


def test_handles_a_retime_makes_cross_are_shortened_to_meet():
    keys = catmull_rom(np.array([0.0, 10.0]), np.array([0.0, 3.0]))
    ramp = timing.SpeedRamp([(0.0, 9.0, 1.0), (9.0, 30.0, 0.1)])
    after = timing.retime_keys(keys, ramp)
    # math to illustrate: key 10 → 9 + 10·1 = 19; the right handle of key 0 reaches 10/3 frames at
    # f′ = 1 and the left handle of key 10 reaches back 10/3·10 at f′ = 10: 110/3 > 19 frames. Both
    # shrink by 19/(110/3) = 57/110 along their own direction and meet.
    factor = 57 / 110
    np.testing.assert_allclose(after.co[:, 0], [0.0, 19.0])
    offset_right = keys.handle_right[0] - keys.co[0]
    offset_left = (keys.handle_left[1] - keys.co[1]) * [10.0, 1.0]
    np.testing.assert_allclose(after.handle_right[0], [0.0, 0.0] + factor * offset_right)
    np.testing.assert_allclose(after.handle_left[1], [19.0, 3.0] + factor * offset_left)
    assert after.handle_right[0, 0] == pytest.approx(after.handle_left[1, 0], rel=1e-12)


def test_only_moving_keys_are_retimed():
    keys = catmull_rom()
    moving = np.array([False, False, True, True, True, False, False, False])
    time_map = timing.AffineMap(0.9, pivot=2.5)
    after = timing.retime_keys(keys, time_map, moving)
    whole = timing.retime_keys(keys, time_map)
    for name in ("co", "handle_left", "handle_right", "handle_left_type", "handle_right_type"):
        np.testing.assert_array_equal(getattr(after, name)[moving], getattr(whole, name)[moving])
        np.testing.assert_array_equal(getattr(after, name)[~moving], getattr(keys, name)[~moving])


def test_a_moving_key_beside_a_fixed_one_shortens_only_its_own_handle():
    keys = catmull_rom(np.array([0.0, 10.0, 12.0]), np.array([0.0, 3.0, 5.0]))
    moving = np.array([True, True, False])
    # math to illustrate: ×1.1 about 0 puts key 10 at 11, its right handle 2/3 → 0.7333 frames
    # long, past key 12's left handle at 11.3333. That one stays; the moving one ends there: 1/3
    # frame long, its value offset shrunk alike (slope kept).
    after = timing.retime_keys(keys, timing.AffineMap(1.1), moving)
    offset = keys.handle_right[1] - keys.co[1]
    np.testing.assert_array_equal(after.handle_left[2], keys.handle_left[2])
    expected = [11.0 + 1 / 3, 3.0 + offset[1] * (1 / 3) / (1.1 * offset[0])]
    np.testing.assert_allclose(after.handle_right[1], expected, rtol=1e-12)
    # ×1.15 puts key 10 at 11.5: the fixed handle alone reaches past it, so both shrink to meet.
    after = timing.retime_keys(keys, timing.AffineMap(1.15), moving)
    assert after.handle_right[1, 0] == pytest.approx(after.handle_left[2, 0], rel=1e-12)
    assert after.handle_left[2, 0] > keys.handle_left[2, 0]
    right_offset = keys.handle_right[1] - keys.co[1]
    left_offset = keys.handle_left[2] - keys.co[2]
    expected_slopes = (right_offset[1] / (1.15 * right_offset[0]), left_offset[1] / left_offset[0])
    got_offsets = (after.handle_right[1] - after.co[1], after.handle_left[2] - after.co[2])
    for got, expected_slope in zip(got_offsets, expected_slopes):
        assert got[1] / got[0] == pytest.approx(expected_slope, rel=1e-12)


def test_moving_keys_may_not_pass_fixed_ones():
    moving = np.zeros(len(FRAMES), dtype=bool)
    moving[0] = True
    with pytest.raises(ValueError, match=r"keys: .*frames -3 and 1 .*out of order"):
        timing.retime_keys(catmull_rom(), timing.AffineMap(1.0, offset=5.0), moving)


@pytest.mark.parametrize("moving", [np.ones(3, dtype=bool), np.ones(len(FRAMES), dtype=int)])
def test_bad_moving_masks_are_refused(moving):
    with pytest.raises(ValueError, match="moving"):
        timing.retime_keys(catmull_rom(), timing.AffineMap(2.0), moving)
    with pytest.raises(ValueError, match="moving"):
        timing.snap_keys(catmull_rom(), "SNAP", "REFUSE", moving)


# --- refused results --------------------------------------------------------------------------


def test_keys_squeezed_closer_than_blenders_merge_distance_are_refused():
    keys = catmull_rom()
    with pytest.raises(ValueError, match=r"keys: .*frames 7 and 8 .*closer than 0.01"):
        timing.retime_keys(keys, timing.AffineMap(0.009))
    # 0.011 keeps every gap (the smallest is 1 frame) at 0.011 frames: allowed.
    assert len(timing.retime_keys(keys, timing.AffineMap(0.011)).co) == len(FRAMES)


def test_keys_float32_would_merge_at_large_frames_are_refused():
    # 800000 → 1000000 and 800000.016 → 1000000.02; float32 steps 1/16 frame there, so both are
    # stored as 1000000.0 although they are 0.02 frames apart in float64.
    frames = np.array([799_990.0, 800_000.0, 800_000.016, 800_010.0])
    keys = catmull_rom(frames, np.array([0.0, 1.0, 2.0, 0.0]))
    with pytest.raises(ValueError, match=r"keys: .*frames 800000 and 800000.016 .*float32"):
        timing.retime_keys(keys, timing.FrameRateMap(24, 30))
    # A quarter frame apart survives float32 there.
    frames[2] = 800_000.2
    after = timing.retime_keys(catmull_rom(frames, VALUES[:4]), timing.FrameRateMap(24, 30))
    assert np.all(np.diff(after.co[:, 0].astype(np.float32)) > 0)


def test_bad_keys_and_time_maps_are_refused():
    with pytest.raises(ValueError, match="keys"):
        timing.retime_keys({"co": FRAMES}, timing.AffineMap(2.0))
    unsorted = catmull_rom()
    unsorted.co[[2, 3]] = unsorted.co[[3, 2]]
    with pytest.raises(ValueError, match="keys: frames must be strictly increasing"):
        timing.retime_keys(unsorted, timing.AffineMap(2.0))
    with pytest.raises(ValueError, match="time_map"):
        timing.retime_keys(catmull_rom(), lambda t: 2 * t)


# --- bad input: one argument at a time --------------------------------------------------------


@pytest.mark.parametrize("factor", [0.0, -1.0, math.nan, math.inf, -math.inf, True, "2"])
def test_bad_factor_is_refused(factor):
    with pytest.raises(ValueError, match="factor"):
        timing.AffineMap(factor)


def test_factor_message_says_what_is_allowed():
    with pytest.raises(ValueError, match=r"^factor must be > 0 and finite, got nan$"):
        timing.AffineMap(math.nan)


@pytest.mark.parametrize(("argument", "value"), [("pivot", math.nan), ("offset", math.inf)])
def test_bad_pivot_or_offset_is_refused(argument, value):
    with pytest.raises(ValueError, match=argument):
        timing.AffineMap(2.0, **{argument: value})


@pytest.mark.parametrize("rate", [0, 0.0, -24, math.nan, math.inf, F(-1, 2), True, "24"])
def test_bad_frame_rates_are_refused(rate):
    with pytest.raises(ValueError, match="rate_from"):
        timing.FrameRateMap(rate, 30)
    with pytest.raises(ValueError, match="rate_to"):
        timing.FrameRateMap(24, rate)
    with pytest.raises(ValueError, match="value"):
        timing.frame_rate(rate)
    with pytest.raises(ValueError, match="rate"):
        timing.blender_fps(rate)


@pytest.mark.parametrize(
    "ranges",
    [
        [(10, 20, 2), (15, 30, 1)],  # overlapping
        [(10, 20, 0)],
        [(10, 20, -1)],
        [(10, 20, math.nan)],
        [(20, 10, 2)],  # ends before it starts
        [(10, 10, 2)],
        [(10, math.inf, 2)],
        [],
        [(10, 20)],
        5,
    ],
)
def test_bad_speed_ranges_are_refused_naming_ranges(ranges):
    with pytest.raises(ValueError, match="ranges"):
        timing.SpeedRamp(ranges)


@pytest.mark.parametrize("rest", [0.0, -1.0, math.nan])
def test_bad_rest_speed_is_refused(rest):
    with pytest.raises(ValueError, match="rest"):
        timing.SpeedRamp(RAMP, rest=rest)


def test_bad_frames_and_sides_are_refused():
    time_map = timing.AffineMap(2.0)
    with pytest.raises(ValueError, match="frames"):
        time_map(np.array([1.0, math.nan]))
    with pytest.raises(ValueError, match="frames"):
        time_map.inverse("ten")
    with pytest.raises(ValueError, match="side"):
        time_map.derivative(1.0, side="BOTH")


# --- snapping ---------------------------------------------------------------------------------


def keys_at(frames: list[float]) -> interpolation.Keys:
    values = np.arange(len(frames), dtype=float) ** 2
    return catmull_rom(np.array(frames), values)


def test_snap_moves_keys_to_the_nearest_frame_with_their_handles():
    keys = keys_at([-11.5, 0.0, 4.6, 10.4, 20.0, 32.5])
    result = timing.snap_keys(keys, "SNAP")
    # Halves go up (toward +∞), as floor(t + 1/2): −11.5 → −11, 32.5 → 33 (not to even).
    expected = np.array([-11.0, 0.0, 5.0, 10.0, 20.0, 33.0])
    np.testing.assert_array_equal(result.keys.co[:, 0], expected)
    shift = expected - keys.co[:, 0]
    for name in ("handle_left", "handle_right"):
        moved = getattr(keys, name)[:, 0] + shift
        np.testing.assert_allclose(getattr(result.keys, name)[:, 0], moved, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(getattr(result.keys, name)[:, 1], getattr(keys, name)[:, 1])
    np.testing.assert_array_equal(result.keys.co[:, 1], keys.co[:, 1])
    assert (result.moved, result.kept_subframe) == (4, 0)


def test_keep_returns_the_keys_as_they_are():
    keys = keys_at([0.0, 4.6, 10.4, 20.0])
    result = timing.snap_keys(keys, "KEEP")
    for name in ("co", "handle_left", "handle_right"):
        np.testing.assert_array_equal(getattr(result.keys, name), getattr(keys, name))
    assert (result.moved, result.kept_subframe) == (0, 2)


def test_keys_snapping_onto_one_frame_are_refused_with_their_frames():
    keys = keys_at([0.0, 9.6, 10.4, 20.0])
    with pytest.raises(timing.KeyCollision) as caught:
        timing.snap_keys(keys, "SNAP")
    assert isinstance(caught.value, ValueError)
    assert str(caught.value) == "keys at frames 9.6 and 10.4 would both snap to frame 10"
    assert caught.value.frames == (9.6, 10.4) and caught.value.frame == 10
    with pytest.raises(timing.KeyCollision, match=r"^keys at frames 9.6, 10 and 10.4 would all"):
        timing.snap_keys(keys_at([9.6, 10.0, 10.4]), "SNAP", "REFUSE")


def test_keep_subframe_leaves_colliding_keys_where_they_were():
    keys = keys_at([0.0, 4.6, 9.6, 10.4, 20.2, 21.0])
    result = timing.snap_keys(keys, "SNAP", collisions="KEEP_SUBFRAME")
    np.testing.assert_array_equal(result.keys.co[:, 0], [0.0, 5.0, 9.6, 10.4, 20.0, 21.0])
    assert (result.moved, result.kept_subframe) == (2, 2)


def test_only_moving_keys_snap_and_may_not_pass_fixed_ones():
    keys = keys_at([0.0, 4.6, 10.3, 10.45, 20.2])
    moving = np.array([True, False, False, True, True])
    with pytest.raises(timing.KeyCollision, match=r"^keys at frames 10.3 and 10.45 would collide"):
        timing.snap_keys(keys, "SNAP", "REFUSE", moving)
    result = timing.snap_keys(keys, "SNAP", "KEEP_SUBFRAME", moving)
    np.testing.assert_array_equal(result.keys.co[:, 0], [0.0, 4.6, 10.3, 10.45, 20.0])
    assert (result.moved, result.kept_subframe) == (1, 1)


def test_snapping_never_changes_the_key_count_or_order():
    rng = np.random.default_rng(3)
    for _ in range(200):
        frames = np.cumsum(rng.uniform(0.05, 1.5, 30)) - 10.0
        keys = keys_at(list(frames))
        moving = rng.uniform(size=30) < 0.8
        result = timing.snap_keys(keys, "SNAP", collisions="KEEP_SUBFRAME", moving=moving)
        new = result.keys.co[:, 0]
        assert len(new) == len(frames) and np.all(np.diff(new) >= interpolation.KEY_MERGE_DISTANCE)
        # Every key is either on its nearest whole frame or exactly where it was.
        assert np.all((new == np.floor(frames + 0.5)) | (new == frames))
        np.testing.assert_array_equal(new[~moving], frames[~moving])
        assert result.moved + result.kept_subframe <= len(frames)
        assert np.all(result.keys.handle_right[:-1, 0] <= result.keys.handle_left[1:, 0])


@pytest.mark.parametrize(("argument", "policy", "collisions"), [
    ("policy", "ROUND", "REFUSE"), ("collisions", "SNAP", "MERGE")
])  # fmt: skip
def test_bad_snap_options_are_refused(argument, policy, collisions):
    with pytest.raises(ValueError, match=argument):
        timing.snap_keys(keys_at([0.0, 1.5]), policy, collisions)


# --- deviation, ranges and loose frames -------------------------------------------------------


def test_max_deviation_measures_a_known_mismatch():
    linear = interpolation.INTERPOLATION_LINEAR
    before = interpolation.Keys.from_points(np.array([0.0, 5.0, 10.0]), np.array([0.0, 5.0, 10.0]),
                                            interpolation=linear)  # fmt: skip
    after = timing.retime_keys(before, timing.AffineMap(2.0))
    assert timing.max_deviation(before, after, timing.AffineMap(2.0)) <= 1e-12
    # math to illustrate: measured against the identity, after(t′) = t′/2 but before(t′) =
    # min(t′, 10); they differ most at t′ = 10 (an after key): |5 − 10| = 5.
    assert timing.max_deviation(before, after, timing.AffineMap(1.0)) == pytest.approx(5.0)


@pytest.mark.parametrize("count", [0, 1])
def test_max_deviation_of_a_lone_key_is_zero(count):
    keys = catmull_rom(np.array([12.0, 30.0]), np.array([3.5, 1.0]))
    keys = interpolation.Keys(**{name: value[:count] for name, value in vars(keys).items()})
    time_map = timing.PinMap(PINS)
    assert timing.max_deviation(keys, timing.retime_keys(keys, time_map), time_map) == 0.0


def test_max_deviation_refuses_curves_of_different_lengths():
    keys = catmull_rom()
    with pytest.raises(ValueError, match="after: must have as many keys as before"):
        timing.max_deviation(keys, catmull_rom(FRAMES[:4], VALUES[:4]), timing.AffineMap(1.0))


def test_max_deviation_is_not_fooled_by_blenders_key_snap():
    # With 2000 samples over new frames 0..1999 the samples are the whole frames, and frame 700
    # lies 7.5e-5 from the retimed key at 700.000075, where Blender shows that key's value 1000;
    # its old frame 1400 lies 1.5e-4 from the old key, outside KEY_SNAP, where the curve (slope
    # 0.75) is 1.1e-4 lower. That is the evaluator's snap, not a retiming error: not counted.
    before = catmull_rom(np.array([0.0, 1400.00015, 3998.0]), np.array([0.0, 1000.0, 3000.0]))
    time_map = timing.AffineMap(0.5)
    after = timing.retime_keys(before, time_map)
    assert abs(interpolation.evaluate(after, 700.0) - interpolation.evaluate(before, 1400.0)) > 1e-4
    assert timing.max_deviation(before, after, time_map, samples=2000) <= 1e-9


def test_max_deviation_reports_the_real_error_of_a_pin_map():
    time_map = timing.PinMap(PINS, ease=0.5)
    errors = []
    for count in (12, 48):
        frames = np.linspace(0.0, 45.0, count) + np.linspace(0.0, 0.3, count) ** 2
        keys = catmull_rom(frames, np.sin(0.3 * frames))
        errors.append(timing.max_deviation(keys, timing.retime_keys(keys, time_map), time_map))
    # Cubic keys cannot follow a retimed cubic exactly, but the error shrinks with denser keys.
    assert errors[0] > 1e-3 and errors[1] < errors[0] / 4


def test_max_deviation_refuses_bad_samples():
    keys = catmull_rom()
    with pytest.raises(ValueError, match="samples"):
        timing.max_deviation(keys, keys, timing.AffineMap(1.0), samples=1)


def test_retimed_range_and_loose_frames():
    fps = timing.FrameRateMap(24, 30)
    assert timing.retimed_range(1, 250, fps) == (1.25, 312.5)
    np.testing.assert_array_equal(timing.retime_frames([0, 48, -96], fps), [0.0, 60.0, -120.0])
    with pytest.raises(ValueError, match="end"):
        timing.retimed_range(10, 5, fps)
    with pytest.raises(ValueError, match="start"):
        timing.retimed_range(math.nan, 5, fps)
    with pytest.raises(ValueError, match="time_map"):
        timing.retime_frames([1.0], 1.25)


def test_max_deviation_samples_only_where_a_retime_can_deviate() -> None:
    # Math to illustrate: a retimed Bézier segment's frames are the Hermite interpolant of f at its
    # keys, which is f itself where f is one cubic and the handles sit at thirds. So only segments
    # with a pin strictly inside deviate, and a dense brute-force check must agree with the targeted one.
    frames = np.array([1.0, 4.0, 5.5, 11.0, 12.0, 20.0, 26.0])
    values = np.array([0.0, 3.0, 2.5, -1.0, 0.5, 2.0, 0.0])
    before = interpolation.plan("CATMULL_ROM", interpolation.Keys.from_points(frames, values)).keys
    for pins in (((1.0, 1.0), (8.0, 12.0), (26.0, 28.0)), ((1.0, 1.0), (11.0, 15.0), (26.0, 28.0))):
        time_map = timing.PinMap(pins)
        after = timing.retime_keys(before, time_map)
        dense = np.linspace(after.co[0, 0], after.co[-1, 0], 200_001)
        # Away from the keys, where evaluate() returns a key's own value within KEY_SNAP of it.
        dense = dense[np.min(np.abs(dense[:, None] - after.co[None, :, 0]), axis=1) > 1e-3]
        brute = np.max(np.abs(interpolation.evaluate(after, dense)
                              - interpolation.evaluate(before, time_map.inverse(dense))))
        assert timing.max_deviation(before, after, time_map) == pytest.approx(brute, rel=1e-3, abs=1e-9)
    # The second set of pins sits on keys: every segment lies on one cubic of f, so it is exact.
    assert brute < 1e-9


# --- easings and modifiers ----------------------------------------------------------------------


def _eased(frames: np.ndarray, mode: int) -> interpolation.Keys:
    keys = catmull_rom(frames, VALUES[: len(frames)])
    keys.interpolation[:] = mode
    return keys


def test_easings_evaluate_cannot_compute_map_exactly_under_affine_maps_and_are_counted_otherwise():
    back = 3  # Blender's BACK; evaluate() does not compute it
    keys = _eased(FRAMES, back)
    affine = timing.AffineMap(1.5, pivot=2.0)
    assert timing.unmeasured_segments(keys, affine) == 0
    assert timing.max_deviation(keys, timing.retime_keys(keys, affine), affine) <= 1e-12
    # A pin between keys bends time inside the segments it falls in: those cannot be measured.
    pins = timing.PinMap([(-3.0, -3.0), (5.0, 9.0), (30.0, 30.0)])
    assert timing.unmeasured_segments(keys, pins) == len(FRAMES) - 1
    # Pins inside the Bézier segment 2.5..7 and the eased one 8..15.5: the first is measured
    # (a real, positive deviation), the second counted.
    pins = timing.PinMap([(-3.0, -3.0), (5.0, 9.0), (10.0, 13.0), (30.0, 30.0)])
    mixed = catmull_rom()
    mixed.interpolation[4] = back
    assert 0 < timing.max_deviation(mixed, timing.retime_keys(mixed, pins), pins) < np.inf
    assert timing.unmeasured_segments(mixed, pins) == 1


def test_stretched_lengths_follow_each_segment():
    keys = catmull_rom()
    after = timing.retime_keys(keys, timing.PinMap(PINS))
    periods = np.full(len(FRAMES), 4.1)
    stretched = timing.stretched_lengths(keys, after, periods)
    # Math to illustrate: each period grows as its segment does; the last key has no segment.
    np.testing.assert_allclose(stretched[:-1], 4.1 * np.diff(after.co[:, 0]) / np.diff(FRAMES))
    assert stretched[-1] == 4.1
    with pytest.raises(ValueError, match="lengths must be one per key"):
        timing.stretched_lengths(keys, after, periods[:-1])


def test_affine_fit_is_the_map_itself_when_affine_and_its_chord_otherwise():
    from core import modifier_time

    assert modifier_time.affine_fit(timing.AffineMap(2.0, pivot=3.0), FRAMES) == pytest.approx((2.0, -3.0))
    pins = timing.PinMap(PINS)
    slope, offset = modifier_time.affine_fit(pins, FRAMES)
    ends = pins(FRAMES[[0, -1]])
    np.testing.assert_allclose(slope * FRAMES[[0, -1]] + offset, ends)
    # One key: the tangent line there.
    slope, offset = modifier_time.affine_fit(pins, [12.0])
    assert slope == pytest.approx(float(pins.derivative(12.0))) and slope * 12 + offset == pytest.approx(float(pins(12.0)))


def test_generator_polynomials_in_new_time_are_the_old_ones_at_the_old_time():
    from core import modifier_time

    slope, offset = 1.5, -4.0
    t = np.linspace(-10.0, 30.0, 9)
    new_t = slope * t + offset
    expanded = [0.5, -2.0, 0.25, 0.01]
    moved = modifier_time.polynomial_in_new_time(expanded, slope, offset)
    assert len(moved) == len(expanded)
    np.testing.assert_allclose(np.polynomial.polynomial.polyval(new_t, moved),
                               np.polynomial.polynomial.polyval(t, expanded), rtol=1e-12, atol=1e-12)
    # Factorised as Blender stores it: Π (a_i·t + b_i).
    pairs = [2.0, 1.0, -0.5, 3.0]
    moved = modifier_time.factors_in_new_time(pairs, slope, offset).reshape(-1, 2)
    before = np.prod([a * t + b for a, b in np.reshape(pairs, (-1, 2))], axis=0)
    after = np.prod([a * new_t + b for a, b in moved], axis=0)
    np.testing.assert_allclose(after, before, rtol=1e-12)


KEY_FIELDS = ("co", "handle_left", "handle_right", "interpolation", "easing", "handle_left_type",
              "handle_right_type", "select")


def laid_out(curves: list) -> interpolation.Keys:
    """Curves' keys end to end, as max_deviations takes them."""
    return interpolation.Keys(**{name: np.concatenate([getattr(keys, name) for keys in curves]) for name in KEY_FIELDS})


def test_max_deviations_of_many_curves_is_max_deviation_of_each() -> None:
    # Curves of every sort laid end to end: smooth and eased keys, a segment evaluate() cannot
    # compute, a lone key, pins on keys (exact) and between them, curves on another clock.
    rng = np.random.default_rng(4)
    pins = timing.PinMap([(0.0, 0.0), (9.3, 14.0), (40.0, 44.0)])
    local = timing.LocalTimeMap(pins, 0.5, 3.0)
    befores, maps = [], []
    for index, count in enumerate([7, 1, 12, 2, 30, 5, 9]):
        frames = 1.0 + np.cumsum(rng.uniform(0.4, 3.0, count))
        if count == 1:
            pair = catmull_rom(np.array([frames[0], frames[0] + 1.0]), np.array([1.5, 1.5]))
            keys = interpolation.Keys(**{name: getattr(pair, name)[:1] for name in KEY_FIELDS})
        else:
            keys = catmull_rom(frames, rng.normal(0.0, 2.0, count))
        if index == 4:
            keys.interpolation[3] = 3  # BACK: not evaluated, counted
            keys.interpolation[6] = interpolation.INTERPOLATION_SINE
            keys.interpolation[8] = interpolation.INTERPOLATION_LINEAR
        befores.append(keys)
        maps.append(local if index % 3 == 2 else pins)
    afters = [timing.retime_keys(keys, time_map) for keys, time_map in zip(befores, maps)]
    offsets = np.concatenate([[0], np.cumsum([len(keys.co) for keys in befores])])

    deviations, unmeasured = timing.max_deviations(laid_out(befores), laid_out(afters), offsets, maps)
    for index, (before, after, time_map) in enumerate(zip(befores, afters, maps)):
        expected = timing.max_deviation(before, after, time_map)
        assert deviations[index] == pytest.approx(expected, rel=1e-9, abs=1e-12), index
        assert unmeasured[index] == timing.unmeasured_segments(before, time_map), index
    assert unmeasured[4] == 1 and deviations.max() > 1e-4  # the comparison has something to compare


def _brute_deviation(before, after, time_map) -> float:
    """max |after(t′) − before(f⁻¹(t′))| on a dense grid of new frames, away from every key of
    either curve (where Blender shows a key's own value), and at after's own keys."""
    mapped = time_map(before.co[:, 0])
    dense = np.linspace(min(after.co[0, 0], mapped[0]), max(after.co[-1, 0], mapped[-1]), 40_001)
    landmarks = np.concatenate([after.co[:, 0], mapped])
    dense = dense[np.min(np.abs(dense[:, None] - landmarks[None, :]), axis=1) > 1e-3]
    frames = np.concatenate([dense, after.co[:, 0]])
    return float(np.max(np.abs(interpolation.evaluate(after, frames)
                               - interpolation.evaluate(before, time_map.inverse(frames)))))


def test_max_deviations_finds_the_largest_deviation_a_dense_check_finds() -> None:
    # Curves whose handles sit off the thirds (so pins bend every segment), with linear, sine and
    # constant segments among them; retimed as they are, snapped to whole frames, or compared
    # with another curve altogether; on two clocks. The measurement samples a few points a
    # segment: it must catch nearly all of what 40,000 samples find, and never report more.
    rng = np.random.default_rng(11)
    pins = timing.PinMap([(0.0, 0.0), (13.3, 20.0), (41.0, 47.0)], ease=0.3)
    local = timing.LocalTimeMap(pins, 0.5, 3.0)
    befores, afters, maps = [], [], []
    for index, count in enumerate([40, 9, 25, 60, 3, 17]):
        frames = 1.0 + np.cumsum(rng.uniform(0.5, 2.5, count))
        keys = catmull_rom(frames, rng.normal(0.0, 2.0, count))
        spans = np.diff(frames)
        keys.handle_right[:-1, 0] = frames[:-1] + rng.uniform(0.15, 0.5, count - 1) * spans
        keys.handle_left[1:, 0] = frames[1:] - rng.uniform(0.15, 0.5, count - 1) * spans
        if index == 0:
            keys.interpolation[[4, 11, 20]] = [interpolation.INTERPOLATION_LINEAR,
                                               interpolation.INTERPOLATION_SINE,
                                               interpolation.INTERPOLATION_CONSTANT]
        time_map = local if index == 3 else pins
        after = timing.retime_keys(keys, time_map)
        if index in (1, 3):
            after = timing.snap_keys(after, "SNAP", "KEEP_SUBFRAME").keys
        if index == 5:
            after = dataclasses.replace(after, co=after.co + [0.0, 0.25],
                                        handle_left=after.handle_left + [0.0, 0.25], handle_right=after.handle_right - [0.0, 0.1])
        befores.append(keys)
        afters.append(after)
        maps.append(time_map)
    offsets = np.concatenate([[0], np.cumsum([len(keys.co) for keys in befores])])
    deviations, _ = timing.max_deviations(laid_out(befores), laid_out(afters), offsets, maps)
    for index, (before, after, time_map) in enumerate(zip(befores, afters, maps)):
        brute = _brute_deviation(before, after, time_map)
        assert 0.99 * brute <= deviations[index] <= 1.001 * brute + 1e-12, (index, deviations[index], brute)
    assert deviations.min() > 1e-4  # every curve deviates: the comparison has something to compare


def test_max_deviations_refuses_bad_arguments_naming_them() -> None:
    keys = catmull_rom()
    affine = timing.AffineMap(2.0)
    after = timing.retime_keys(keys, affine)
    count = len(keys.co)
    with pytest.raises(ValueError, match="time_maps: need one per curve"):
        timing.max_deviations(keys, after, [0, count], [affine, affine])
    with pytest.raises(ValueError, match="offsets must rise"):
        timing.max_deviations(keys, after, [0, count, 2], [affine, affine])
    with pytest.raises(ValueError, match="before: offsets end at"):
        timing.max_deviations(keys, after, [0, count - 1], [affine])
    with pytest.raises(ValueError, match="samples must be an integer"):
        timing.max_deviations(keys, after, [0, count], [affine], samples=1)
    # Two curves side by side may step back in time at their seam, never inside one.
    twice = laid_out([keys, keys])
    deviations, _ = timing.max_deviations(twice, twice, [0, count, 2 * count], [timing.AffineMap(1.0)] * 2)
    assert deviations.tolist() == [0.0, 0.0]
    with pytest.raises(ValueError, match="before: frames must be strictly increasing"):
        timing.max_deviations(twice, twice, [0, 2 * count], [affine])


@pytest.mark.parametrize("time_map", [timing.PinMap(PINS), timing.SpeedRamp(RAMP), timing.FrameRateMap(24, 25)],
                         ids=["pins", "ramp", "fps"])
def test_retime_laid_out_is_retime_keys_of_each_curve_bit_for_bit(time_map) -> None:
    rng = np.random.default_rng(8)
    curves = []
    for count in (1, 2, 9, 40, 9, 3):
        frames = -2.0 + np.cumsum(rng.uniform(0.5, 3.0, count))
        if count == 1:
            keys = interpolation.Keys(**{name: getattr(catmull_rom(), name)[:1] for name in KEY_FIELDS})
        else:
            keys = catmull_rom(frames, rng.normal(0.0, 2.0, count))
        keys.handle_left_type[:] = rng.choice([0, 1, 2, 3, 4], count)
        keys.handle_right_type[:] = rng.choice([0, 1, 2, 3, 4], count)
        # Long handles, so that the retime makes some of them cross.
        keys.handle_right[:, 0] = keys.co[:, 0] + rng.uniform(0.1, 1.4, count)
        curves.append(keys)
    offsets = np.concatenate([[0], np.cumsum([len(keys.co) for keys in curves])])
    together = timing.retime_laid_out(laid_out(curves), offsets, time_map)
    for index, keys in enumerate(curves):
        alone = timing.retime_keys(keys, time_map)
        rows = slice(offsets[index], offsets[index + 1])
        for name in KEY_FIELDS:
            assert getattr(together, name)[rows].tobytes() == getattr(alone, name).tobytes(), (index, name)


def test_retime_laid_out_refuses_what_retime_keys_refuses() -> None:
    squeeze = timing.AffineMap(0.001)
    keys = catmull_rom()
    with pytest.raises(ValueError, match="would land at frames .* closer than"):
        timing.retime_laid_out(laid_out([keys, keys]), [0, len(keys.co), 2 * len(keys.co)], squeeze)
    # The seam between two curves is no gap between keys: each curve alone retimes fine.
    spread = timing.AffineMap(2.0)
    twice = timing.retime_laid_out(laid_out([keys, keys]), [0, len(keys.co), 2 * len(keys.co)], spread)
    assert twice.co[: len(keys.co)].tobytes() == timing.retime_keys(keys, spread).co.tobytes()
    with pytest.raises(ValueError, match="offsets must rise"):
        timing.retime_laid_out(keys, [0, 5, 3, len(keys.co)], spread)
    with pytest.raises(ValueError, match="keys: frames must be strictly increasing within each curve"):
        timing.retime_laid_out(laid_out([keys, keys]), [0, 2 * len(keys.co)], spread)


def test_curves_without_keys_anywhere_in_the_layout_are_no_seams() -> None:
    keys = catmull_rom()
    count = len(keys.co)
    affine = timing.AffineMap(2.0)
    after = timing.retime_keys(keys, affine)
    # Empty curves first, between and last: each curve is still judged on its own keys.
    offsets = [0, 0, count, count, 2 * count, 2 * count]
    deviations, unmeasured = timing.max_deviations(laid_out([keys, keys]), laid_out([after, after]), offsets,
                                                   [affine] * 5)
    assert deviations.tolist()[0::2] == [0.0, 0.0, 0.0] and max(deviations) <= 1e-12
    assert unmeasured.tolist() == [0] * 5
    together = timing.retime_laid_out(laid_out([keys, keys]), offsets, affine)
    assert together.co.tobytes() == laid_out([after, after]).co.tobytes()
