"""core/wire against cases worked by hand: a straight wire bent 90°, a scaled wire, two wires
meeting, and the identity and tie rules the modifier relies on."""

import math

import numpy as np
import pytest

from core import wire

STRAIGHT = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
#: The straight wire with its second segment turned 90° about z at (1, 0, 0).
BENT = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]])
OPEN = wire.segments([3], [False])


def bent(**settings) -> wire.Wire:
    return wire.Wire(STRAIGHT, BENT, OPEN, **{"radius": 1.0, **settings})


def test_segments_join_consecutive_points_and_close_cyclic_splines():
    assert wire.segments([3, 4], [False, True]).tolist() == [[0, 1], [1, 2], [3, 4], [4, 5], [5, 6], [6, 3]]
    assert wire.segments([2], [True]).tolist() == [[0, 1]]
    assert wire.segments([1, 0], [False, True]).shape == (0, 2)


def test_a_point_on_the_bent_wire_follows_it():
    moved = wire.deform([[1.5, 0.0, 0.0]], [bent()])
    np.testing.assert_allclose(moved, [[1.0, 0.5, 0.0]], atol=1e-15)


def test_bent_wire_rotates_the_offset_about_the_minimal_axis_by_its_share_of_the_angle():
    f = (1 - 0.1**2) ** 2
    angle = f * math.pi / 2
    moved = wire.deform([[1.5, 0.1, 0.0]], [bent()])
    # p_R = (1.5, 0, 0) moves to W(u) = (1, 0.5, 0); the offset (0, 0.1, 0) turns about +z.
    expected = [1.5 - 0.1 * math.sin(angle) - 0.5 * f, 0.1 * math.cos(angle) + 0.5 * f, 0.0]
    np.testing.assert_allclose(moved[0], expected, atol=1e-15)
    # An offset along the axis is not turned; rotation 0 turns nothing.
    along = wire.deform([[1.5, 0.0, 0.1]], [bent()])
    np.testing.assert_allclose(along[0], [1.5 - 0.5 * f, 0.5 * f, 0.1], atol=1e-15)
    still = wire.deform([[1.5, 0.1, 0.0]], [bent(rotation=0.0)])
    np.testing.assert_allclose(still[0], [1.5 - 0.5 * f, 0.1 + 0.5 * f, 0.0], atol=1e-15)


def test_a_scaled_wire_scales_offsets_about_the_closest_point_by_the_falloff():
    scaled = wire.Wire(STRAIGHT, STRAIGHT, OPEN, radius=1.0, scale=2.0)
    f = (1 - 0.5**2) ** 2
    moved = wire.deform([[0.5, 0.5, 0.0], [0.5, 0.0, 1.5]], [scaled])
    np.testing.assert_allclose(moved, [[0.5, 0.5 * (1 + f), 0.0], [0.5, 0.0, 1.5]], atol=1e-15)


def test_two_wires_meeting_blend_by_the_size_of_their_displacements():
    rest_x = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    rest_z = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]])
    pair = wire.segments([2], [False])
    first = wire.Wire(rest_x, rest_x + [1.0, 0.0, 0.0], pair, radius=1.0)
    second = wire.Wire(rest_z, rest_z + [0.0, 2.0, 0.0], pair, radius=1.0)
    # At the crossing F = 1 for both: Δ1 = (1, 0, 0), Δ2 = (0, 2, 0).
    np.testing.assert_allclose(wire.deform([[0.0, 0.0, 0.0]], [first, second]), [[1 / 3, 4 / 3, 0.0]], atol=1e-15)
    np.testing.assert_allclose(wire.deform([[0.0, 0.0, 0.0]], [first, second], locality=2.0), [[0.2, 1.6, 0.0]],
                               atol=1e-15)
    np.testing.assert_allclose(wire.deform([[0.0, 0.0, 0.0]], [first, second], locality=0.0), [[0.5, 1.0, 0.0]],
                               atol=1e-15)
    # A wire that does not move a point has no say: beyond the second's radius only the first counts.
    np.testing.assert_allclose(wire.deform([[0.5, 0.0, 3.0]], [first, second]), [[0.5, 0.0, 3.0]])
    np.testing.assert_allclose(wire.deform([[1.0, 0.0, 0.0]], [first, second]), [[2.0, 0.0, 0.0]], atol=1e-15)


def test_an_untouched_wire_and_points_beyond_the_radius_do_not_move_at_all():
    rng = np.random.default_rng(7)
    points = rng.uniform(-3, 3, (5000, 3))
    untouched = wire.Wire(BENT, BENT, OPEN, radius=1.3, rotation=0.7)
    assert np.array_equal(wire.deform(points, [untouched]), points)
    assert np.array_equal(wire.displacement(points, untouched), np.zeros_like(points))
    _, _, nearest = wire.closest(points, STRAIGHT, OPEN)
    beyond = points[np.linalg.norm(points - nearest, axis=1) >= 1.0]
    assert len(beyond) > 1000
    assert np.array_equal(wire.deform(beyond, [bent(scale=3.0)]), beyond)


def test_a_corner_tie_goes_to_the_lower_segment_whose_end_is_the_corner_itself():
    k, fraction, nearest = wire.closest([[1.5, -0.5, 0.0]], BENT, OPEN)
    assert k.tolist() == [0] and fraction.tolist() == [1.0] and nearest.tolist() == [[1.0, 0.0, 0.0]]
    loop = wire.segments([4], [True])
    square = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
    k, fraction, _ = wire.closest([[-0.5, -0.5, 0.0]], square, loop)
    assert k.tolist() == [0] and fraction.tolist() == [0.0]


def test_the_vectorised_search_agrees_with_a_loop_over_segments_across_blocks():
    rng = np.random.default_rng(3)
    rest = np.cumsum(rng.normal(size=(12, 3)), axis=0)
    pairs = wire.segments([7, 5], [True, False])
    points = rng.normal(size=(9000, 3)) * 3
    k, fraction, nearest = wire.closest(points, rest, pairs)
    for index in rng.choice(len(points), 200, replace=False):
        p = points[index]
        best = None
        for segment, (a, b) in enumerate(pairs):
            d = rest[b] - rest[a]
            t = min(max(np.dot(p - rest[a], d) / np.dot(d, d), 0.0), 1.0)
            q = rest[a] + t * d
            if best is None or np.dot(p - q, p - q) < best[0] - 1e-12:
                best = (np.dot(p - q, p - q), segment, t, q)
        assert k[index] == best[1]
        assert fraction[index] == pytest.approx(best[2], abs=1e-12)
        np.testing.assert_allclose(nearest[index], best[3], atol=1e-12)


def test_weights_and_strength_scale_the_falloff_and_the_result():
    half = wire.deform([[1.5, 0.0, 0.0]], [bent()], weights=[0.5])
    f = 0.5
    np.testing.assert_allclose(half[0], [1.5 - 0.5 * f, 0.5 * f, 0.0], atol=1e-15)
    weaker = wire.deform([[1.5, 0.0, 0.0]], [bent()], strength=0.25)
    np.testing.assert_allclose(weaker[0], [1.5 - 0.125, 0.125, 0.0], atol=1e-15)


@pytest.mark.parametrize(("make", "message"), [
    (lambda: bent(radius=0.0), "radius must be > 0"),
    (lambda: bent(radius=float("nan")), "radius must be > 0"),
    (lambda: bent(scale=float("inf")), "scale must be finite"),
    (lambda: wire.Wire(STRAIGHT, BENT[:2], OPEN, radius=1.0), "driver must have the rest's 3 points"),
    (lambda: wire.Wire(STRAIGHT[:1], BENT[:1], wire.segments([1], [False]), radius=1.0),
     "segments must not be empty"),
    (lambda: wire.Wire(STRAIGHT, BENT, np.array([[0, 3]]), radius=1.0), "segments must index the 3 points"),
    (lambda: wire.Wire([[0, 0, math.nan]] * 3, BENT, OPEN, radius=1.0), "rest must be finite"),
    (lambda: wire.deform([[0.0, 0.0, 0.0]], [bent(), bent()], locality=-1.0), "locality must be in"),
    (lambda: wire.deform([[0.0, 0.0, 0.0]], [bent()], weights=[2.0]), "weights must be in [0, 1]"),
    (lambda: wire.deform([[0.0, 0.0, 0.0]], []), "wires must not be empty"),
    (lambda: wire.deform([[0.0, 0.0, 0.0]], [bent()], strength=1.5), "strength must be in"),
    (lambda: wire.segments([2, 2], [False]), "cyclic must have one entry per spline"),
])
def test_bad_arguments_are_refused_naming_them(make, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("(", r"\(")):
        make()
