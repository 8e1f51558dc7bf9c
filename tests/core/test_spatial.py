"""core.spatial: the 3D Catmull-Rom path of a location group, as three Bézier channels, against
the Barry-Goldman pyramid evaluated directly here (not the core's Hermite form)."""

from __future__ import annotations

import numpy as np
import pytest
from barry_goldman import knots, pyramid

from core import spatial

ALPHAS = {"UNIFORM": 0.0, "CENTRIPETAL": 0.5, "CHORDAL": 1.0}


def bezier(channels, key: int, u: np.ndarray) -> np.ndarray:
    """The channels' segment from ``key`` at the Bézier parameter ``u`` (positions)."""
    u = u[:, None]
    columns = []
    for keys in channels:
        p0, p1 = keys.co[key, 1], keys.handle_right[key, 1]
        p2, p3 = keys.handle_left[key + 1, 1], keys.co[key + 1, 1]
        columns.append((1 - u) ** 3 * p0 + 3 * (1 - u) ** 2 * u * p1 + 3 * (1 - u) * u ** 2 * p2 + u ** 3 * p3)
    return np.hstack(columns)


def uneven_path(seed: int = 5, count: int = 8) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    steps = rng.normal(size=(count, 3)) * rng.uniform(0.1, 3.0, (count, 1))
    return 1001.0 + np.cumsum(rng.uniform(2.0, 14.0, count)), np.cumsum(steps, axis=0)


@pytest.mark.parametrize("timing", spatial.TIMINGS)
@pytest.mark.parametrize("path", spatial.PATHS)
def test_every_interior_segment_is_the_barry_goldman_curve(path: str, timing: str) -> None:
    frames, points = uneven_path()
    channels, moved = spatial.plan_path(frames, points, path, timing)
    new_frames = channels[0].co[:, 0]
    t = knots(points, ALPHAS[path])
    for key in range(1, len(frames) - 2):
        # Every handle a third of its segment away in frames: Blender's frame is linear in u.
        for keys in channels:
            span = new_frames[key + 1] - new_frames[key]
            assert keys.handle_right[key, 0] == pytest.approx(new_frames[key] + span / 3, abs=1e-9)
            assert keys.handle_left[key + 1, 0] == pytest.approx(new_frames[key + 1] - span / 3, abs=1e-9)
        u = np.linspace(0.0, 1.0, 1000)
        expected = pyramid(points[key - 1:key + 3], t[key - 1:key + 3], t[key] + u * (t[key + 1] - t[key]))
        size = np.ptp(points, axis=0).max()
        np.testing.assert_allclose(bezier(channels, key, u), expected, rtol=0, atol=1e-12 * size)
    assert (moved == 0) == (timing == "KEEP_FRAMES")


def sides(channels, key: int) -> tuple[np.ndarray, np.ndarray]:
    """The velocity in frames on the left and right of ``key``, as its handles give it."""
    left = np.array([(keys.co[key, 1] - keys.handle_left[key, 1]) / (keys.co[key, 0] - keys.handle_left[key, 0])
                     for keys in channels])
    right = np.array([(keys.handle_right[key, 1] - keys.co[key, 1]) / (keys.handle_right[key, 0] - keys.co[key, 0])
                      for keys in channels])
    return left, right


@pytest.mark.parametrize("path", spatial.PATHS)
def test_keeping_the_frames_is_g1_and_roving_is_c1_with_the_ends_in_place(path: str) -> None:
    frames, points = uneven_path(seed=11)
    kept, moved = spatial.plan_path(frames, points, path, "KEEP_FRAMES")
    assert moved == 0 and np.array_equal(kept[0].co[:, 0], frames)
    roved, moved = spatial.plan_path(frames, points, path, "ROVE")
    assert roved[0].co[0, 0] == frames[0] and roved[0].co[-1, 0] == frames[-1]
    for key in range(1, len(frames) - 1):
        left, right = sides(kept, key)
        assert np.linalg.norm(np.cross(left, right)) <= 1e-9 * np.linalg.norm(left) * np.linalg.norm(right)
        assert np.dot(left, right) > 0
        left, right = sides(roved, key)
        np.testing.assert_allclose(left, right, rtol=1e-9)
    if path != "UNIFORM":
        assert moved > 0.5


def loops(polyline: np.ndarray) -> bool:
    """Whether a polyline in the XY plane crosses itself."""
    a, b = polyline[:-1, :2], polyline[1:, :2]

    def side(p, q, r):
        return np.sign((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))

    for i in range(len(a) - 2):
        c, d = a[i + 2:], b[i + 2:]
        if ((side(a[i], b[i], c) != side(a[i], b[i], d)) & (side(c, d, a[i]) != side(c, d, b[i]))).any():
            return True
    return False


def test_the_uniform_path_loops_where_the_centripetal_one_does_not() -> None:
    points = np.array([[0.024, 0.901, 0.0], [-0.712, 0.897, 0.0], [-0.707, 0.85, 0.0], [0.655, -0.182, 0.0]])
    frames = np.array([1.0, 11.0, 21.0, 31.0])
    u = np.linspace(0.0, 1.0, 400)
    uniform = bezier(spatial.plan_path(frames, points, "UNIFORM", "KEEP_FRAMES")[0], 1, u)
    centripetal = bezier(spatial.plan_path(frames, points, "CENTRIPETAL", "KEEP_FRAMES")[0], 1, u)
    assert loops(uniform)
    assert not loops(centripetal)
    # And its speed never reaches 0 within the segment (no cusp).
    speed = np.linalg.norm(np.diff(centripetal, axis=0), axis=1)
    assert speed.min() > 0.05 * speed.max()


def test_two_keys_make_a_straight_path() -> None:
    channels, _ = spatial.plan_path(np.array([1.0, 25.0]), np.array([[0.0, 0.0, 0.0], [3.0, 4.0, 0.0]]), "CENTRIPETAL",
                                    "KEEP_FRAMES")
    positions = bezier(channels, 0, np.linspace(0, 1, 50))
    np.testing.assert_allclose(np.cross(positions, [3.0, 4.0, 0.0])[:, 2], 0.0, atol=1e-12)


def test_coincident_keys_are_refused_on_a_measured_path_and_fine_on_the_uniform_one() -> None:
    frames = np.array([1.0, 5.0, 9.0, 13.0])
    points = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 1.0, 0.0]])
    for path in ("CENTRIPETAL", "CHORDAL"):
        with pytest.raises(ValueError, match="^points: keys 1 and 2 are at the same position"):
            spatial.plan_path(frames, points, path, "KEEP_FRAMES")
    channels, _ = spatial.plan_path(frames, points, "UNIFORM", "KEEP_FRAMES")
    assert all(np.isfinite(keys.handle_left).all() and np.isfinite(keys.handle_right).all() for keys in channels)


@pytest.mark.parametrize("arguments, message", [
    (dict(frames=[1.0], points=[[0, 0, 0]]), "^frames: the path needs at least 2 keys"),
    (dict(frames=[1.0, 1.0], points=[[0, 0, 0], [1, 0, 0]]), "^frames: must increase"),
    (dict(frames=[1.0, 2.0], points=[[0, 0, 0], [np.nan, 0, 0]]), "^points: frames and positions must be finite"),
    (dict(frames=[1.0, 2.0], points=[[0, 0], [1, 0]]), r"^points: expected \(n, 3\) positions"),
    (dict(frames=[1.0, 2.0], points=[[0, 0, 0], [1, 0, 0]], path="SPIRAL"), "^path: 'SPIRAL' is not one of"),
    (dict(frames=[1.0, 2.0], points=[[0, 0, 0], [1, 0, 0]], timing="SLIDE"), "^timing: 'SLIDE' is not one of"),
    (dict(frames=[1.0, 2.0], points=[[0, 0, 0], [1, 0, 0]], end="CLAMP"), "^end: 'CLAMP' is not one of"),
])
def test_bad_input_is_refused_by_name(arguments: dict, message: str) -> None:
    options = dict(path="CENTRIPETAL", timing="KEEP_FRAMES") | arguments
    with pytest.raises(ValueError, match=message):
        spatial.plan_path(np.array(options.pop("frames")), np.array(options.pop("points"), dtype=float), **options)


def test_paths_laid_end_to_end_are_each_planned_as_alone() -> None:
    paths = [uneven_path(seed, count) for seed, count in ((1, 5), (2, 2), (3, 9))]
    frames = np.concatenate([f for f, _ in paths])
    points = np.concatenate([p for _, p in paths])
    offsets = np.cumsum([0] + [len(f) for f, _ in paths])
    for timing in spatial.TIMINGS:
        laid = spatial.plan_paths(frames, points, offsets, "CENTRIPETAL", timing, "REFLECT", 0.2)
        for number, (f, p) in enumerate(paths):
            alone, _ = spatial.plan_path(f, p, "CENTRIPETAL", timing, "REFLECT", 0.2)
            rows = slice(offsets[number], offsets[number + 1])
            for axis, keys in enumerate(alone):  # the knots of a later path start from another sum
                np.testing.assert_allclose(laid.frames[rows], keys.co[:, 0], rtol=1e-13)
                for side, frames_of, values_of in (("handle_left", laid.left_frames, laid.left_values),
                                                   ("handle_right", laid.right_frames, laid.right_values)):
                    handles = np.column_stack([frames_of[rows], values_of[rows, axis]])
                    np.testing.assert_allclose(handles, getattr(keys, side), rtol=1e-12, atol=1e-12)


def test_a_bad_path_among_several_is_named_by_its_number() -> None:
    (f1, p1), (f2, p2) = uneven_path(1, 4), uneven_path(2, 4)
    p2[2] = p2[1]
    with pytest.raises(ValueError, match=r"^points: keys 1 and 2 are at the same position.*\(path 1\)$"):
        spatial.plan_paths(np.concatenate([f1, f2]), np.concatenate([p1, p2]), np.array([0, 4, 8]), "CHORDAL",
                           "KEEP_FRAMES")
