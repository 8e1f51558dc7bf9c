"""Specification of core.ffd beyond the box and of boxes given by corner, size and rotation:
UNTOUCHED and FALLOFF, the linear continuation of the weights, the fade, box_lattice and box_of.

The continuity checks are numerical, along lines that cross a face or the falloff distance: the
value and the one-sided difference quotients on both sides must agree to the quotients' own
truncation error.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from core import ffd

BASES = ffd.BASES
ROTATION = ffd.euler_matrix((0.4, -0.3, 1.1))
#: A rotated rectangular box (its falloff distance is a true distance) and a sheared one.
BOXES = {
    "rotated": ffd.box_lattice((-1.0, 0.5, 2.0), (2.0, 1.0, 3.0), (0.4, -0.3, 1.1), (3, 2, 4)),
    "sheared": ffd.Lattice((0.25, -0.5, 1.0), [[2.0, 0.0, 0.0], [1.5, 1.0, 0.0], [0.3, -0.7, 1.2]],
                           (4, 3, 3)),
}


def with_basis(box: ffd.Lattice, basis_name: str) -> ffd.Lattice:
    return ffd.Lattice(box.origin, box.axes, box.degrees, basis_name)


def random_cage(box: ffd.Lattice, seed: int) -> np.ndarray:
    rest = box.rest_points()
    return rest + 0.3 * np.random.default_rng(seed).standard_normal(rest.shape)


def world(box: ffd.Lattice, stu) -> np.ndarray:
    return box.origin + np.asarray(stu, dtype=float) @ box.axes


STU = np.random.default_rng(3).uniform(-0.8, 1.8, (400, 3))
INSIDE = np.all((STU >= 0) & (STU <= 1), axis=1)


@pytest.mark.parametrize("basis_name", BASES)
@pytest.mark.parametrize("frame", BOXES)
def test_untouched_leaves_every_outside_point_bit_identical_and_clamps_inside(frame, basis_name):
    box = with_basis(BOXES[frame], basis_name)
    cage, points = random_cage(box, 1), world(box, STU)
    moved = ffd.deform(box, cage, points, "UNTOUCHED")
    np.testing.assert_array_equal(moved[~INSIDE], points[~INSIDE])
    np.testing.assert_array_equal(moved[INSIDE], ffd.deform(box, cage, points[INSIDE], "CLAMP"))
    assert np.all(np.linalg.norm(moved[INSIDE] - points[INSIDE], axis=1) > 0)


@pytest.mark.parametrize("basis_name", BASES)
@pytest.mark.parametrize("frame", BOXES)
def test_falloff_is_clamp_inside_and_the_identity_beyond_the_distance(frame, basis_name):
    box = with_basis(BOXES[frame], basis_name)
    cage, points = random_cage(box, 2), world(box, STU)
    moved = ffd.deform(box, cage, points, "FALLOFF", falloff=0.5)
    np.testing.assert_array_equal(moved[INSIDE], ffd.deform(box, cage, points[INSIDE], "CLAMP"))
    local = ffd.local_coordinates(box, points)
    gap = np.linalg.norm((local - np.clip(local, 0, 1)) @ box.axes, axis=1)
    far = gap >= 0.5
    assert far.sum() > 50 and (~far & ~INSIDE).sum() > 50
    np.testing.assert_array_equal(moved[far], points[far])
    assert np.all(np.linalg.norm(moved[~far & ~INSIDE] - points[~far & ~INSIDE], axis=1) > 0)


def test_falloff_fades_an_affine_deformation_by_the_distance_to_a_rectangular_box():
    # The continued weights keep linear precision beyond the box, so an affine move of the cage
    # is the affine map there too, scaled by the fade of the true distance to the box.
    box = BOXES["rotated"]
    matrix = np.array([[1.1, 0.2, 0.0], [-0.1, 0.9, 0.3], [0.05, 0.0, 1.2]])
    offset = np.array([0.3, -0.2, 0.1])
    cage = box.rest_points() @ matrix.T + offset
    points = world(box, STU)
    local = box_frame_coordinates(box, points)
    size = np.linalg.norm(box.axes, axis=1)
    distance = np.linalg.norm(np.maximum(np.maximum(-local, local - size), 0.0), axis=1)
    x = np.clip(distance / 0.7, 0, 1)
    expected = points + ((1 - x) ** 2 * (1 + 2 * x))[:, None] * (points @ (matrix - np.eye(3)).T + offset)
    moved = ffd.deform(box, cage, points, "FALLOFF", falloff=0.7)
    np.testing.assert_allclose(moved, expected, rtol=0, atol=1e-12)


def box_frame_coordinates(box: ffd.Lattice, points: np.ndarray) -> np.ndarray:
    """Coordinates along the box's unit axes from its corner, in length units."""
    directions = box.axes / np.linalg.norm(box.axes, axis=1)[:, None]
    return (points - box.origin) @ directions.T


def one_sided_slopes(function, point: np.ndarray, direction: np.ndarray, h: float):
    """(value, slope from below, slope from above) of function along the line point + x·direction
    at x = 0, by second-order one-sided differences."""
    samples = function(point + np.outer([-2 * h, -h, 0.0, h, 2 * h], direction))
    below = (3 * samples[2] - 4 * samples[1] + samples[0]) / (2 * h)
    above = (-3 * samples[2] + 4 * samples[3] - samples[4]) / (2 * h)
    return samples[2], below, above


#: Crossing points in (s, t, u) with the axis they cross, off the linear basis' inner knots (its
#: kinks there are not the faces').
FACE_CROSSINGS = [((1.0, 0.4, 0.6), 0), ((0.3, 0.0, 0.7), 1), ((0.8, 0.2, 1.0), 2),
                  ((0.0, 0.9, 0.35), 0), ((0.55, 1.0, 0.1), 1), ((0.15, 0.65, 0.0), 2)]


@pytest.mark.parametrize("basis_name", BASES)
@pytest.mark.parametrize("frame", BOXES)
def test_falloff_is_c1_across_every_face(frame, basis_name):
    box = with_basis(BOXES[frame], basis_name)
    cage = random_cage(box, 4)

    def deformed(points):
        return ffd.deform(box, cage, points, "FALLOFF", falloff=0.6)

    h = 1e-5
    for stu, axis in FACE_CROSSINGS:
        point = world(box, [stu])[0]
        normal = np.cross(*np.delete(box.axes, axis, axis=0))
        # Along the face normal and along a slanted line, both crossing the face.
        for direction in (normal, normal + box.axes[(axis + 1) % 3]):
            direction = direction / np.linalg.norm(direction)
            _, below, above = one_sided_slopes(deformed, point, direction, h)
            # A jump would show as a slope of order jump / h on one side.
            np.testing.assert_allclose(below, above, rtol=0, atol=1e-6, err_msg=f"{stu} {axis}")
            # The derivative is not trivially zero: the cage's move changes across the face.
            assert np.linalg.norm(below - direction) > 1e-3


@pytest.mark.parametrize("basis_name", BASES)
def test_falloff_is_c1_at_the_falloff_distance(basis_name):
    box = with_basis(BOXES["rotated"], basis_name)
    cage = random_cage(box, 5)
    falloff = 0.6

    def deformed(points):
        return ffd.deform(box, cage, points, "FALLOFF", falloff=falloff)

    for stu, axis in FACE_CROSSINGS:
        normal = np.cross(*np.delete(box.axes, axis, axis=0))
        normal = normal / np.linalg.norm(normal)
        on_face = world(box, [stu])[0]
        outward = normal if np.dot(normal, on_face - world(box, [[0.5, 0.5, 0.5]])[0]) > 0 else -normal
        point = on_face + falloff * outward
        value, below, above = one_sided_slopes(deformed, point, outward, 1e-5)
        np.testing.assert_allclose(value, point, rtol=0, atol=1e-12)
        np.testing.assert_allclose(below, outward, rtol=0, atol=1e-6)
        np.testing.assert_allclose(above, outward, rtol=0, atol=1e-9)
        # Halfway there, the point still moves.
        halfway = on_face + falloff / 2 * outward
        assert np.linalg.norm(deformed(halfway[None])[0] - halfway) > 1e-3


def test_fade_is_one_at_the_box_zero_at_the_distance_with_flat_ends():
    x = np.array([-1.0, 0.0, 0.25, 0.5, 1.0, 2.0])
    np.testing.assert_allclose(ffd.fade(x), [1.0, 1.0, 0.84375, 0.5, 0.0, 0.0], rtol=0, atol=1e-15)
    h = 1e-6
    assert abs(ffd.fade(h) - 1) < 1e-11 and abs(ffd.fade(1 - h)) < 1e-11


# --- boxes by corner, size and rotation -----------------------------------------------------


def test_euler_matrix_is_blenders_xyz_order():
    x, y, z = 0.3, -0.8, 1.9

    def about(axis, angle):
        c, s = math.cos(angle), math.sin(angle)
        matrix = np.eye(3)
        i, j = (axis + 1) % 3, (axis + 2) % 3
        matrix[i, i], matrix[i, j], matrix[j, i], matrix[j, j] = c, -s, s, c
        return matrix

    expected = about(2, z) @ about(1, y) @ about(0, x)
    np.testing.assert_allclose(ffd.euler_matrix((x, y, z)), expected, rtol=0, atol=1e-15)


def test_box_lattice_turns_the_box_about_its_corner():
    box = ffd.box_lattice((1.0, 2.0, 3.0), (2.0, 0.5, 4.0), (0.0, 0.0, math.pi / 2), (1, 1, 1))
    np.testing.assert_array_equal(box.origin, [1.0, 2.0, 3.0])
    np.testing.assert_allclose(box.axes, [[0.0, 2.0, 0.0], [-0.5, 0.0, 0.0], [0.0, 0.0, 4.0]],
                               rtol=0, atol=1e-15)


@pytest.mark.parametrize("rotation", [(0.4, -0.3, 1.1), (0.0, 0.0, 0.0), (-2.5, 1.2, 3.0),
                                      (0.7, math.pi / 2, 0.0)])
def test_box_of_gives_back_the_box(rotation):
    box = ffd.box_lattice((0.5, -1.0, 2.0), (1.5, 2.0, 0.25), rotation, (2, 2, 2))
    origin, size, angles = ffd.box_of(box)
    again = ffd.box_lattice(origin, size, angles, (2, 2, 2))
    np.testing.assert_allclose(again.axes, box.axes, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(origin, box.origin)
    np.testing.assert_allclose(size, [1.5, 2.0, 0.25], rtol=0, atol=1e-14)


def test_box_of_a_sheared_or_mirrored_frame_is_none():
    assert ffd.box_of(BOXES["sheared"]) is None
    mirrored = ffd.Lattice((0, 0, 0), np.diag([1.0, 1.0, -1.0]), (1, 1, 1))
    assert ffd.box_of(mirrored) is None


BAD_BOXES = {
    "zero size": (((0, 0, 0), (1, 0, 1), (0, 0, 0)), r"^box_size must be > 0 on every axis"),
    "negative size": (((0, 0, 0), (1, -2, 1), (0, 0, 0)), r"^box_size must be > 0"),
    "NaN size": (((0, 0, 0), (1, math.nan, 1), (0, 0, 0)), r"^box_size must be finite"),
    "NaN origin": (((0, math.nan, 0), (1, 1, 1), (0, 0, 0)), r"^box_origin must be finite"),
    "inf rotation": (((0, 0, 0), (1, 1, 1), (0, math.inf, 0)), r"^box_rotation must be finite"),
    "two angles": (((0, 0, 0), (1, 1, 1), (0, 0)), r"^box_rotation must have shape \(3,\)"),
}


@pytest.mark.parametrize("arguments, message", BAD_BOXES.values(), ids=list(BAD_BOXES))
def test_a_bad_box_is_refused_naming_the_argument(arguments, message):
    with pytest.raises(ValueError, match=message):
        ffd.box_lattice(*arguments, (1, 1, 1))


def test_a_negative_or_missing_falloff_is_refused_naming_falloff():
    box = BOXES["rotated"]
    with pytest.raises(ValueError, match=r"^falloff must be >= 0"):
        ffd.deform(box, box.rest_points(), STU, "FALLOFF", falloff=-0.1)
    with pytest.raises(ValueError, match=r"^falloff must be > 0 for FALLOFF"):
        ffd.deform(box, box.rest_points(), STU, "FALLOFF")
    with pytest.raises(ValueError, match=r"^falloff must be a finite"):
        ffd.deform(box, box.rest_points(), STU, "FALLOFF", falloff=math.nan)
