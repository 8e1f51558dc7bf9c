"""core.trail: rotation matrices of every mode, chains of links, the location Jacobian and the
sampling of channels, against hand-worked values and each other."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core import trail
from core.interpolation import Keys


def turn(axis: str, angle: float) -> np.ndarray:
    cos, sin = math.cos(angle), math.sin(angle)
    return {"X": np.array([[1, 0, 0], [0, cos, -sin], [0, sin, cos]]),
            "Y": np.array([[cos, 0, sin], [0, 1, 0], [-sin, 0, cos]]),
            "Z": np.array([[cos, -sin, 0], [sin, cos, 0], [0, 0, 1]])}[axis]


@pytest.mark.parametrize("order", trail.EULER_ORDERS)
def test_euler_order_turns_its_first_axis_first(order):
    angles = {"X": 0.3, "Y": -1.1, "Z": 2.0}
    want = np.eye(3)
    for axis in order:
        want = turn(axis, angles[axis]) @ want
    got = trail.euler_matrices([angles["X"], angles["Y"], angles["Z"]], order)
    assert np.allclose(got, want, atol=1e-15)


def test_quarter_turn_about_z_takes_x_to_y():
    for matrix in (trail.euler_matrices([0, 0, math.pi / 2], "XYZ"),
                   trail.quaternion_matrices([math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)]),
                   trail.axis_angle_matrices([math.pi / 2, 0, 0, 3.0])):
        assert np.allclose(matrix @ [1, 0, 0], [0, 1, 0], atol=1e-15)


def test_quaternion_is_normalised_and_axis_angle_agrees():
    rng = np.random.default_rng(4)
    axes, angles = rng.normal(size=(50, 3)), rng.uniform(-4, 4, 50)
    unit = axes / np.linalg.norm(axes, axis=1, keepdims=True)
    quaternions = np.column_stack([np.cos(angles / 2), unit * np.sin(angles / 2)[:, None]]) * 3.7
    from_quaternion = trail.quaternion_matrices(quaternions)
    from_axis = trail.axis_angle_matrices(np.column_stack([angles, axes]))
    assert np.allclose(from_quaternion, from_axis, atol=1e-13)
    assert np.allclose(from_quaternion @ np.swapaxes(from_quaternion, 1, 2), np.eye(3), atol=1e-13)


def test_zero_quaternion_and_zero_axis_are_the_identity():
    assert np.array_equal(trail.quaternion_matrices([0, 0, 0, 0]), np.eye(3))
    assert np.array_equal(trail.axis_angle_matrices([1.5, 0, 0, 0]), np.eye(3))


def frames_of(value, count: int) -> np.ndarray:
    return np.repeat(np.asarray(value, dtype=float)[None], count, axis=0)


def test_chain_composes_before_then_translation_rotation_scale():
    parent = trail.Link(before=np.eye(4), location=frames_of([1, 0, 0], 1), rotation=frames_of([0, 0, math.pi / 2], 1),
                        mode="XYZ", scale=frames_of([2, 2, 2], 1))
    offset = np.eye(4)
    offset[:3, 3] = [0, 0, 1]
    child = trail.Link(before=offset, location=frames_of([1, 0, 0], 1), rotation=frames_of([1, 0, 0, 0], 1),
                       mode="QUATERNION", scale=frames_of([1, 1, 1], 1), delta_location=frames_of([0, 1, 0], 1))
    # In the parent: (1, 1, 1); scaled by 2: (2, 2, 2); turned 90° about z: (-2, 2, 2); moved by (1, 0, 0).
    assert np.allclose(trail.positions([parent, child]), [[-1, 2, 2]], atol=1e-15)


def test_connected_tip_ignores_its_location():
    tip = trail.Link(before=np.eye(4), location=frames_of([5, 5, 5], 2), rotation=frames_of([0, 0, 0], 2),
                     mode="XYZ", scale=frames_of([1, 1, 1], 2), use_location=False)
    assert np.array_equal(trail.positions([tip]), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="^chain: the tip ignores its location"):
        trail.location_jacobian([tip], 0)


def random_chain(rng: np.random.Generator, frames: int) -> list[trail.Link]:
    chain = []
    for mode in ("ZYX", "QUATERNION", "AXIS_ANGLE"):
        before = np.eye(4)
        before[:3, :3] = trail.euler_matrices(rng.uniform(-2, 2, 3), "XYZ")
        before[:3, 3] = rng.normal(size=3)
        chain.append(trail.Link(before=before, location=rng.normal(size=(frames, 3)),
                                rotation=rng.normal(size=(frames, trail.rotation_width(mode))), mode=mode,
                                scale=rng.uniform(0.5, 2, (frames, 3))))
    return chain


def test_location_jacobian_is_the_derivative():
    rng = np.random.default_rng(9)
    chain = random_chain(rng, 4)
    jacobian = trail.location_jacobian(chain, 2)
    base = trail.positions(chain)[2]
    for axis in range(3):
        chain[-1].location[2, axis] += 1.0
        assert np.allclose(trail.positions(chain)[2] - base, jacobian[:, axis], atol=1e-12)
        chain[-1].location[2, axis] -= 1.0


def test_refusals_name_the_argument():
    chain = random_chain(np.random.default_rng(1), 3)
    chain[1].scale = chain[1].scale[:2]
    with pytest.raises(ValueError, match=r"^chain\[1\]\.scale must have shape \(3, 3\)"):
        trail.chain_matrices(chain)
    chain = random_chain(np.random.default_rng(1), 3)
    chain[0].location[1, 2] = np.nan
    with pytest.raises(ValueError, match=r"^chain\[0\]\.location must be finite"):
        trail.positions(chain)
    chain[0].mode = "XXY"
    with pytest.raises(ValueError, match="^chain\\[0\\]\\.mode must be one of"):
        trail.positions(chain)
    with pytest.raises(ValueError, match="^chain must have at least one link"):
        trail.positions([])
    with pytest.raises(ValueError, match=r"^frame must be a frame index in \[0, 3\)"):
        trail.location_jacobian(random_chain(np.random.default_rng(1), 3), 3)
    with pytest.raises(ValueError, match="^order must be one of"):
        trail.euler_matrices([0, 0, 0], "QUATERNION")


def test_sample_channels_one_key_and_many():
    ramp = Keys.from_points([0.0, 10.0], [0.0, 10.0], interpolation=1)
    lone = ramp.copy()
    lone.co = lone.co + [5.0, 2.5]
    keys = Keys(**{name: np.concatenate([getattr(lone, name)[:1], getattr(ramp, name)]) for name in
                   ("co", "handle_left", "handle_right", "interpolation", "easing", "handle_left_type",
                    "handle_right_type", "select")})
    sampled = trail.sample_channels(keys, [0, 1, 3], [-5.0, 2.5, 7.0, 20.0])
    assert np.array_equal(sampled, [[2.5, 2.5, 2.5, 2.5], [0.0, 2.5, 7.0, 10.0]])
    with pytest.raises(ValueError, match="^offsets must start at 0"):
        trail.sample_channels(keys, [0, 0, 3], [1.0])
    with pytest.raises(ValueError, match="^frames must be finite"):
        trail.sample_channels(keys, [0, 1, 3], [np.inf])


def test_clamped_range():
    assert trail.clamped_range(20, 5, 7) == (15, 27, "")
    first, last, note = trail.clamped_range(20, 0, 0)
    assert (first, last) == (20, 21) and "empty" in note
    first, last, note = trail.clamped_range(1001, 100000, 100000)
    assert last - first + 1 == trail.MAX_FRAMES and first < 1001 < last and "200001 frames asked for" in note
    first, last, note = trail.clamped_range(0, 0, 100000, limit=100)
    assert (first, last) == (0, 99) and note
    with pytest.raises(ValueError, match="^before and after must be >= 0"):
        trail.clamped_range(1, -1, 3)
    with pytest.raises(ValueError, match="^current must be a whole number"):
        trail.clamped_range(1.5, 1, 3)


def test_positions_carry_the_origin_as_the_matrices_do():
    rng = np.random.default_rng(12)
    chain = random_chain(rng, 20)
    chain[1].delta_rotation = rng.normal(size=(20, 4))
    chain[1].delta_scale = rng.uniform(0.5, 2, (20, 3))
    chain[0].delta_location = rng.normal(size=(20, 3))
    chain.append(trail.Link(before=np.eye(4), location=rng.normal(size=(20, 3)), rotation=rng.normal(size=(20, 3)),
                            mode="YZX", scale=rng.uniform(0.5, 2, (20, 3)), use_location=False))
    start = np.eye(4)
    start[:3, :3] = trail.euler_matrices([0.3, 0.2, 0.1], "XYZ") * 2.0
    start[:3, 3] = [1, 2, 3]
    assert np.allclose(trail.positions(chain, start), trail.chain_matrices(chain, start)[:, :3, 3], atol=1e-12)
    assert np.allclose(trail.positions(chain[:1]), trail.chain_matrices(chain[:1])[:, :3, 3], atol=1e-12)


def test_evaluate_alike_is_evaluate_curve_by_curve():
    from core.interpolation import evaluate, evaluate_alike

    rng = np.random.default_rng(21)
    frames = np.cumsum(rng.uniform(0.5, 4.0, 12))
    curves = []
    timing = Keys.from_points(frames, rng.normal(size=12))
    timing.interpolation = rng.choice([0, 1, 2, 12], 12)
    timing.easing = rng.choice([0, 1, 2, 3], 12)
    timing.handle_right[:, 0] += rng.uniform(-0.2, 1.5, 12)  # some overlap: corrected as Blender does
    for _ in range(5):
        curve = timing.copy()
        offset = rng.normal(size=12)
        for name in ("co", "handle_left", "handle_right"):
            getattr(curve, name)[:, 1] = getattr(curve, name)[:, 1] * rng.uniform(0.5, 2) + offset
        curves.append(curve)
    laid = Keys(**{name: np.concatenate([getattr(curve, name) for curve in curves]) for name in
                   ("co", "handle_left", "handle_right", "interpolation", "easing", "handle_left_type",
                    "handle_right_type", "select")})
    samples = np.concatenate([np.linspace(frames[0] - 3, frames[-1] + 3, 400), frames, frames + 5e-5])
    together = evaluate_alike(laid, 5, samples)
    for row, curve in zip(together, curves):
        assert np.allclose(row, evaluate(curve, samples), rtol=0, atol=1e-13)
    laid.co[13, 0] += 0.01
    with pytest.raises(ValueError, match="^keys: the curves differ in their co frames"):
        evaluate_alike(laid, 5, samples)
    with pytest.raises(ValueError, match="^count must divide the 60 keys"):
        evaluate_alike(laid, 7, samples)


@pytest.mark.parametrize("kinds", ["alike", "mixed"])
def test_sample_channels_is_evaluate_curve_by_curve(kinds):
    from core.interpolation import evaluate

    rng = np.random.default_rng(8)
    curves = []
    for index in range(7):
        count = 6 if kinds == "alike" or index % 3 else 9
        frames = np.arange(count) * (4.0 if kinds == "alike" or index % 2 else 3.0)
        curve = Keys.from_points(frames, rng.normal(size=count))
        curve.interpolation[:] = 2 if kinds == "alike" or index != 4 else 1
        curves.append(curve)
    if kinds == "mixed":
        curves.append(curves[0].copy())
        curves[-1].co = curves[-1].co[:1]
        for name in ("handle_left", "handle_right", "interpolation", "easing", "handle_left_type",
                     "handle_right_type", "select"):
            setattr(curves[-1], name, getattr(curves[-1], name)[:1])
    laid = Keys(**{name: np.concatenate([getattr(curve, name) for curve in curves]) for name in
                   ("co", "handle_left", "handle_right", "interpolation", "easing", "handle_left_type",
                    "handle_right_type", "select")})
    offsets = np.concatenate([[0], np.cumsum([len(curve.co) for curve in curves])])
    samples = np.linspace(-3.0, 40.0, 300)
    sampled = trail.sample_channels(laid, offsets, samples)
    for row, curve in zip(sampled, curves):
        want = np.full(len(samples), curve.co[0, 1]) if len(curve.co) == 1 else evaluate(curve, samples)
        assert np.allclose(row, want, rtol=0, atol=1e-13)
