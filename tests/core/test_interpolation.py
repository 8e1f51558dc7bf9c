"""Specification of core.interpolation: slopes per key, exact Bézier keys, Blender's evaluation.

Expected values are computed here from first principles: neighbour chords, the notes' dense
4(n−1)-unknown spline system solved with numpy.linalg.solve, the exact basis module's curves, the
Hermite basis polynomials, Penner's easing formulas. Key spacing is uneven throughout.
"""

from __future__ import annotations

import math
import re
from fractions import Fraction as F

import numpy as np
import pytest

from core import basis
from core import interpolation as ip
from core.interpolation import batch, data, evaluation, planners

#: Uneven frames; values with a peak (2), a dip (1.5), a hold (4, 4) and a fall.
FRAMES = np.array([1.0, 4.0, 5.5, 11.0, 12.0, 20.0])
VALUES = np.array([0.0, 2.0, 1.5, 4.0, 4.0, -1.0])

#: The same frames with a wavier curve and no hold, for the smooth global modes.
WAVE = np.array([0.5, -1.0, 2.5, 3.0, 0.25, 1.0])

CUBIC_MODES = ("CATMULL_ROM", "NATURAL", "MONOTONE", "TCB", "BSPLINE", "TANGENT")

#: Every mode with option sets that exercise its branches.
MODE_CASES = [
    ("CATMULL_ROM", ip.Options()),
    ("CATMULL_ROM", ip.Options(tension=0.5, catmull_rom_end="REFLECT")),
    ("CATMULL_ROM", ip.Options(tension=-1.0, catmull_rom_end="ZERO")),
    ("NATURAL", ip.Options()),
    ("NATURAL", ip.Options(natural_end="NATURAL")),
    ("NATURAL", ip.Options(natural_end="NOT_A_KNOT")),
    ("MONOTONE", ip.Options()),
    ("TCB", ip.Options(tension=0.2, continuity=-0.6, bias=0.4)),
    ("BSPLINE", ip.Options()),
    ("LINEAR", ip.Options()),
    ("STEPPED", ip.Options()),
    ("STEPPED", ip.Options(step="NEXT")),
    ("EASE", ip.Options()),
    ("EASE", ip.Options(ease="IN", strength=1.0)),
    ("EASE", ip.Options(ease="OUT", ease_shape="SINE")),
    (
        "TANGENT",
        ip.Options(tangent_in=0.7, tangent_out=-2.0, broken=True, weight_in=0.9, weight_out=0.9),
    ),
    ("TANGENT", ip.Options(tangent_unit="ANGLE", tangent_in=30.0)),
    ("TANGENT", ip.Options(tangent_type="PLATEAU")),
    ("TANGENT", ip.Options(tangent_type="LINEAR")),
    ("TANGENT", ip.Options(tangent_type="CLAMPED")),
]
MODE_IDS = [f"{mode}-{index}" for index, (mode, _) in enumerate(MODE_CASES)]
CUBIC_CASES = [case for case in MODE_CASES if case[0] in CUBIC_MODES]


# --- helpers ----------------------------------------------------------------------------------


def make_keys(frames=FRAMES, values=VALUES, select=None, interpolation=ip.INTERPOLATION_BEZIER):
    """Keys with straight-line handles; `select` a bool list (default all)."""
    keys = ip.Keys.from_points(np.asarray(frames, float), np.asarray(values, float), interpolation)
    if select is not None:
        keys.select = np.asarray(select, dtype=bool)
    return keys


def varied_keys(seed=0, count=9):
    """Keys a user might have: uneven frames, mixed handle types, easing and interpolation, and
    handles that are not the straight-line ones: some long (up to 0.8 of the segment, so a new
    1/3 handle beside one would overlap it), but none overlapping each other."""
    rng = np.random.default_rng(seed)
    frames = 1.0 + np.cumsum(rng.uniform(0.4, 4.0, count))
    values = rng.normal(0.0, 2.0, count)
    keys = make_keys(frames, values)
    durations = np.diff(frames)
    right_share, left_share = rng.uniform(0.1, 0.8, (2, count - 1))
    fit = np.minimum(1.0, 0.95 / (right_share + left_share))
    before = np.concatenate([durations[:1], durations])
    after = np.concatenate([durations, durations[-1:]])
    left_length = np.concatenate([[0.3], left_share * fit]) * before
    right_length = np.concatenate([right_share * fit, [0.3]]) * after
    keys.handle_left = np.stack([frames - left_length, values + rng.normal(0, 1, count)], axis=-1)
    keys.handle_right = np.stack([frames + right_length, values + rng.normal(0, 1, count)], axis=-1)
    keys.handle_left_type = rng.choice([0, 1, 2, 3, 4], count)
    keys.handle_right_type = rng.choice([0, 1, 2, 3, 4], count)
    keys.easing = rng.choice([0, 1, 2, 3], count)
    keys.interpolation = rng.choice([0, 1, 2, 12], count)
    return keys


def dense_frames(frames, per_segment=40):
    """Frames strictly inside every segment (not at keys), plus the keys themselves."""
    u = (np.arange(per_segment) + 0.5) / per_segment
    inside = (frames[:-1, None] + np.diff(frames)[:, None] * u).ravel()
    return np.sort(np.concatenate([inside, frames]))


def slopes_of(keys):
    """(incoming, outgoing) slopes read back from the handles."""
    frames, values = keys.co[:, 0], keys.co[:, 1]
    incoming = (values - keys.handle_left[:, 1]) / (frames - keys.handle_left[:, 0])
    outgoing = (keys.handle_right[:, 1] - values) / (keys.handle_right[:, 0] - frames)
    return incoming, outgoing


def hermite_by_basis_polynomials(frames, values, slopes_in, slopes_out, samples):
    """v = h00·v_k + h10·h·m_k + h01·v_{k+1} + h11·h·m_{k+1} with h00 = 2u³ − 3u² + 1,
    h10 = u³ − 2u² + u, h01 = −2u³ + 3u², h11 = u³ − u² (math to illustrate: the textbook Hermite
    basis)."""
    result = []
    for f in samples:
        k = min(max(np.searchsorted(frames, f, side="right") - 1, 0), len(frames) - 2)
        h = frames[k + 1] - frames[k]
        u = min(max((f - frames[k]) / h, 0.0), 1.0)
        h00, h10 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u
        h01, h11 = -2 * u**3 + 3 * u**2, u**3 - u**2
        start = h00 * values[k] + h10 * h * slopes_out[k]
        result.append(start + h01 * values[k + 1] + h11 * h * slopes_in[k + 1])
    return np.array(result)


def assert_close(actual, expected, scale=1.0, tolerance=1e-10):
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    error = np.max(np.abs(actual - expected)) if actual.size else 0.0
    assert error <= tolerance * max(scale, 1.0), f"max error {error:.3g}\n{actual}\n{expected}"


def assert_no_overlap(keys):
    """Blender does not correct handles that pass each other in time: right(k) ≤ left(k+1)."""
    right_x, left_x = keys.handle_right[:-1, 0], keys.handle_left[1:, 0]
    bad = np.flatnonzero(right_x > left_x)
    assert not len(bad), f"handles overlap after frames {keys.co[bad, 0]}"


def assert_unchanged(before, after, index_before, index_after):
    """The keys at those indices are bit-identical in every field."""
    for name in data._KEY_FIELDS:
        old = np.asarray(getattr(before, name))[index_before]
        new = np.asarray(getattr(after, name))[index_after]
        assert old.tobytes() == new.astype(old.dtype).tobytes(), f"{name} changed at {index_before}"


def dense_spline(frames, values, end):
    """Power coefficients (a, b, c, d) per segment of v = a + b·s + c·s² + d·s³ (s = t − t_k, so the
    derivatives are per frame), from the notes' system: 2(n−1) positions, n−2 first- and n−2
    second-derivative joins, plus the two end conditions: 4(n−1) equations, solved densely."""
    segments = len(frames) - 1
    matrix = np.zeros((4 * segments, 4 * segments))
    rhs = np.zeros(4 * segments)
    rows = iter(range(4 * segments))

    def equation(entries, value=0.0):
        row = next(rows)
        for column, coefficient in entries:
            matrix[row, column] += coefficient
        rhs[row] = value

    def start(k):  # (column, coefficient) lists for v, v', v'', v''' at s = 0 of segment k
        return [[(4 * k, 1.0)], [(4 * k + 1, 1.0)], [(4 * k + 2, 2.0)], [(4 * k + 3, 6.0)]]

    def stop(k):  # ... and at s = h_k
        h = frames[k + 1] - frames[k]
        return [
            [(4 * k, 1.0), (4 * k + 1, h), (4 * k + 2, h * h), (4 * k + 3, h**3)],
            [(4 * k + 1, 1.0), (4 * k + 2, 2 * h), (4 * k + 3, 3 * h * h)],
            [(4 * k + 2, 2.0), (4 * k + 3, 6 * h)],
            [(4 * k + 3, 6.0)],
        ]

    def negate(entries):
        return [(column, -coefficient) for column, coefficient in entries]

    for k in range(segments):
        equation(start(k)[0], values[k])
        equation(stop(k)[0], values[k + 1])
    for k in range(segments - 1):
        for order in (1, 2):
            equation(stop(k)[order] + negate(start(k + 1)[order]))
    last = segments - 1
    if end == "ZERO_SLOPE":
        equation(start(0)[1])
        equation(stop(last)[1])
    elif end == "NATURAL":
        equation(start(0)[2])
        equation(stop(last)[2])
    elif end == "NOT_A_KNOT":
        equation(start(0)[3] + negate(start(1)[3]))
        equation(start(last - 1)[3] + negate(start(last)[3]))
    elif end == "PERIODIC":
        for order in (1, 2):
            equation(start(0)[order] + negate(stop(last)[order]))
    return np.linalg.solve(matrix, rhs).reshape(segments, 4)


def polynomial_values(frames, coefficients, samples):
    k = np.clip(np.searchsorted(frames, samples, side="right") - 1, 0, len(frames) - 2)
    s = samples - frames[k]
    a, b, c, d = coefficients[k].T
    return a + b * s + c * s * s + d * s**3


def polynomial_slopes(frames, coefficients):
    """v' at every key: b_k, and at the last key the last segment's v'(h)."""
    h = frames[-1] - frames[-2]
    _, b, c, d = coefficients[-1]
    return np.append(coefficients[:, 1], b + 2 * c * h + 3 * d * h * h)


def random_curves(count, keys, seed):
    rng = np.random.default_rng(seed)
    frames = np.cumsum(rng.uniform(0.2, 6.0, (count, keys)), axis=-1)
    return frames, rng.normal(0.0, 3.0, (count, keys))


def rejects(fragment):
    return pytest.raises(ValueError, match=re.escape(fragment))


# --- Hermite reduction and the reference evaluation --------------------------------------------


def test_evaluate_hermite_is_the_hermite_basis_on_every_segment():
    rng = np.random.default_rng(1)
    slopes_in, slopes_out = rng.normal(0, 2, 6), rng.normal(0, 2, 6)
    samples = np.concatenate([dense_frames(FRAMES, 13), [-3.0, 0.5, 20.0, 25.0]])
    expected = hermite_by_basis_polynomials(FRAMES, VALUES, slopes_in, slopes_out, samples)
    actual = ip.evaluate_hermite(FRAMES, VALUES, slopes_in, slopes_out, samples)
    assert_close(actual, expected, scale=4.0, tolerance=1e-13)


def test_handles_at_one_third_give_exactly_the_hermite_segment_in_blenders_evaluation():
    rng = np.random.default_rng(2)
    slopes_in, slopes_out = rng.normal(0, 2, 6), rng.normal(0, 2, 6)
    left, right = ip.hermite_handles(FRAMES, VALUES, slopes_in, slopes_out)
    # Key 2 (frame 5.5): h_1 = 1.5 before it, h_2 = 5.5 after it.
    assert left[2] == pytest.approx([5.5 - 0.5, 1.5 - slopes_in[2] * 0.5])
    assert right[2] == pytest.approx([5.5 + 5.5 / 3, 1.5 + slopes_out[2] * 5.5 / 3])
    # The end keys' outer handles use their one segment's h.
    assert left[0, 0] == pytest.approx(1.0 - 1.0) and right[-1, 0] == pytest.approx(20.0 + 8.0 / 3)
    keys = make_keys()
    keys.handle_left, keys.handle_right = left, right
    samples = dense_frames(FRAMES)
    assert_close(
        ip.evaluate(keys, samples),
        ip.evaluate_hermite(FRAMES, VALUES, slopes_in, slopes_out, samples),
        scale=4.0,
    )


def test_hermite_handle_weights_are_fractions_of_the_adjacent_segment():
    left, right = ip.hermite_handles(FRAMES, VALUES, 1.0, -2.0, weight_in=0.25, weight_out=0.5)
    durations = np.diff(FRAMES)
    assert FRAMES[1:] - left[1:, 0] == pytest.approx(0.25 * durations)
    assert right[:-1, 0] - FRAMES[:-1] == pytest.approx(0.5 * durations)
    assert VALUES[1:] - left[1:, 1] == pytest.approx(1.0 * 0.25 * durations)
    assert right[:-1, 1] - VALUES[:-1] == pytest.approx(-2.0 * 0.5 * durations)


def test_hermite_handles_broadcast_over_leading_axes():
    frames, values = random_curves(7, 5, seed=3)
    slopes = np.random.default_rng(4).normal(size=(7, 5))
    left, right = ip.hermite_handles(frames, values, slopes, slopes)
    assert left.shape == right.shape == (7, 5, 2)
    for curve in range(7):
        single = ip.hermite_handles(frames[curve], values[curve], slopes[curve], slopes[curve])
        assert np.array_equal(left[curve], single[0]) and np.array_equal(right[curve], single[1])


def test_evaluate_holds_outside_the_keys_and_returns_key_values_at_keys():
    keys = make_keys(values=WAVE)
    assert ip.evaluate(keys, [-100.0, 0.99, 1.0]) == pytest.approx([0.5, 0.5, 0.5])
    assert ip.evaluate(keys, [20.0, 20.5, 1e6]) == pytest.approx([1.0, 1.0, 1.0])
    assert np.array_equal(ip.evaluate(keys, FRAMES), WAVE)
    # Blender snaps to the key's value within 1e-4 frames of it.
    assert ip.evaluate(keys, [5.5 + 5e-5])[0] == WAVE[2]
    assert ip.evaluate(keys, np.full((2, 3), 4.0)).shape == (2, 3)


def test_evaluate_constant_holds_and_linear_interpolates_the_left_keys_segment():
    keys = make_keys(values=WAVE)
    keys.interpolation = np.array([0, 1, 0, 1, 1, 2])
    # Segment 0 (CONSTANT) holds 0.5; segment 1 (LINEAR) from -1 at 4 to 2.5 at 5.5.
    assert ip.evaluate(keys, [3.9, 4.75]) == pytest.approx([0.5, -1.0 + 3.5 * 0.5])
    assert ip.evaluate(keys, [8.0])[0] == pytest.approx(2.5)


def test_evaluate_scales_overlapping_handles_down_as_blender_does():
    # Segment (0, 0) → (1, 1), handles 0.8 long each: Blender's BKE_fcurve_correct_bezpart scales
    # both by 1/1.6, to (0.5, 0) and (0.5, 1). Then at u = 1/4: x = 1.5u(1−u) + u³ = 0.296875 and
    # y = 3(1−u)u² + u³ = 0.15625 (math to illustrate).
    keys = make_keys([0.0, 1.0], [0.0, 1.0])
    keys.handle_right[0] = (0.8, 0.0)
    keys.handle_left[1] = (0.2, 1.0)
    assert ip.evaluate(keys, [0.296875])[0] == pytest.approx(0.15625, abs=1e-12)


# --- Catmull-Rom --------------------------------------------------------------------------------


def test_catmull_rom_interior_slopes_are_the_neighbours_chord():
    slopes = ip.catmull_rom_slopes(FRAMES, WAVE)
    for k in range(1, 5):
        chord = (WAVE[k + 1] - WAVE[k - 1]) / (FRAMES[k + 1] - FRAMES[k - 1])
        assert slopes[k] == pytest.approx(chord, rel=1e-14)


@pytest.mark.parametrize("tension", [-1.0, -0.4, 0.3, 1.0])
def test_catmull_rom_tension_scales_the_slopes_by_one_minus_tension(tension):
    plain = ip.catmull_rom_slopes(FRAMES, WAVE)
    for end in ip.CATMULL_ROM_ENDS:
        tensed = ip.catmull_rom_slopes(FRAMES, WAVE, tension, end)
        untensed = ip.catmull_rom_slopes(FRAMES, WAVE, 0.0, end)
        assert tensed == pytest.approx((1 - tension) * untensed)
    tensed = ip.catmull_rom_slopes(FRAMES, WAVE, tension)
    assert tensed[1:-1] == pytest.approx((1 - tension) * plain[1:-1])


def test_catmull_rom_end_conditions():
    h0, h_last = FRAMES[1] - FRAMES[0], FRAMES[-1] - FRAMES[-2]
    first, last = WAVE[1] - WAVE[0], WAVE[-1] - WAVE[-2]
    tension = 0.25
    # REPEAT: a virtual key at t_0 − h_0 with value v_0 → the chord over 2h_0.
    repeat = ip.catmull_rom_slopes(FRAMES, WAVE, tension, "REPEAT")
    assert repeat[[0, -1]] == pytest.approx([0.75 * first / (2 * h0), 0.75 * last / (2 * h_last)])
    # REFLECT: the virtual key mirrors the neighbour, 2v_0 − v_1 → the chord over h_0.
    reflect = ip.catmull_rom_slopes(FRAMES, WAVE, tension, "REFLECT")
    assert reflect[[0, -1]] == pytest.approx([0.75 * first / h0, 0.75 * last / h_last])
    zero = ip.catmull_rom_slopes(FRAMES, WAVE, tension, "ZERO")
    assert np.array_equal(zero[[0, -1]], [0.0, 0.0])
    assert zero[1:-1] == pytest.approx(repeat[1:-1])


def test_catmull_rom_two_keys():
    assert ip.catmull_rom_slopes([0.0, 2.0], [1.0, 5.0]) == pytest.approx([1.0, 1.0])
    assert ip.catmull_rom_slopes([0.0, 2.0], [1.0, 5.0], end="REFLECT") == pytest.approx([2.0, 2.0])


UNIFORM = np.array([2.0, 5.0, 8.0, 11.0, 14.0, 17.0])
U_VALUES = (F(0), F(1, 7), F(1, 3), F(1, 2), F(5, 6), F(1))


@pytest.mark.parametrize("end", ["REPEAT", "REFLECT"])
def test_catmull_rom_keys_are_the_exact_catmull_rom_curve_on_uniform_keys(end):
    keys = make_keys(UNIFORM, WAVE)
    result = ip.plan("CATMULL_ROM", keys, ip.Options(catmull_rom_end=end))
    points = [(F(t), F(v)) for t, v in zip(UNIFORM, WAVE)]
    step = points[1][0] - points[0][0]
    # The notes' end constructions, as 2-D virtual control points one step beyond each end.
    if end == "REPEAT":
        before, after = (points[0][0] - step, points[0][1]), (points[-1][0] + step, points[-1][1])
    else:
        before = tuple(2 * a - b for a, b in zip(points[0], points[1]))
        after = tuple(2 * a - b for a, b in zip(points[-1], points[-2]))
    polygon = [before] + points + [after]
    curve = basis.catmull_rom()
    for k in range(len(points) - 1):
        for u in U_VALUES:
            frame, value = curve.evaluate(polygon[k : k + 4], u)
            actual = ip.evaluate(result.keys, [float(frame)])[0]
            assert actual == pytest.approx(float(value), abs=1e-12), f"segment {k}, u = {u}"


@pytest.mark.parametrize("tension", [-0.5, 0.5])
def test_cardinal_slopes_are_the_exact_cardinal_segment_on_values_with_linear_time(tension):
    keys = make_keys(UNIFORM, WAVE)
    result = ip.plan("CATMULL_ROM", keys, ip.Options(tension=tension))
    curve = basis.cardinal(tension)
    for k in range(1, len(UNIFORM) - 2):
        geometry = [F(v) for v in WAVE[k - 1 : k + 3]]
        for u in U_VALUES:
            frame = UNIFORM[k] + 3.0 * float(u)
            expected = float(curve.evaluate(geometry, u))
            assert ip.evaluate(result.keys, [frame])[0] == pytest.approx(expected, abs=1e-12)


def test_catmull_rom_slopes_broadcast_over_leading_axes():
    frames, values = random_curves(12, 7, seed=5)
    batch = ip.catmull_rom_slopes(frames.reshape(3, 4, 7), values.reshape(3, 4, 7), 0.3, "REFLECT")
    singles = [ip.catmull_rom_slopes(f, v, 0.3, "REFLECT") for f, v in zip(frames, values)]
    assert np.array_equal(batch.reshape(12, 7), np.array(singles))
    # Shared frames broadcast against many value rows.
    shared = ip.catmull_rom_slopes(frames[0], values)
    assert np.array_equal(shared[5], ip.catmull_rom_slopes(frames[0], values[5]))


# --- the natural (interpolating C2) spline -----------------------------------------------------


@pytest.mark.parametrize("end", ["ZERO_SLOPE", "NATURAL", "NOT_A_KNOT"])
def test_natural_spline_solves_the_notes_dense_system(end):
    coefficients = dense_spline(FRAMES, WAVE, end)
    slopes = ip.natural_slopes(FRAMES, WAVE, end)
    assert_close(slopes, polynomial_slopes(FRAMES, coefficients), tolerance=1e-12)
    result = ip.plan("NATURAL", make_keys(values=WAVE), ip.Options(natural_end=end))
    samples = dense_frames(FRAMES)
    expected = polynomial_values(FRAMES, coefficients, samples)
    assert_close(ip.evaluate(result.keys, samples), expected, 4.0)


def test_natural_zero_slope_is_flat_at_both_ends():
    slopes = ip.natural_slopes(FRAMES, WAVE)
    assert slopes[0] == 0.0 and slopes[-1] == 0.0
    assert np.all(np.abs(slopes[1:-1]) > 1e-3)


def test_natural_end_condition_has_zero_curvature_at_the_ends():
    result = ip.plan("NATURAL", make_keys(values=WAVE), ip.Options(natural_end="NATURAL"))
    _, slopes = slopes_of(result.keys)
    # v''(t_0+) = (6Δ_0 − 4m_0 − 2m_1)/h_0 and v''(t_{n−1}−) = (2m_{n−2} + 4m_{n−1} − 6Δ_{n−2})/h.
    h0, h1 = FRAMES[1] - FRAMES[0], FRAMES[-1] - FRAMES[-2]
    first = (6 * (WAVE[1] - WAVE[0]) / h0 - 4 * slopes[0] - 2 * slopes[1]) / h0
    last = (2 * slopes[-2] + 4 * slopes[-1] - 6 * (WAVE[-1] - WAVE[-2]) / h1) / h1
    assert abs(first) < 1e-12 and abs(last) < 1e-12
    zero_slope = ip.natural_slopes(FRAMES, WAVE, "ZERO_SLOPE")
    assert abs((6 * (WAVE[1] - WAVE[0]) / h0 - 2 * zero_slope[1]) / h0) > 0.1  # not natural


@pytest.mark.parametrize("count", [4, 5])
def test_not_a_knot_matches_the_dense_system_for_few_keys(count):
    frames, values = FRAMES[:count], WAVE[:count]
    coefficients = dense_spline(frames, values, "NOT_A_KNOT")
    slopes = ip.natural_slopes(frames, values, "NOT_A_KNOT")
    assert_close(slopes, polynomial_slopes(frames, coefficients), tolerance=1e-12)
    if count == 4:  # one cubic through all four keys: d is the same on every segment
        assert np.ptp(coefficients[:, 3]) < 1e-12


def test_not_a_knot_is_the_parabola_through_three_keys_and_the_line_through_two():
    frames, values = np.array([1.0, 4.0, 5.5]), np.array([0.5, -1.0, 2.5])
    parabola = np.polyfit(frames, values, 2)
    expected = np.polyval(np.polyder(parabola), frames)
    assert ip.natural_slopes(frames, values, "NOT_A_KNOT") == pytest.approx(expected, rel=1e-12)
    assert ip.natural_slopes([1.0, 4.0], [2.0, -4.0], "NOT_A_KNOT") == pytest.approx([-2.0, -2.0])


def test_periodic_spline_matches_the_dense_system_and_is_c2_across_the_wrap():
    values = WAVE.copy()
    values[-1] = values[0]
    coefficients = dense_spline(FRAMES, values, "PERIODIC")
    slopes = ip.natural_slopes(FRAMES, values, "PERIODIC")
    assert_close(slopes, polynomial_slopes(FRAMES, coefficients), tolerance=1e-12)
    # Across the wrap: the same slope, and v''(t_0+) = v''(t_{n−1}−) from the Hermite formulas.
    assert slopes[0] == slopes[-1]
    h0, h1 = FRAMES[1] - FRAMES[0], FRAMES[-1] - FRAMES[-2]
    start = (6 * (values[1] - values[0]) / h0 - 4 * slopes[0] - 2 * slopes[1]) / h0
    stop = (2 * slopes[-2] + 4 * slopes[-1] - 6 * (values[-1] - values[-2]) / h1) / h1
    assert start == pytest.approx(stop, rel=1e-12)


@pytest.mark.parametrize("count", [2, 3, 4])
def test_periodic_spline_with_few_keys(count):
    frames = FRAMES[:count]
    values = np.append(WAVE[: count - 1], WAVE[0])
    slopes = ip.natural_slopes(frames, values, "PERIODIC")
    if count == 2:
        assert slopes == pytest.approx([0.0, 0.0])
    else:
        coefficients = dense_spline(frames, values, "PERIODIC")
        assert_close(slopes, polynomial_slopes(frames, coefficients), tolerance=1e-12)


def hermite_segment_coefficients(frames, values, slopes, k):
    """The (frame, value) power coefficients in u of segment k: frame = t_k + h·u, value from the
    Hermite geometry (v_k, v_{k+1}, h·m_k, h·m_{k+1}) through the exact basis module."""
    h = frames[k + 1] - frames[k]
    value = basis.segment_coefficients(
        basis.hermite(), [values[k], values[k + 1], h * slopes[k], h * slopes[k + 1]]
    )
    return [(0.0, value[0]), (0.0, value[1]), (h, value[2]), (frames[k], value[3])]


def test_natural_spline_is_c2_at_every_interior_join_and_catmull_rom_is_not():
    for end in ("ZERO_SLOPE", "NATURAL", "NOT_A_KNOT"):
        slopes = ip.natural_slopes(FRAMES, WAVE, end)
        segments = [hermite_segment_coefficients(FRAMES, WAVE, slopes, k) for k in range(5)]
        for k in range(4):
            # With uneven spacing the unit parameter's speed jumps at a join, so C2 in frame is
            # G2 of the (frame, value) segments (C1 in u would need equal durations).
            join = basis.continuity(segments[k], segments[k + 1], tolerance=1e-9)
            assert join.g2, f"{end}: join at frame {FRAMES[k + 1]} is {join}"
    catmull_rom = ip.catmull_rom_slopes(FRAMES, WAVE)
    segments = [hermite_segment_coefficients(FRAMES, WAVE, catmull_rom, k) for k in range(5)]
    joins = [basis.continuity(segments[k], segments[k + 1], tolerance=1e-9) for k in range(4)]
    assert all(join.g1 for join in joins) and not any(join.g2 for join in joins)


@pytest.mark.parametrize("end", ip.NATURAL_ENDS)
def test_natural_slopes_of_50_curves_in_one_call_equal_50_single_calls(end):
    frames, values = random_curves(50, 8, seed=6)
    if end == "PERIODIC":
        values[:, -1] = values[:, 0]
    batch = ip.natural_slopes(frames, values, end)
    assert batch.shape == (50, 8)
    for curve in range(50):
        single = ip.natural_slopes(frames[curve], values[curve], end)
        assert_close(batch[curve], single, tolerance=1e-12)
        coefficients = dense_spline(frames[curve], values[curve], end)
        assert_close(single, polynomial_slopes(frames[curve], coefficients), 3.0, 1e-9)


# --- B-spline -----------------------------------------------------------------------------------


def test_bspline_joints_are_the_one_four_one_averages_and_the_ends_stay_put():
    co, _, _ = ip.bspline_keys(FRAMES, WAVE)
    points = np.stack([FRAMES, WAVE], axis=-1)
    assert co.shape == (8, 2)
    assert np.array_equal(co[0], points[0]) and np.array_equal(co[-1], points[-1])
    assert co[1] == pytest.approx((5 * points[0] + points[1]) / 6)
    assert co[-2] == pytest.approx((points[-2] + 5 * points[-1]) / 6)
    for k in range(1, 5):
        assert co[k + 1] == pytest.approx((points[k - 1] + 4 * points[k] + points[k + 1]) / 6)


def test_bspline_handles_are_the_inner_bezier_points_at_thirds_of_the_control_polygon():
    co, left, right = ip.bspline_keys(FRAMES, WAVE)
    points = np.stack([FRAMES, WAVE], axis=-1)
    # Segment s (1 ≤ s ≤ n−1) runs from joint s to joint s+1 over the polygon edge P_s → P_{s+1}.
    for s in range(1, 6):
        edge_start, edge_stop = points[s - 1], points[s]
        assert right[s] == pytest.approx((2 * edge_start + edge_stop) / 3)
        assert left[s + 1] == pytest.approx((edge_start + 2 * edge_stop) / 3)
    # The straight end segments: handles at thirds of their line, none of zero length.
    for start, stop in ((0, 1), (6, 7)):
        assert right[start] == pytest.approx(co[start] + (co[stop] - co[start]) / 3)
        assert left[stop] == pytest.approx(co[start] + 2 * (co[stop] - co[start]) / 3)
    # Every joint's two handles are collinear with it (the curve is C2).
    for k in range(8):
        a, b = co[k] - left[k], right[k] - co[k]
        assert abs(a[0] * b[1] - a[1] * b[0]) < 1e-12 * np.linalg.norm(a) * np.linalg.norm(b)
        assert a[0] > 0 and b[0] > 0


def test_bspline_keys_reproduce_the_bspline_curve_of_the_tripled_knot_polygon():
    result = ip.plan("BSPLINE", make_keys(values=WAVE), ip.Options(bspline_knots="UNIFORM"))
    assert result.added_keys == 2 and len(result.keys.co) == 8
    assert any("added 2 keys" in note for note in result.notes)
    points = [(F(t), F(v)) for t, v in zip(FRAMES, WAVE)]
    polygon = [points[0]] * 2 + points + [points[-1]] * 2
    curve = basis.bspline()
    for s in range(len(polygon) - 3):
        for u in (F(1, 10), F(1, 4), F(1, 2), F(4, 5), F(19, 20)):
            frame, value = curve.evaluate(polygon[s : s + 4], u)
            actual = ip.evaluate(result.keys, [float(frame)])[0]
            assert actual == pytest.approx(float(value), abs=1e-11), f"segment {s}, u = {u}"


def cox_de_boor(knots, coefficients, t):
    """Σ c_i N_i,3(t) by the Cox–de Boor recursion in exact fractions (right-open spans, the last
    span closed), independent of the module's blossoms."""
    def basis_function(i, degree):
        if degree == 0:
            last = knots[i + 1] == knots[-1] and knots[i] < knots[i + 1]
            return F(1) if knots[i] <= t < knots[i + 1] or (last and t == knots[-1]) else F(0)
        total = F(0)
        if knots[i + degree] != knots[i]:
            total += (t - knots[i]) / (knots[i + degree] - knots[i]) * basis_function(i, degree - 1)
        if knots[i + degree + 1] != knots[i + 1]:
            total += (knots[i + degree + 1] - t) / (knots[i + degree + 1] - knots[i + 1]) * basis_function(i + 1, degree - 1)
        return total
    return sum(c * basis_function(i, 3) for i, c in enumerate(coefficients))


def schoenberg_reference(frames, values, t):
    """The variation-diminishing spline at t, from its definition: clamped knots at the frames,
    control values the key polygon at the Greville abscissae."""
    frames, values = [F(x) for x in frames], [F(v) for v in values]
    knots = [frames[0]] * 3 + frames + [frames[-1]] * 3
    greville = [sum(knots[i + 1 : i + 4]) / 3 for i in range(len(frames) + 2)]

    def polygon(x):
        k = max(j for j in range(len(frames) - 1) if frames[j] <= x)
        return values[k] + (x - frames[k]) / (frames[k + 1] - frames[k]) * (values[k + 1] - values[k])
    return cox_de_boor(knots, [polygon(x) for x in greville], F(t))


def test_bspline_keeps_every_key_on_its_frame_and_is_the_schoenberg_spline():
    keys = make_keys(values=WAVE)
    result = ip.plan("BSPLINE", keys, ip.Options())
    assert result.added_keys == 0 and np.array_equal(result.keys.co[:, 0], FRAMES)
    assert any("4 keys between the run ends moved in value onto it, each on its own frame" in note
               for note in result.notes)
    # The ends stay; the Bézier keys evaluate as the B-spline's own definition everywhere.
    assert result.keys.co[0, 1] == WAVE[0] and result.keys.co[-1, 1] == WAVE[-1]
    samples = dense_frames(FRAMES, 7)
    expected = [float(schoenberg_reference(FRAMES, WAVE, F(t))) for t in samples]
    assert_close(ip.evaluate(result.keys, samples), expected, 3.0, 1e-12)
    assert np.all(result.keys.handle_left_type == ip.HANDLE_ALIGNED)


def test_bspline_with_knots_at_the_keys_is_c2_at_every_key():
    frames, values = random_curves(1, 9, seed=3)
    co, left, right = ip.schoenberg_keys(frames[0], values[0])
    h = np.diff(co[:, 0])
    # Second derivative of each Bézier segment at its two ends, in value per frame².
    b0, b1, b2, b3 = co[:-1, 1], right[:-1, 1], left[1:, 1], co[1:, 1]
    at_start = 6.0 * (b2 - 2.0 * b1 + b0) / h**2
    at_end = 6.0 * (b3 - 2.0 * b2 + b1) / h**2
    assert_close(at_end[:-1], at_start[1:], float(np.abs(at_start).max()), 1e-11)
    incoming = (co[:, 1] - left[:, 1]) / (co[:, 0] - left[:, 0])
    outgoing = (right[:, 1] - co[:, 1]) / (right[:, 0] - co[:, 0])
    assert_close(incoming[1:-1], outgoing[1:-1], float(np.abs(outgoing).max()), 1e-12)
    assert np.allclose(right[:-1, 0], co[:-1, 0] + h / 3) and np.allclose(left[1:, 0], co[1:, 0] - h / 3)


def test_bspline_with_knots_at_the_keys_keeps_lines_and_never_overshoots():
    frames = np.array([1.0, 2.0, 7.0, 8.0, 15.0, 30.0])
    co, _, _ = ip.schoenberg_keys(frames, 3.0 - 0.5 * frames)
    assert_close(co[:, 1], 3.0 - 0.5 * frames, 10.0, 1e-13)
    rising = np.array([0.0, 0.1, 5.0, 5.2, 9.0, 9.5])
    result = ip.plan("BSPLINE", make_keys(frames, rising), ip.Options())
    curve = ip.evaluate(result.keys, dense_frames(frames, 50))
    assert np.all(np.diff(curve) >= -1e-12) and curve.min() >= 0.0 and curve.max() <= 9.5


def test_bspline_with_knots_at_the_keys_broadcasts_over_stacks():
    frames, values = random_curves(4, 6, seed=7)
    co, left, right = ip.schoenberg_keys(frames, values)
    assert co.shape == left.shape == right.shape == (4, 6, 2)
    for row in range(4):
        one = ip.schoenberg_keys(frames[row], values[row])
        assert all(np.array_equal(a[row], b) for a, b in zip((co, left, right), one))


def test_bspline_of_two_keys_is_their_straight_line():
    co, left, right = ip.bspline_keys([2.0, 8.0], [1.0, 4.0])
    assert np.array_equal(co, [[2.0, 1.0], [8.0, 4.0]])
    assert right[0] == pytest.approx([4.0, 2.0]) and left[1] == pytest.approx([6.0, 3.0])


def test_bspline_keys_broadcast_over_leading_axes():
    frames, values = random_curves(4, 6, seed=7)
    co, left, right = ip.bspline_keys(frames, values)
    assert co.shape == left.shape == right.shape == (4, 8, 2)
    single = ip.bspline_keys(frames[2], values[2])
    assert np.array_equal(co[2], single[0]) and np.array_equal(right[2], single[2])


# --- monotone -----------------------------------------------------------------------------------


def test_monotone_slopes_are_the_weighted_harmonic_mean_of_agreeing_chords():
    frames, values = np.array([0.0, 1.0, 4.0, 4.5]), np.array([0.0, 1.0, 4.0, 3.0])
    slopes = ip.monotone_slopes(frames, values)
    # Key 1: chords 1 and 1 (h 1 and 3): w1 = 2·3 + 1 = 7, w2 = 3 + 2·1 = 5 → (7 + 5)/(7 + 5) = 1.
    assert slopes[1] == pytest.approx(1.0)
    # Key 2 is a peak (chords 1 and −2): flat.
    assert slopes[2] == 0.0
    frames, values = np.array([0.0, 1.0, 3.0]), np.array([0.0, 2.0, 3.0])
    # Chords 2 and 0.5 (h 1 and 2): w1 = 2·2 + 1 = 5, w2 = 2 + 2 = 4 → 9/(5/2 + 4/0.5) = 9/10.5.
    assert ip.monotone_slopes(frames, values)[1] == pytest.approx(9 / 10.5)


def test_monotone_end_slopes_are_pchips_limited_three_point_slopes():
    frames, values = np.array([0.0, 1.0, 3.0]), np.array([0.0, 2.0, 3.0])
    slopes = ip.monotone_slopes(frames, values)
    # First key: ((2h_0 + h_1)Δ_0 − h_0Δ_1)/(h_0 + h_1) = ((2 + 2)·2 − 0.5)/3 = 2.5, sign of Δ_0.
    assert slopes[0] == pytest.approx(2.5)
    # Last key, mirrored: ((2·2 + 1)·0.5 − 2·2)/3 = −0.5, against Δ's sign: flat.
    assert slopes[-1] == 0.0
    # Chords 1 (h 3) and −6 (h 0.5) change sign: the first key's ((6 + 0.5)·1 − 3·(−6))/3.5 = 7
    # exceeds 3Δ_0 and is capped to 3; the last key's ((1 + 3)·(−6) − 0.5·1)/3.5 = −7 is within
    # 3·|Δ| = 18 and stays.
    frames, values = np.array([0.0, 3.0, 3.5]), np.array([0.0, 3.0, 0.0])
    slopes = ip.monotone_slopes(frames, values)
    assert slopes[0] == pytest.approx(3.0) and slopes[-1] == pytest.approx(-7.0)


def test_monotone_slopes_are_symmetric_under_time_reversal():
    frames, values = random_curves(20, 7, seed=15)
    forward = ip.monotone_slopes(frames, values)
    backward = ip.monotone_slopes(-frames[:, ::-1], values[:, ::-1])
    assert_close(backward[:, ::-1], -forward, 10.0, 1e-13)


def test_monotone_is_flat_at_extrema_and_plateaus():
    slopes = ip.monotone_slopes(FRAMES, VALUES)
    assert slopes[1] == 0.0 and slopes[2] == 0.0  # peak, dip
    assert slopes[3] == 0.0 and slopes[4] == 0.0  # the hold 4, 4


@pytest.mark.parametrize("shape", ["monotone", "arbitrary"])
def test_monotone_never_overshoots_its_keys_on_100_random_curves(shape):
    rng = np.random.default_rng(8 if shape == "monotone" else 9)
    for trial in range(100):
        count = int(rng.integers(2, 12))
        frames = np.cumsum(rng.uniform(0.05, 8.0, count))
        if shape == "monotone":
            steps = rng.exponential(1.0, count) * (rng.random(count) < 0.8)
            values = np.cumsum(steps) * rng.choice([-1, 1])
        else:
            values = rng.normal(0.0, 5.0, count)
            values[rng.random(count) < 0.2] = values[0]  # some repeats, for plateaus
        keys = make_keys(frames, values)
        result = ip.plan("MONOTONE", keys, ip.Options())
        assert_no_overlap(result.keys)
        samples = dense_frames(frames, 60)
        curve = ip.evaluate(result.keys, samples)
        k = np.clip(np.searchsorted(frames, samples, side="right") - 1, 0, count - 2)
        low = np.minimum(values[k], values[k + 1])
        high = np.maximum(values[k], values[k + 1])
        slack = 1e-12 * max(1.0, np.ptp(values))
        outside = (curve < low - slack) | (curve > high + slack)
        assert not outside.any(), f"trial {trial}: overshoot at frames {samples[outside][:5]}"


# --- Kochanek–Bartels --------------------------------------------------------------------------


def test_tcb_without_continuity_and_bias_is_the_cardinal_spline():
    for tension in (0.0, 0.6, -0.3):
        incoming, outgoing = ip.tcb_slopes(FRAMES, WAVE, tension)
        expected = ip.catmull_rom_slopes(FRAMES, WAVE, tension, "REPEAT")
        assert incoming == pytest.approx(expected, rel=1e-13)
        assert outgoing == pytest.approx(expected, rel=1e-13)


def test_tcb_slopes_follow_kochanek_bartels_with_the_unequal_interval_adjustment():
    tension, continuity, bias = 0.3, -0.5, 0.4
    incoming, outgoing = ip.tcb_slopes(FRAMES, WAVE, tension, continuity, bias)
    for k in range(1, 5):
        back, forward = WAVE[k] - WAVE[k - 1], WAVE[k + 1] - WAVE[k]
        h_back, h_forward = FRAMES[k] - FRAMES[k - 1], FRAMES[k + 1] - FRAMES[k]
        t, c, b = tension, continuity, bias
        d_out = (1 - t) * (1 + c) * (1 + b) / 2 * back + (1 - t) * (1 - c) * (1 - b) / 2 * forward
        d_in = (1 - t) * (1 - c) * (1 + b) / 2 * back + (1 - t) * (1 + c) * (1 - b) / 2 * forward
        # Per unit parameter of the segment each side belongs to, adjusted, then per frame.
        out_per_frame = d_out * 2 * h_forward / (h_back + h_forward) / h_forward
        in_per_frame = d_in * 2 * h_back / (h_back + h_forward) / h_back
        assert outgoing[k] == pytest.approx(out_per_frame, rel=1e-13)
        assert incoming[k] == pytest.approx(in_per_frame, rel=1e-13)
    # The first key: REPEAT's virtual key carries no change (back = 0), with h_back = h_0.
    h0 = FRAMES[1] - FRAMES[0]
    d_out = (1 - tension) * (1 - continuity) * (1 - bias) / 2 * (WAVE[1] - WAVE[0])
    expected = d_out * 2 / (2 * h0)
    assert outgoing[0] == pytest.approx(expected, rel=1e-13)


def test_tcb_continuity_breaks_the_key_and_zero_continuity_keeps_it_aligned():
    keys = make_keys(values=WAVE)
    broken = ip.plan("TCB", keys, ip.Options(continuity=0.5)).keys
    assert np.all(broken.handle_left_type[1:-1] == ip.HANDLE_FREE)
    smooth = ip.plan("TCB", keys, ip.Options(tension=0.2, bias=-0.7)).keys
    assert np.all(smooth.handle_left_type == ip.HANDLE_ALIGNED)
    incoming, outgoing = slopes_of(smooth)
    assert_close(incoming, outgoing, tolerance=1e-12)


# --- tangent types ------------------------------------------------------------------------------


def test_flat_and_linear_tangents():
    incoming, outgoing = ip.tangent_type_slopes(FRAMES, VALUES, "FLAT")
    assert np.array_equal(incoming, np.zeros(6)) and np.array_equal(outgoing, np.zeros(6))
    incoming, outgoing = ip.tangent_type_slopes(FRAMES, VALUES, "LINEAR")
    chords = np.diff(VALUES) / np.diff(FRAMES)
    assert incoming[1:] == pytest.approx(chords) and outgoing[:-1] == pytest.approx(chords)
    assert incoming[0] == pytest.approx(chords[0]) and outgoing[-1] == pytest.approx(chords[-1])
    keys = ip.plan("TANGENT", make_keys(), ip.Options(tangent_type="LINEAR")).keys
    # Broken where the two chords differ, aligned at the ends (one chord on both sides).
    assert list(keys.handle_left_type) == [3, 0, 0, 0, 0, 3]


def test_spline_tangents_are_catmull_rom_with_repeat_ends():
    incoming, outgoing = ip.tangent_type_slopes(FRAMES, VALUES, "SPLINE")
    expected = ip.catmull_rom_slopes(FRAMES, VALUES, 0.0, "REPEAT")
    assert np.array_equal(incoming, expected) and np.array_equal(outgoing, expected)


def test_clamped_tangents_are_flat_on_holds_and_extrema_and_spline_elsewhere():
    frames = np.array([1.0, 4.0, 5.5, 11.0, 12.0, 20.0, 23.0])
    values = np.array([0.0, 2.0, 1.5, 4.0, 4.0 + 1e-9, 6.0, 7.0])
    slopes, _ = ip.tangent_type_slopes(frames, values, "CLAMPED")
    spline = ip.catmull_rom_slopes(frames, values)
    assert list(slopes[1:5]) == [0.0, 0.0, 0.0, 0.0]  # peak, dip, and a hold within tolerance
    assert slopes[[0, 5, 6]] == pytest.approx(spline[[0, 5, 6]])
    assert spline[3] != 0.0 and spline[4] != 0.0


def test_plateau_tangents_are_flat_at_ends_and_extrema_and_never_overshoot():
    slopes, _ = ip.tangent_type_slopes(FRAMES, WAVE, "PLATEAU")
    assert slopes[0] == 0.0 and slopes[-1] == 0.0
    assert slopes[1] == 0.0 and slopes[3] == 0.0 and slopes[4] == 0.0  # dip, peak, dip
    # Key 2 rises from −1 to 3: the spline slope where the 3·min(chord) limit does not bite.
    frames = np.array([0.0, 1.0, 2.0, 10.0])
    values = np.array([0.0, 0.1, 5.0, 5.2])
    spline = ip.catmull_rom_slopes(frames, values)
    limited, _ = ip.tangent_type_slopes(frames, values, "PLATEAU")
    assert limited[1] == pytest.approx(min(spline[1], 3 * 0.1))
    assert limited[2] == pytest.approx(min(spline[2], 3 * 0.2 / 8))
    rng = np.random.default_rng(10)
    for trial in range(50):
        frames = np.cumsum(rng.uniform(0.05, 8.0, 8))
        values = np.cumsum(rng.exponential(1.0, 8))
        options = ip.Options(tangent_type="PLATEAU")
        keys = ip.plan("TANGENT", make_keys(frames, values), options).keys
        samples = dense_frames(frames, 50)
        k = np.clip(np.searchsorted(frames, samples, side="right") - 1, 0, 6)
        curve = ip.evaluate(keys, samples)
        slack = 1e-12 * np.ptp(values)
        assert np.all(curve >= values[k] - slack) and np.all(curve <= values[k + 1] + slack), trial


def test_custom_tangents_in_slope_and_angle_units():
    keys = make_keys()
    result = ip.plan("TANGENT", keys, ip.Options(tangent_in=0.75, tangent_out=5.0)).keys
    incoming, outgoing = slopes_of(result)
    assert incoming == pytest.approx(np.full(6, 0.75))
    assert outgoing == pytest.approx(np.full(6, 0.75))
    assert np.all(result.handle_left_type == ip.HANDLE_ALIGNED)
    options = ip.Options(tangent_unit="ANGLE", tangent_in=30.0, tangent_out=-45.0, broken=True)
    result = ip.plan("TANGENT", keys, options).keys
    incoming, outgoing = slopes_of(result)
    assert incoming == pytest.approx(np.full(6, math.tan(math.pi / 6)))
    assert outgoing == pytest.approx(np.full(6, -1.0))
    assert np.all(result.handle_right_type == ip.HANDLE_FREE)


def test_custom_tangent_weights_set_handle_lengths_and_overlaps_are_shortened():
    keys = make_keys()
    options = ip.Options(tangent_in=1.0, weight_in=0.2, weight_out=0.5)
    result = ip.plan("TANGENT", keys, options).keys
    durations = np.diff(FRAMES)
    assert FRAMES[1:] - result.handle_left[1:, 0] == pytest.approx(0.2 * durations)
    assert result.handle_right[:-1, 0] - FRAMES[:-1] == pytest.approx(0.5 * durations)
    # 0.9 + 0.9 > 1: both handles of a segment are scaled by 1/1.8 to meet, slopes kept.
    result = ip.plan("TANGENT", keys, ip.Options(tangent_in=1.0, weight_in=0.9, weight_out=0.9))
    assert_no_overlap(result.keys)
    assert result.keys.handle_right[:-1, 0] - FRAMES[:-1] == pytest.approx(0.5 * durations)
    assert slopes_of(result.keys)[0] == pytest.approx(np.ones(6))
    assert any("shortened 10 handles" in note for note in result.notes)


def test_lone_selected_keys_keep_both_segments_that_reach_unselected_keys():
    keys = make_keys(values=WAVE, select=[0, 0, 1, 0, 1, 0])
    # Key 3's handles reach 0.8 into its segments: a new third beside them would overlap.
    keys.handle_left[3] = (11.0 - 0.8 * 5.5, 3.0)
    keys.handle_right[3] = (11.0 + 0.8, 3.0)
    keys.handle_right[2] = (5.5 + 0.1, 2.5)
    keys.handle_left[4] = (12.0 - 0.1, 0.25)
    assert_no_overlap(keys)
    for mode, options in MODE_CASES:
        result = ip.plan(mode, keys, options)
        assert_unchanged(keys, result.keys, slice(None), slice(None))
        assert result.changed_keys == 0 and result.added_keys == 0, mode
        assert any("lone selected keys at frames 5.5, 12" in note for note in result.notes), mode


# --- ease, linear, stepped ----------------------------------------------------------------------


def test_sine_ease_in_out_follows_blenders_formula():
    keys = make_keys(values=WAVE)
    result = ip.plan("EASE", keys, ip.Options(ease_shape="SINE", ease="IN_OUT")).keys
    assert list(result.interpolation[:-1]) == [ip.INTERPOLATION_SINE] * 5
    assert list(result.easing[:-1]) == [ip.EASING_EASE_IN_OUT] * 5
    assert np.array_equal(result.handle_left, keys.handle_left)
    samples = dense_frames(FRAMES, 17)
    k = np.clip(np.searchsorted(FRAMES, samples, side="right") - 1, 0, 4)
    t0, t1, v0, v1 = FRAMES[k], FRAMES[k + 1], WAVE[k], WAVE[k + 1]
    expected = v0 - (v1 - v0) / 2 * (np.cos(np.pi * (samples - t0) / (t1 - t0)) - 1)
    assert_close(ip.evaluate(result, samples), expected, 4.0, 1e-13)


@pytest.mark.parametrize("ease", ["IN", "OUT"])
def test_sine_ease_in_and_out_follow_penner(ease):
    result = ip.plan("EASE", make_keys(values=WAVE), ip.Options(ease_shape="SINE", ease=ease)).keys
    samples = dense_frames(FRAMES, 17)
    k = np.clip(np.searchsorted(FRAMES, samples, side="right") - 1, 0, 4)
    x = (samples - FRAMES[k]) / (FRAMES[k + 1] - FRAMES[k])
    change = WAVE[k + 1] - WAVE[k]
    # Penner: easeInSine = c·(1 − cos(x·π/2)) + b (slow start), easeOutSine = c·sin(x·π/2) + b.
    shape = 1 - np.cos(x * np.pi / 2) if ease == "IN" else np.sin(x * np.pi / 2)
    assert_close(ip.evaluate(result, samples), WAVE[k] + change * shape, 4.0, 1e-13)


def test_sine_easing_auto_means_ease_in():
    keys = make_keys(values=WAVE, interpolation=ip.INTERPOLATION_SINE)
    assert ip.evaluate(keys, [2.0])[0] == pytest.approx(0.5 - 1.5 * (1 - math.cos(math.pi / 6)))


def test_cubic_ease_in_out_is_smoothstep_at_default_strength():
    result = ip.plan("EASE", make_keys(values=WAVE), ip.Options()).keys
    samples = dense_frames(FRAMES, 17)
    k = np.clip(np.searchsorted(FRAMES, samples, side="right") - 1, 0, 4)
    x = (samples - FRAMES[k]) / (FRAMES[k + 1] - FRAMES[k])
    expected = WAVE[k] + (WAVE[k + 1] - WAVE[k]) * (3 * x * x - 2 * x**3)
    assert_close(ip.evaluate(result, samples), expected, 4.0)
    # Flat on both sides inside; the end keys keep their outer handle (no eased segment there).
    assert list(result.handle_left_type) == [0, 3, 3, 3, 3, 0]


@pytest.mark.parametrize("ease", ["IN", "OUT", "IN_OUT"])
def test_cubic_ease_handles_are_flat_on_eased_sides_and_along_the_chord_elsewhere(ease):
    strength = 0.5
    result = ip.plan("EASE", make_keys(values=WAVE), ip.Options(ease=ease, strength=strength)).keys
    durations, chords = np.diff(FRAMES), np.diff(WAVE) / np.diff(FRAMES)
    incoming, outgoing = slopes_of(result)
    right_length = result.handle_right[:-1, 0] - FRAMES[:-1]
    left_length = FRAMES[1:] - result.handle_left[1:, 0]
    slow_start, slow_end = ease in ("IN", "IN_OUT"), ease in ("OUT", "IN_OUT")
    assert outgoing[:-1] == pytest.approx(np.zeros(5) if slow_start else chords)
    assert right_length == pytest.approx(durations * (strength / 2 if slow_start else 1 / 3))
    assert incoming[1:] == pytest.approx(np.zeros(5) if slow_end else chords)
    assert left_length == pytest.approx(durations * (strength / 2 if slow_end else 1 / 3))
    expected_type = ip.HANDLE_ALIGNED if ease == "IN_OUT" else ip.HANDLE_FREE
    assert np.all(result.handle_right_type[1:-1] == expected_type)


def test_ease_changes_only_segments_between_two_selected_keys():
    keys = make_keys(values=WAVE, select=[0, 1, 0, 0, 1, 1])
    result = ip.plan("EASE", keys, ip.Options(ease="IN_OUT"))
    assert_unchanged(keys, result.keys, [0, 1, 2, 3], [0, 1, 2, 3])
    assert result.keys.handle_right[4, 1] == WAVE[4] and result.keys.handle_left[5, 1] == WAVE[5]
    assert result.keys.handle_left[4].tobytes() == keys.handle_left[4].tobytes()
    assert any("lone selected keys at frames 4" in note for note in result.notes)
    assert result.changed_keys == 2


def test_linear_interpolates_and_points_its_handles_at_the_neighbours():
    keys = varied_keys(seed=11, count=6)
    result = ip.plan("LINEAR", keys, ip.Options()).keys
    assert np.all(result.interpolation == ip.INTERPOLATION_LINEAR)
    assert np.all(result.handle_left_type == ip.HANDLE_FREE)
    frames, values = keys.co[:, 0], keys.co[:, 1]
    assert result.handle_right[:-1] == pytest.approx((2 * keys.co[:-1] + keys.co[1:]) / 3)
    assert result.handle_left[1:] == pytest.approx((keys.co[:-1] + 2 * keys.co[1:]) / 3)
    samples = dense_frames(frames, 9)
    assert_close(ip.evaluate(result, samples), np.interp(samples, frames, values), 5.0, 1e-13)


def test_stepped_current_holds_each_value_and_leaves_the_handles():
    keys = varied_keys(seed=12, count=6)
    result = ip.plan("STEPPED", keys, ip.Options()).keys
    assert np.all(result.interpolation == ip.INTERPOLATION_CONSTANT)
    assert np.array_equal(result.handle_left, keys.handle_left)
    assert np.array_equal(result.handle_right_type, keys.handle_right_type)
    frames, values = keys.co[:, 0], keys.co[:, 1]
    samples = dense_frames(frames, 9)
    k = np.clip(np.searchsorted(frames, samples, side="right") - 1, 0, 5)
    assert np.array_equal(ip.evaluate(result, samples), values[k])


def test_stepped_next_shows_the_next_value_from_the_frame_after_each_key():
    frames = np.array([1.0, 5.0, 5.1, 9.0])
    values = np.array([0.0, 3.0, -2.0, 7.0])
    keys = make_keys(frames, values)
    result = ip.plan("STEPPED", keys, ip.Options(step="NEXT"))
    assert result.added_keys == 3 and result.changed_keys == 4
    new = result.keys
    # A hold 0.1 after each key (0.05 = h/2 on the 0.1-frame segment), carrying v_{k+1}.
    assert new.co[:, 0] == pytest.approx([1.0, 1.1, 5.0, 5.05, 5.1, 5.2, 9.0])
    assert new.co[:, 1] == pytest.approx([0.0, 3.0, 3.0, -2.0, -2.0, 7.0, 7.0])
    assert np.all(new.interpolation == ip.INTERPOLATION_CONSTANT)
    assert np.all(new.select)
    # Hold handles: flat, a third of the way toward each neighbour; the key's right one likewise.
    holds, gaps = [1, 3, 5], np.array([0.1, 0.05, 0.1])
    assert new.handle_left[holds, 0] == pytest.approx(new.co[holds, 0] - gaps / 3)
    third_to_next = (frames[1:] - new.co[holds, 0]) / 3
    assert new.handle_right[holds, 0] == pytest.approx(new.co[holds, 0] + third_to_next)
    assert np.array_equal(new.handle_left[holds, 1], new.co[holds, 1])
    assert new.handle_right[[0, 2, 4], 0] == pytest.approx(frames[:-1] + gaps / 3)
    assert ip.evaluate(new, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 9.0]) == pytest.approx(
        [0.0, 3.0, 3.0, 3.0, 3.0, 7.0, 7.0, 7.0]
    )
    assert_no_overlap(new)
    assert any("hold keys" in note for note in result.notes)


def test_stepped_next_refuses_keys_too_close_for_a_hold_key():
    # Blender merges keys closer than 0.01 frames: a hold key there would silently replace a key.
    keys = make_keys(np.array([1.0, 5.0, 5.03, 9.0]), np.array([0.0, 3.0, -2.0, 7.0]))
    with pytest.raises(ValueError, match="keys: stepped next needs keys more than 0.04 frames apart"):
        ip.plan("STEPPED", keys, ip.Options(step="NEXT"))


def test_stepped_next_holds_only_the_segments_between_selected_keys():
    keys = make_keys(values=WAVE, select=[0, 1, 1, 1, 0, 0])
    keys.handle_left_type[1] = ip.HANDLE_AUTO
    result = ip.plan("STEPPED", keys, ip.Options(step="NEXT"))
    assert result.added_keys == 2 and len(result.keys.co) == 8
    assert_unchanged(keys, result.keys, [0, 4, 5], [0, 6, 7])
    # The selection's first key keeps the segment before it: its left handle stays, frozen FREE
    # (as AUTO Blender would recompute it against the new hold key).
    assert result.keys.handle_left[1].tobytes() == keys.handle_left[1].tobytes()
    assert result.keys.handle_left_type[1] == ip.HANDLE_FREE
    # Its last key keeps the segment after it: interpolation and right handle as they were.
    assert result.keys.interpolation[5] == keys.interpolation[3]
    assert result.keys.handle_right[5].tobytes() == keys.handle_right[3].tobytes()


# --- every mode: selection, native output, no overlaps ------------------------------------------


def key_index_by_frame(before, after):
    """For each key of `before` the index of the key with the same frame in `after`, or -1."""
    index = np.searchsorted(after.co[:, 0], before.co[:, 0])
    index = np.clip(index, 0, len(after.co) - 1)
    return np.where(after.co[index, 0] == before.co[:, 0], index, -1)


@pytest.mark.parametrize(("mode", "options"), MODE_CASES, ids=MODE_IDS)
def test_every_mode_changes_only_selected_keys_and_never_overlaps_handles(mode, options):
    for seed in range(5):
        keys = varied_keys(seed=seed, count=10)
        keys.select = np.random.default_rng(seed + 100).random(10) < 0.6
        assert_no_overlap(keys)
        pristine = keys.copy()
        result = ip.plan(mode, keys, options)
        assert_unchanged(pristine, keys, slice(None), slice(None))  # the input is untouched
        unselected = np.flatnonzero(~keys.select)
        after = key_index_by_frame(keys, result.keys)[unselected]
        assert np.all(after >= 0), "an unselected key moved"
        assert_unchanged(keys, result.keys, unselected, after)
        assert_no_overlap(result.keys)
        assert len(result.keys.co) == len(keys.co) + result.added_keys
        assert np.all(np.diff(result.keys.co[:, 0]) > 0)


@pytest.mark.parametrize(("mode", "options"), CUBIC_CASES)
def test_cubic_modes_write_bezier_keys_with_free_or_aligned_handles(mode, options):
    keys = varied_keys(seed=13, count=10)
    result = ip.plan(mode, keys, options).keys
    assert np.all(result.interpolation == ip.INTERPOLATION_BEZIER)
    for types in (result.handle_left_type, result.handle_right_type):
        assert set(types.tolist()) <= {ip.HANDLE_FREE, ip.HANDLE_ALIGNED}
    incoming, outgoing = slopes_of(result)
    aligned = result.handle_left_type == ip.HANDLE_ALIGNED
    assert np.array_equal(aligned, result.handle_right_type == ip.HANDLE_ALIGNED)
    assert_close(incoming[aligned], outgoing[aligned], 10.0, 1e-12)


@pytest.mark.parametrize("mode", ["CATMULL_ROM", "MONOTONE", "TCB"])
def test_local_modes_use_the_real_neighbours_selected_or_not(mode):
    keys = make_keys(values=WAVE, select=[0, 1, 1, 1, 0, 0])
    whole = ip.plan(mode, make_keys(values=WAVE), ip.Options()).keys
    partial = ip.plan(mode, keys, ip.Options()).keys
    # The inner sides are the whole curve's; the sides facing unselected keys stay as they were.
    for k, left, right in ((1, keys, whole), (2, whole, whole), (3, whole, keys)):
        assert np.array_equal(partial.handle_left[k], left.handle_left[k])
        assert np.array_equal(partial.handle_right[k], right.handle_right[k])


def test_natural_solves_each_run_of_selected_keys_as_its_own_curve():
    frames = np.array([1.0, 4.0, 5.5, 11.0, 12.0, 20.0, 21.0, 25.0, 26.5, 30.0])
    values = np.array([0.5, -1.0, 2.5, 3.0, 0.25, 1.0, 4.0, -2.0, 0.0, 1.0])
    select = [1, 1, 1, 1, 0, 1, 1, 0, 1, 0]
    for end in ("ZERO_SLOPE", "NATURAL", "NOT_A_KNOT"):
        result = ip.plan("NATURAL", make_keys(frames, values, select), ip.Options(natural_end=end))
        incoming, outgoing = slopes_of(result.keys)
        for start, stop in ((0, 4), (5, 7)):
            expected = ip.natural_slopes(frames[start:stop], values[start:stop], end)
            # Inner sides only: the last key of each run faces an unselected key, kept as it was.
            assert_close(incoming[start + 1 : stop], expected[1:], 3.0, 1e-12)
            assert_close(outgoing[start : stop - 1], expected[:-1], 3.0, 1e-12)
        assert result.changed_keys == 6
        assert any("lone selected keys at frames 26.5" in note for note in result.notes)


def test_periodic_runs_need_equal_end_values():
    frames = np.array([1.0, 4.0, 5.5, 11.0, 12.0, 20.0])
    values = np.array([0.5, -1.0, 0.5, 3.0, 0.0, 3.0])
    keys = make_keys(frames, values, select=[1, 1, 1, 0, 1, 1])
    with rejects("values: PERIODIC needs the first and last values equal"):
        ip.plan("NATURAL", keys, ip.Options(natural_end="PERIODIC"))
    keys.select = np.array([1, 1, 1, 0, 0, 0], dtype=bool)
    result = ip.plan("NATURAL", keys, ip.Options(natural_end="PERIODIC"))
    _, outgoing = slopes_of(result.keys)
    assert_close(outgoing[:2], ip.natural_slopes(frames[:3], values[:3], "PERIODIC")[:2], 3.0, 1e-12)


def test_bspline_replaces_each_run_by_its_own_bspline():
    frames = np.array([1.0, 4.0, 5.5, 11.0, 12.0, 20.0, 21.0, 25.0, 26.5])
    values = np.array([0.5, -1.0, 2.5, 3.0, 0.25, 1.0, 4.0, -2.0, 0.0])
    keys = make_keys(frames, values, select=[0, 1, 1, 1, 1, 0, 1, 1, 0])
    result = ip.plan("BSPLINE", keys, ip.Options(bspline_knots="UNIFORM"))
    assert result.added_keys == 2 and result.changed_keys == 6
    co, left, right = ip.bspline_keys(frames[1:5], values[1:5])
    assert np.array_equal(result.keys.co[1:7], co)
    assert np.array_equal(result.keys.handle_right[1:6], right[:-1])
    assert np.array_equal(result.keys.handle_left[2:7], left[1:])
    # The run's outer handles face unselected keys: they stay as they were.
    assert result.keys.handle_left[1].tobytes() == keys.handle_left[1].tobytes()
    assert result.keys.handle_right[6].tobytes() == keys.handle_right[4].tobytes()
    # The two-key run is a straight line: keys stay, the handles between them along it.
    assert np.array_equal(result.keys.co[8:10], keys.co[6:8])
    incoming, outgoing = slopes_of(result.keys)
    assert outgoing[8] == pytest.approx(-1.5) and incoming[9] == pytest.approx(-1.5)


@pytest.mark.parametrize(("mode", "options"), MODE_CASES, ids=MODE_IDS)
def test_segments_reaching_unselected_keys_evaluate_exactly_as_before(mode, options):
    keys = varied_keys(seed=21, count=12)
    keys.co[:, 1] = np.round(keys.co[:, 1], 1)
    keys.select = np.array([0, 1, 1, 1, 0, 0, 1, 1, 0, 1, 1, 1], dtype=bool)
    if options.natural_end == "PERIODIC":
        keys.co[[3, 7, 11], 1] = keys.co[[1, 6, 9], 1]  # each run ends on the value it starts with
    result = ip.plan(mode, keys, options)
    frames = keys.co[:, 0]
    inside = (np.arange(25) + 0.5) / 25
    for k in range(len(frames) - 1):
        if keys.select[k] and keys.select[k + 1]:
            continue
        samples = frames[k] + (frames[k + 1] - frames[k]) * inside
        before, after = ip.evaluate(keys, samples), ip.evaluate(result.keys, samples)
        assert np.array_equal(before, after), f"{mode}: the segment {frames[k]:g}–{frames[k + 1]:g} changed"
    # The boundary keys stay on their frames and values, and say FREE where they broke.
    for k in (1, 3, 6, 7, 9):
        (index,) = np.flatnonzero(result.keys.co[:, 0] == frames[k])
        assert result.keys.co[index, 1] == keys.co[k, 1]


def test_no_selected_keys_changes_nothing():
    keys = varied_keys(seed=14)
    keys.select[:] = False
    for mode in ip.MODES:
        result = ip.plan(mode, keys, ip.Options())
        assert result.changed_keys == 0 and result.added_keys == 0
        assert_unchanged(keys, result.keys, slice(None), slice(None))


def test_plan_without_options_uses_the_defaults():
    keys = make_keys(values=WAVE)
    default, explicit = ip.plan("NATURAL", keys).keys, ip.plan("NATURAL", keys, ip.Options()).keys
    assert np.array_equal(default.handle_right, explicit.handle_right)


# --- many curves at once -------------------------------------------------------------------------


def mixed_curves(seed=0):
    """A list as the operator might pass it, shuffled: 17 fully selected curves of 9 keys and 16 of
    3 (enough to stack even for NATURAL), 2 of 12, one each of 5, 2 and 1500 keys (too long for
    the local modes to stack), one partially selected 9-key curve and one with nothing selected.
    Every curve's runs of selected keys end on the value they start with, so PERIODIC can solve
    them all."""
    lengths = [9] * 17 + [3] * 16 + [12, 12, 5, 2, 1500]
    curves = [varied_keys(seed=seed + index, count=count) for index, count in enumerate(lengths)]
    for keys in curves:
        keys.co[-1, 1] = keys.co[0, 1]
    partial = varied_keys(seed=seed + 100, count=9)
    partial.select = np.array([1, 1, 1, 0, 1, 1, 0, 1, 0], dtype=bool)
    partial.co[2, 1], partial.co[5, 1] = partial.co[0, 1], partial.co[4, 1]
    unselected = varied_keys(seed=seed + 101, count=6)
    unselected.select[:] = False
    curves += [partial, unselected]
    order = np.random.default_rng(seed).permutation(len(curves))
    return [curves[index] for index in order]


def assert_same_results(actual, expected):
    """Bit for bit: every Keys field's dtype, shape and bytes, and the counts and notes."""
    assert len(actual) == len(expected)
    for new, old in zip(actual, expected):
        assert (new.changed_keys, new.added_keys) == (old.changed_keys, old.added_keys)
        assert new.notes == old.notes
        for name in data._KEY_FIELDS:
            a, b = getattr(new.keys, name), getattr(old.keys, name)
            assert a.dtype == b.dtype and np.array_equal(a, b), name
            assert a.tobytes() == b.tobytes(), name


MANY_CASES = MODE_CASES + [("NATURAL", ip.Options(natural_end="PERIODIC"))]
MANY_IDS = MODE_IDS + ["NATURAL-PERIODIC"]


def stack_everything(monkeypatch) -> None:
    """Stacks of any size, split into chunks: the results must not depend on how curves stack."""
    monkeypatch.setattr(planners, "_NATURAL_STACK_CURVES", 1)
    monkeypatch.setattr(planners, "_LOCAL_STACK_KEYS", 40)
    monkeypatch.setattr(planners, "_NATURAL_STACK_KEYS", 40)


@pytest.mark.parametrize(("mode", "options"), MANY_CASES, ids=MANY_IDS)
@pytest.mark.parametrize("stacking", ["default", "every-stack-size"])
def test_plan_many_is_plan_for_every_curve_bit_for_bit(mode, options, stacking, monkeypatch):
    if stacking == "every-stack-size":
        stack_everything(monkeypatch)
    for seed in (0, 1):
        curves = mixed_curves(seed)
        pristine = [keys.copy() for keys in curves]
        expected = [ip.plan(mode, keys, options) for keys in curves]
        assert_same_results(ip.plan_many(mode, curves, options), expected)
        for before, after in zip(pristine, curves):
            assert_unchanged(before, after, slice(None), slice(None))  # the inputs are untouched


def test_plan_many_of_nothing_and_without_options():
    assert ip.plan_many("NATURAL", []) == []
    # As the loop it stands for: no curve, no plan() call, no complaint about the mode.
    assert ip.plan_many("HERMITE", []) == []
    curves = mixed_curves(2)
    expected = [ip.plan("NATURAL", keys) for keys in curves]
    assert_same_results(ip.plan_many("NATURAL", tuple(curves)), expected)


WHOLE_CASES = [case for case in MANY_CASES if case[0] in batch.WHOLE_MODES]
WHOLE_IDS = [name for case, name in zip(MANY_CASES, MANY_IDS) if case[0] in batch.WHOLE_MODES]


def whole_curves(seed):
    """mixed_curves' fully selected curves (every length, 17 of one), laid end to end."""
    curves = [keys for keys in mixed_curves(seed) if keys.select.all()]
    offsets = np.concatenate([[0], np.cumsum([len(keys.co) for keys in curves])])
    return curves, np.concatenate([keys.co for keys in curves]), offsets


@pytest.mark.parametrize(("mode", "options"), WHOLE_CASES, ids=WHOLE_IDS)
@pytest.mark.parametrize("stacking", ["default", "every-stack-size"])
def test_plan_whole_is_plan_for_every_curve_bit_for_bit(mode, options, stacking, monkeypatch):
    if stacking == "every-stack-size":
        stack_everything(monkeypatch)
    for seed in (0, 1):
        curves, co, offsets = whole_curves(seed)
        pristine = co.copy()
        whole = batch.plan_whole(mode, co, offsets, options)
        assert np.array_equal(co, pristine)  # the input is untouched
        shortened = 0
        for index, keys in enumerate(curves):
            expected = ip.plan(mode, keys, options)
            rows = slice(offsets[index], offsets[index + 1])
            for name, got in (("handle_left", whole.handle_left), ("handle_right", whole.handle_right),
                              ("handle_left_type", whole.handle_type), ("handle_right_type", whole.handle_type),
                              ("interpolation", whole.interpolation)):
                want = getattr(expected.keys, name)
                assert got[rows].tobytes() == want.astype(got.dtype).tobytes(), (index, name)
                assert np.array_equal(got[rows], want)
            # What plan_whole leaves to the curve is what plan() keeps.
            for name in ("co", "easing", "select"):
                assert np.array_equal(getattr(expected.keys, name), getattr(keys, name)), name
            assert expected.changed_keys == len(keys.co) and expected.added_keys == 0
            shortened += sum(int(note.split()[1]) for note in expected.notes if note.startswith("shortened"))
        assert whole.shortened == shortened


def test_plan_whole_shortens_overlapping_handles_within_curves_only():
    # Weights of 0.9 overlap every segment's two handles; the seam between the curves is no segment.
    options = ip.Options(tangent_in=1.0, weight_in=0.9, weight_out=0.9)
    co = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [0.5, 5.0], [3.0, 1.0]])
    whole = batch.plan_whole("TANGENT", co, np.array([0, 3, 5]), options)
    assert whole.shortened == 6
    assert (whole.handle_right[:-1, 0] <= whole.handle_left[1:, 0])[[0, 1, 3]].all()
    # The first curve's last right handle passes the second curve's first key: left alone.
    assert whole.handle_right[2, 0] == pytest.approx(2.9) and whole.handle_left[3, 0] == pytest.approx(0.5 - 2.25)


BAD_WHOLE = {
    "mode": (("BSPLINE", [[0.0, 0.0], [1.0, 1.0]], [0, 2]), "mode must be one of"),
    "co shape": (("NATURAL", [0.0, 1.0, 2.0], [0, 3]), "co must have shape (N, 2)"),
    "offsets end": (("NATURAL", [[0.0, 0.0], [1.0, 1.0]], [0, 3]), "offsets must rise from 0 to 2"),
    "offsets falling": (("NATURAL", [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]], [0, 3, 2, 3]), "offsets must rise"),
    "offsets floats": (("NATURAL", [[0.0, 0.0], [1.0, 1.0]], [0.0, 2.0]), "offsets must be a 1-D integer"),
    "one key": (("NATURAL", [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]], [0, 2, 3]), "co: curve 1: keys: need at least 2 keys"),
    "non-finite": (("CATMULL_ROM", [[0.0, 0.0], [1.0, np.nan], [2.0, 0.0], [3.0, 1.0]], [0, 2, 4]), "co: curve 0: keys must be finite"),
    "not increasing": (("MONOTONE", [[0.0, 0.0], [1.0, 1.0], [3.0, 0.0], [3.0, 1.0]], [0, 2, 4]), "co: curve 1: keys: frames must be strictly increasing"),
    "periodic ends": (("NATURAL", [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [3.0, 1.0]], [0, 4]), "PERIODIC"),
}


@pytest.mark.parametrize(("arguments", "message"), BAD_WHOLE.values(), ids=BAD_WHOLE.keys())
def test_plan_whole_refuses_bad_input_naming_it(arguments, message):
    mode, co, offsets = arguments
    options = ip.Options(natural_end="PERIODIC") if message == "PERIODIC" else None
    with pytest.raises(ValueError, match=re.escape(message) if message != "PERIODIC" else "first and last"):
        batch.plan_whole(mode, np.array(co), np.array(offsets), options)


def duplicate_frames(keys):
    keys.co[1, 0] = keys.co[0, 0]


def non_finite_value(keys):
    keys.co[1, 1] = math.nan


def open_ends(keys):
    keys.co[-1, 1] = keys.co[0, 1] + 1.0


def open_first_run(keys):
    keys.co[2, 1] = keys.co[0, 1] + 1.0


def hold_too_close(keys):
    keys.co[1, 0] = keys.co[0, 0] + 0.02


def not_keys(keys):
    keys.co = keys.co[:, :1]


PERIODIC = ip.Options(natural_end="PERIODIC")

#: (mode, options, {place: damage}); places in mixed_curves(0), by role: "first", "last", the
#: partially selected curve ("partial", planned alone) and the fully selected 9-key curves, which
#: stack, just before and just after it ("stacked_before", "stacked_after").
BAD_LISTS = {
    "bad keys": ("CATMULL_ROM", ip.Options(), {"stacked_before": duplicate_frames}),
    "first of two bad keys": (
        "NATURAL", ip.Options(), {"first": non_finite_value, "stacked_after": duplicate_frames}
    ),
    "malformed keys": ("TCB", ip.Options(), {"partial": not_keys, "last": non_finite_value}),
    "stacked periodic first": (
        "NATURAL", PERIODIC, {"stacked_before": open_ends, "partial": open_first_run}
    ),
    "unstacked periodic first": (
        "NATURAL", PERIODIC, {"partial": open_first_run, "stacked_after": open_ends}
    ),
    "periodic before bad keys": (
        "NATURAL", PERIODIC, {"stacked_before": open_ends, "last": not_keys}
    ),
    "bad keys before periodic": (
        "NATURAL", PERIODIC, {"first": not_keys, "stacked_after": open_ends}
    ),
    "stepped next": (
        "STEPPED", ip.Options(step="NEXT"), {"stacked_before": hold_too_close, "last": not_keys}
    ),
}


@pytest.mark.parametrize("case", BAD_LISTS)
def test_plan_many_fails_as_the_loop_at_the_first_bad_curve(case):
    mode, options, damages = BAD_LISTS[case]
    curves = mixed_curves(0)
    full_nines = [i for i, keys in enumerate(curves) if len(keys.co) == 9 and keys.select.all()]
    partial = next(i for i, keys in enumerate(curves) if 0 < keys.select.sum() < len(keys.co))
    places = {
        "first": 0,
        "last": len(curves) - 1,
        "partial": partial,
        "stacked_before": max(i for i in full_nines if i < partial),
        "stacked_after": min(i for i in full_nines if i > partial),
    }
    assert len(set(places.values())) == len(places)
    for place, damage in damages.items():
        damage(curves[places[place]])
    # Each damaged curve fails on its own, each differently: the message tells which one failed.
    messages = []
    for place in damages:
        with pytest.raises(ValueError) as alone:
            ip.plan(mode, curves[places[place]], options)
        messages.append(str(alone.value))
    assert len(set(messages)) == len(messages)
    with pytest.raises(ValueError) as expected:
        [ip.plan(mode, keys, options) for keys in curves]
    with pytest.raises(ValueError) as actual:
        ip.plan_many(mode, curves, options)
    first = min(damages, key=places.get)
    assert str(actual.value) == str(expected.value) == messages[list(damages).index(first)]
    with rejects("mode must be one of CATMULL_ROM"):
        ip.plan_many("HERMITE", curves, options)
    with rejects("options must be an Options"):
        ip.plan_many(mode, curves, {"natural_end": "PERIODIC"})


# --- bad input ------------------------------------------------------------------------------------


@pytest.mark.parametrize("count", [0, 1])
def test_too_few_keys(count):
    points = np.zeros((count, 2))
    keys = ip.Keys(points, points, points, *[np.zeros(count, int)] * 4, np.ones(count, bool))
    with rejects(f"keys: need at least 2 keys, got {count}"):
        ip.plan("CATMULL_ROM", keys, ip.Options())
    with rejects(f"times: need at least 2 keys, got {count}"):
        ip.natural_slopes(np.arange(count, dtype=float), np.zeros(count))


def test_duplicate_frames():
    keys = make_keys()
    keys.co[3, 0] = keys.co[2, 0]
    with rejects("keys: frames must be strictly increasing; frames 5.5 and 5.5 coincide"):
        ip.plan("NATURAL", keys, ip.Options())
    with rejects("times: frames must be strictly increasing; frames 4.0 and 3.0 are out of order"):
        ip.catmull_rom_slopes([1.0, 4.0, 3.0], [0.0, 1.0, 2.0])


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_keys_and_values(bad):
    keys = make_keys()
    keys.co[2, 1] = bad
    with rejects("keys: co must be finite; key 2 has (5.5,"):
        ip.plan("CATMULL_ROM", keys, ip.Options())
    keys = make_keys()
    keys.handle_right[4, 0] = bad
    with rejects("keys: handle_right must be finite; key 4"):
        ip.evaluate(keys, [2.0])
    values = VALUES.copy()
    values[1] = bad
    with rejects("values must be finite"):
        ip.natural_slopes(FRAMES, values)
    with rejects("times must be finite"):
        ip.monotone_slopes(values, FRAMES)


@pytest.mark.parametrize("tension", [math.nan, math.inf])
def test_non_finite_tension(tension):
    with rejects(f"tension must be in [-1, 1], got {tension!r}"):
        ip.plan("CATMULL_ROM", make_keys(), ip.Options(tension=tension))
    with rejects(f"tension must be in [-1, 1], got {tension!r}"):
        ip.catmull_rom_slopes(FRAMES, VALUES, tension)


@pytest.mark.parametrize("name", ["tension", "continuity", "bias"])
@pytest.mark.parametrize("value", [-1.5, 1.0001])
def test_tcb_parameters_out_of_range(name, value):
    with rejects(f"{name} must be in [-1, 1], got {value!r}"):
        ip.Options(**{name: value})
    with rejects(f"{name} must be in [-1, 1], got {value!r}"):
        ip.tcb_slopes(FRAMES, VALUES, **{name: value})


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("strength", 1.5, "strength must be in [0, 1], got 1.5"),
        ("weight_in", 0.0, "weight_in must be in (0, 1], got 0.0"),
        ("weight_out", 1.2, "weight_out must be in (0, 1], got 1.2"),
        ("tangent_in", math.nan, "tangent_in must be finite, got nan"),
        ("broken", 1, "broken must be True or False, got 1"),
        ("tension", "0.5", "tension must be a real number, got '0.5'"),
    ],
)
def test_options_out_of_range(name, value, message):
    with rejects(message):
        ip.Options(**{name: value})


def test_tangent_angle_must_be_inside_90_degrees():
    with rejects("tangent_out must be in (-90, 90), got 90.0"):
        ip.Options(tangent_unit="ANGLE", tangent_out=90.0)
    assert ip.Options(tangent_unit="SLOPE", tangent_out=90.0).tangent_out == 90.0


def test_unknown_mode_end_condition_and_kind():
    with rejects("mode must be one of CATMULL_ROM, NATURAL"):
        ip.plan("HERMITE", make_keys(), ip.Options())
    with rejects("natural_end must be one of ZERO_SLOPE, NATURAL, NOT_A_KNOT, PERIODIC, got 'X'"):
        ip.Options(natural_end="X")
    with rejects("catmull_rom_end must be one of REPEAT, REFLECT, ZERO, got 'MIRROR'"):
        ip.Options(catmull_rom_end="MIRROR")
    with rejects("end must be one of REPEAT, REFLECT, ZERO, got 'NATURAL'"):
        ip.catmull_rom_slopes(FRAMES, VALUES, end="NATURAL")
    with rejects("end must be one of ZERO_SLOPE"):
        ip.natural_slopes(FRAMES, VALUES, end="REPEAT")
    with rejects("kind must be one of FLAT, LINEAR, SPLINE, CLAMPED, PLATEAU, got 'AUTO'"):
        ip.tangent_type_slopes(FRAMES, VALUES, "AUTO")
    unknown = {
        "ease": "BOTH",
        "ease_shape": "QUAD",
        "step": "TWOS",
        "tangent_type": "STEP",
        "tangent_unit": "RADIANS",
    }
    for name, value in unknown.items():
        with rejects(f"{name} must be one of"):
            ip.Options(**{name: value})


def test_periodic_with_mismatched_ends():
    message = "values: PERIODIC needs the first and last values equal (within 1e-09 of the value"
    with rejects(message + " range), got 0.0 and -1.0"):
        ip.natural_slopes(FRAMES, VALUES, "PERIODIC")
    values = VALUES.copy()
    values[-1] = values[0] + 1e-9  # inside 1e-9 of the range 5
    assert np.all(np.isfinite(ip.natural_slopes(FRAMES, values, "PERIODIC")))
    values[-1] = values[0] + 1e-8  # outside
    with rejects("values: PERIODIC needs"):
        ip.natural_slopes(FRAMES, values, "PERIODIC")


def test_malformed_keys_and_arguments():
    keys = make_keys()
    keys.handle_left = keys.handle_left[:5]
    with rejects("keys: handle_left must have shape (6, 2), got (5, 2)"):
        ip.plan("LINEAR", keys, ip.Options())
    keys = make_keys()
    keys.interpolation = keys.interpolation.astype(float)
    with rejects("keys: interpolation must hold integers"):
        ip.plan("LINEAR", keys, ip.Options())
    with rejects("keys must be a Keys"):
        ip.plan("LINEAR", {"co": []}, ip.Options())
    with rejects("options must be an Options"):
        ip.plan("LINEAR", make_keys(), {"tension": 0.0})
    with rejects("times and values must be arrays of numbers of one shape"):
        ip.natural_slopes(np.arange(4.0), np.zeros(5))
    with rejects("slopes_in must be finite"):
        ip.hermite_handles(FRAMES, VALUES, np.full(6, math.nan), 0.0)
    with rejects("weight_out must be in [0, 1], got 2.0"):
        ip.hermite_handles(FRAMES, VALUES, 0.0, 0.0, weight_out=2.0)
    with rejects("frames must be finite"):
        ip.evaluate(make_keys(), [math.nan])
    keys = make_keys()
    keys.interpolation[1] = 4  # BOUNCE passes through plan() but evaluate() does not know it
    with rejects("keys: evaluate supports CONSTANT, LINEAR, BEZIER and SINE; key 1 (frame 4.0)"):
        ip.evaluate(keys, [2.0])


def test_the_bezier_parameter_solve_matches_plain_bisection() -> None:
    # Monotone x components, including zero-length handles (x′ = 0 at an end, where Newton alone
    # stalls) and handles reaching the far key; the reference is 60 bisection steps.
    rng = np.random.default_rng(7)
    count = 4000
    x0 = rng.uniform(-1000, 1000, count)
    span = rng.uniform(0.01, 50, count)
    out = rng.choice([0.0, 1 / 3, 1.0], count) * rng.uniform(0, 1, count)
    back = rng.choice([0.0, 1 / 3, 1.0], count) * rng.uniform(0, 1, count)
    total = np.maximum(out + back, 1.0)
    x1, x2, x3 = x0 + span * out / total, x0 + span * (1 - back / total), x0 + span
    frames = x0 + span * rng.uniform(0, 1, count)

    def x_of(u):
        w = 1 - u
        return w**3 * x0 + 3 * w * w * u * x1 + 3 * w * u * u * x2 + u**3 * x3

    low, high = np.zeros(count), np.ones(count)
    for _ in range(60):
        middle = (low + high) / 2
        below = x_of(middle) < frames
        low, high = np.where(below, middle, low), np.where(below, high, middle)
    solved = evaluation._solve_parameter(x0, x1, x2, x3, frames)
    assert (np.abs(x_of(solved) - frames) <= 1e-12 * (np.abs(x0) + span)).all()
    flat = (np.abs(out) < 1e-12) | (np.abs(back) < 1e-12)
    np.testing.assert_allclose(solved[~flat], (low + high)[~flat] / 2, rtol=0, atol=1e-9)
