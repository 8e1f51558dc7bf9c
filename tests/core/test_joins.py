"""The continuity read-out, judged in time on the keys the interpolators write."""

from __future__ import annotations

import numpy as np
import pytest

from core import interpolation, joins

FRAMES = np.array([1.0, 4.0, 5.5, 11.0, 12.0, 20.0])
VALUES = np.array([0.0, 3.0, 2.5, -1.0, 0.5, 2.0])


def classes(mode: str, **options) -> list[str]:
    keys = interpolation.plan(mode, interpolation.Keys.from_points(FRAMES, VALUES), interpolation.Options(**options)).keys
    found = joins.join_continuity(keys.co, keys.handle_left, keys.handle_right, keys.interpolation)
    return [str(result) for result in found]


@pytest.mark.parametrize(
    "mode, options, expected",
    [
        # Uneven spacing on purpose: in raw Bézier parameters these joins would be only G2 or G1.
        ("NATURAL", {}, "C2 G2"),
        ("CATMULL_ROM", {}, "C1 G1"),
        ("LINEAR", {}, "C0 G0"),
        ("STEPPED", {}, "disjoint"),
        ("TANGENT", {"tangent_type": "CUSTOM", "tangent_in": 1.0, "tangent_out": -1.0, "broken": True}, "C0 G0"),
    ],
)
def test_every_join_of_a_mode_has_its_class(mode, options, expected) -> None:
    assert classes(mode, **options) == [expected] * (len(FRAMES) - 2)


def test_catmull_rom_is_not_c2_but_natural_is() -> None:
    # Math to illustrate: Catmull-Rom matches slopes at joins but not second derivatives.
    keys = interpolation.plan("CATMULL_ROM", interpolation.Keys.from_points(FRAMES, VALUES)).keys
    found = joins.join_continuity(keys.co, keys.handle_left, keys.handle_right, keys.interpolation)
    assert all(result.c1 and not result.c2 for result in found)


def test_non_polynomial_segments_and_zero_length_handles_have_no_class() -> None:
    keys = interpolation.Keys.from_points(FRAMES, VALUES)
    keys.interpolation[1] = interpolation.INTERPOLATION_SINE
    keys.handle_left[3] = keys.co[3]
    found = joins.join_continuity(keys.co, keys.handle_left, keys.handle_right, keys.interpolation)
    assert found[0] is None and found[1] is None and found[2] is None
    assert str(found[3]) == "C0 G0"


def mixed_keys(seed: int, count: int = 60) -> interpolation.Keys:
    """Keys of every kind of join: each mode's curve on a stretch, broken and zero-length handles,
    Sine segments, straight and constant ones."""
    rng = np.random.default_rng(seed)
    frames = 1.0 + np.cumsum(rng.uniform(0.2, 4.0, count))
    keys = interpolation.Keys.from_points(frames, rng.normal(0.0, 2.0, count))
    for start, mode, options in (
        (0, "NATURAL", {}), (10, "CATMULL_ROM", {}), (20, "LINEAR", {}), (30, "STEPPED", {}),
        (40, "TANGENT", {"tangent_in": 0.5, "tangent_out": -1.0, "broken": True}), (50, "MONOTONE", {}),
    ):
        keys.select[:] = False
        keys.select[start:start + 10] = True
        keys = interpolation.plan(mode, keys, interpolation.Options(**options)).keys
    keys.interpolation[rng.integers(0, count, 4)] = interpolation.INTERPOLATION_SINE
    keys.handle_left[rng.integers(1, count, 3)] = keys.co[rng.integers(1, count, 3)]
    zero = rng.integers(1, count - 1, 2)
    keys.handle_right[zero] = keys.co[zero]
    # A handle half as long on one side of a natural spline's key: the slope kept, not the curvature.
    keys.handle_left[5] = keys.co[5] + 0.5 * (keys.handle_left[5] - keys.co[5])
    return keys


@pytest.mark.parametrize("seed", range(6))
def test_the_join_table_classifies_as_join_continuity_does(seed) -> None:
    keys = mixed_keys(seed)
    exact = joins.join_continuity(keys.co, keys.handle_left, keys.handle_right, keys.interpolation)
    table = joins.join_table(keys.co, keys.handle_left, keys.handle_right, keys.interpolation)
    assert list(table["classified"]) == [result is not None for result in exact]
    for name in ("c0", "c1", "c2", "g1", "g2"):
        assert list(table[name]) == [bool(result is not None and getattr(result, name)) for result in exact], name
    # Every kind of join occurs, so the comparison means something.
    assert {"C2 G2", "C1 G1", "C0 G0", "disjoint", "None"} <= {str(result) for result in exact}


def test_the_join_table_of_two_keys_is_empty() -> None:
    keys = interpolation.Keys.from_points(FRAMES[:2], VALUES[:2])
    table = joins.join_table(keys.co, keys.handle_left, keys.handle_right, keys.interpolation)
    assert all(len(column) == 0 for column in table.values())


def test_a_keep_frames_path_is_g1_and_a_roving_one_c1_at_every_key() -> None:
    from core import spatial

    rng = np.random.default_rng(4)
    frames = np.cumsum(rng.uniform(2.0, 9.0, 7))
    points = np.cumsum(rng.normal(size=(7, 3)) * rng.uniform(0.2, 3.0, (7, 1)), axis=0)

    def classes(timing: str) -> list:
        channels, _ = spatial.plan_path(frames, points, "CENTRIPETAL", timing)
        return joins.path_continuity([(keys.co, keys.handle_left, keys.handle_right, keys.interpolation)
                                      for keys in channels])

    kept = classes("KEEP_FRAMES")
    assert all(join.g1 for join in kept) and not all(join.c1 for join in kept)
    assert all(join.c1 and join.g1 for join in classes("ROVE"))


def linear_channel(values: list[float], frames: list[float] | None = None) -> tuple:
    keys = interpolation.Keys.from_points(np.array(frames or [0.0, 10.0, 20.0][:len(values)]), np.array(values),
                                          interpolation=interpolation.INTERPOLATION_LINEAR)
    return keys.co, keys.handle_left, keys.handle_right, keys.interpolation


def test_a_path_turning_a_corner_is_not_g1_there() -> None:
    # x rises throughout while y rises then falls: the path turns a corner at the middle key.
    result = joins.path_continuity([linear_channel([0.0, 1.0, 2.0]), linear_channel([0.0, 1.0, 0.0])])
    assert len(result) == 1 and result[0].c0 and not result[0].g1
    # Both rising on: a straight line through the key, C1.
    assert joins.path_continuity([linear_channel([0.0, 1.0, 2.0]), linear_channel([0.0, 2.0, 4.0])])[0].c1


def test_channels_on_different_frames_are_refused() -> None:
    with pytest.raises(ValueError, match="^channels: a path needs"):
        joins.path_continuity([linear_channel([0.0, 1.0, 2.0]), linear_channel([0.0, 1.0], frames=[0.0, 5.0])])
