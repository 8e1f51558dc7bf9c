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
