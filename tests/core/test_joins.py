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
