"""core.rotation: quaternion signs and Euler wraps chosen the short way, each key's rotation
unchanged, checked against rotation matrices built here from first principles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core import rotation


def axis_matrix(axis: str, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    i, j = {"X": (1, 2), "Y": (2, 0), "Z": (0, 1)}[axis]
    matrix = np.eye(3)
    matrix[i, i] = matrix[j, j] = c
    matrix[i, j], matrix[j, i] = -s, s
    return matrix


def euler_matrix(angles: np.ndarray, order: str) -> np.ndarray:
    """Blender's Euler rotation: the order's first axis applied first (XYZ is Rz·Ry·Rx)."""
    matrix = np.eye(3)
    for axis in order:
        matrix = axis_matrix(axis, angles["XYZ".index(axis)]) @ matrix
    return matrix


def quaternion_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def about_z(degrees: float) -> np.ndarray:
    half = math.radians(degrees) / 2
    return np.array([math.cos(half), 0.0, 0.0, math.sin(half)])


def test_a_flipped_quaternion_and_every_key_after_it_take_the_short_way() -> None:
    keys = np.array([about_z(0), about_z(60), -about_z(120), -about_z(180), about_z(240)])
    flips = rotation.quaternion_flips(keys)
    assert flips.tolist() == [False, False, True, True, False]
    fixed = np.where(flips[:, None], -keys, keys)
    assert (np.einsum("ij,ij->i", fixed[1:], fixed[:-1]) >= 0).all()
    for before, after in zip(keys, fixed):
        np.testing.assert_allclose(quaternion_matrix(after), quaternion_matrix(before), atol=1e-15)


def test_random_signs_on_a_smooth_path_are_all_undone() -> None:
    rng = np.random.default_rng(3)
    path = np.cumsum(rng.normal(0, 0.2, (200, 4)), axis=0) + [5, 0, 0, 0]
    path /= np.linalg.norm(path, axis=1)[:, None]
    signs = rng.choice([-1.0, 1.0], 200)
    signs[0] = 1.0
    flips = rotation.quaternion_flips(path * signs[:, None])
    np.testing.assert_array_equal(flips, signs < 0)


def test_a_key_that_may_not_move_keeps_its_sign_and_still_leads_the_next() -> None:
    keys = np.array([about_z(0), -about_z(30), -about_z(60), -about_z(90)])
    assert rotation.quaternion_flips(keys).tolist() == [False, True, True, True]
    movable = np.array([True, False, True, True])
    assert rotation.quaternion_flips(keys, movable).tolist() == [False, False, False, False]


def test_350_then_10_degrees_becomes_350_then_370() -> None:
    keys = np.radians([[0.0, 0.0, 350.0], [0.0, 0.0, 10.0]])
    fixed, flipped = rotation.euler_continuity(keys, "XYZ")
    np.testing.assert_allclose(np.degrees(fixed), [[0, 0, 350], [0, 0, 370]], atol=1e-12)
    assert not flipped.any()


@pytest.mark.parametrize("order", rotation.EULER_ORDERS)
def test_a_flipped_triple_is_replaced_by_the_nearer_one_with_the_same_rotation(order: str) -> None:
    rng = np.random.default_rng(len(order) + rotation.EULER_ORDERS.index(order))
    near = np.radians(rng.uniform(-60, 60, (40, 3))) * 0.3
    path = np.cumsum(near, axis=0)
    axes = ["XYZ".index(axis) for axis in order]
    written = path.copy()
    other = rotation.flipped_euler(path[:, axes])
    flip = rng.random(40) < 0.4
    flip[0] = False
    written[np.ix_(flip, axes)] = other[flip]
    written += np.round(rng.uniform(-2, 2, (40, 3))) * 2 * math.pi  # and whole turns
    written[0] = path[0]
    fixed, flipped = rotation.euler_continuity(written, order)
    np.testing.assert_allclose(fixed, path, atol=1e-9)
    np.testing.assert_array_equal(flipped, flip)
    for before, after in zip(written, fixed):
        np.testing.assert_allclose(euler_matrix(after, order), euler_matrix(before, order), atol=1e-12)


def test_without_an_order_only_whole_turns_come_out() -> None:
    keys = np.radians([[0.0, 10.0, 0.0], [180.0, 170.0, 180.0], [-350.0, 0.0, 0.0]])
    fixed, flipped = rotation.euler_continuity(keys, None)
    np.testing.assert_allclose(np.degrees(fixed), [[0, 10, 0], [180, 170, 180], [10, 0, 0]], atol=1e-12)
    assert not flipped.any()


def test_one_channel_unwinds_by_whole_turns() -> None:
    wrapped = rotation.wrap_angles(np.radians([350.0, 10.0, 30.0, -300.0]))
    np.testing.assert_allclose(np.degrees(wrapped), [350, 370, 390, 420], atol=1e-12)
    kept = rotation.wrap_angles(np.radians([350.0, 10.0, 30.0]), movable=[True, False, True])
    np.testing.assert_allclose(np.degrees(kept), [350, 10, 30], atol=1e-12)


def test_channels_keyed_on_different_frames_are_named_with_the_frames() -> None:
    rotation.check_keyed_together(["W", "X"], [np.array([1.0, 10.0]), np.array([1.0, 10.0])], "rotation_quaternion")
    with pytest.raises(ValueError) as error:
        rotation.check_keyed_together(["W", "X", "Y"], [np.array([1.0, 10.0, 20.0])] * 2 + [np.array([1.0, 12.0, 20.0])],
                                      'pose.bones["arm"].rotation_quaternion in "Walk"')
    assert str(error.value) == ('pose.bones["arm"].rotation_quaternion in "Walk": channels W and Y are keyed on different '
                                "frames (3 and 3 keys; frames only one has: 10, 12)")


@pytest.mark.parametrize("call, message", [
    (lambda: rotation.quaternion_flips(np.zeros((3, 3))), r"^quaternions: expected an \(n, 4\) array"),
    (lambda: rotation.quaternion_flips([[1, 0, 0, math.nan]]), "^quaternions: must be finite"),
    (lambda: rotation.quaternion_flips(np.ones((3, 4)), movable=[True]), "^movable: expected 3 flags"),
    (lambda: rotation.euler_continuity(np.zeros((2, 3)), "XXY"), "^order: 'XXY' is not one of XYZ"),
    (lambda: rotation.euler_continuity(np.zeros((2, 4)), "XYZ"), r"^angles: expected an \(n, 3\) array"),
    (lambda: rotation.wrap_angles([0.0, math.inf]), "^angles: must be finite"),
])
def test_bad_input_is_refused_by_name(call, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        call()


def test_one_key_or_none_changes_nothing() -> None:
    assert rotation.quaternion_flips(np.zeros((0, 4))).tolist() == []
    assert rotation.quaternion_flips([about_z(90)]).tolist() == [False]
    fixed, flipped = rotation.euler_continuity(np.radians([[400.0, 0.0, 0.0]]), "XYZ")
    np.testing.assert_allclose(np.degrees(fixed), [[400, 0, 0]])
