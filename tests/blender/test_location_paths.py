"""keyrig.interpolate(mode='CATMULL_ROM', path=...): a location group's 3D path as Blender evaluates
it (fcurve.evaluate of its three channels) against the Barry-Goldman pyramid, roving keys C1 in
time, and the groups and channels the path leaves alone."""

from __future__ import annotations

import bpy
import numpy as np
import pytest
from barry_goldman import knots, pyramid

ALPHAS = {"UNIFORM": 0.0, "CENTRIPETAL": 0.5, "CHORDAL": 1.0}
FRAMES = np.array([1.0, 4.0, 13.0, 16.0, 30.0, 34.0, 47.0, 50.0])
POINTS = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 0.5], [1.2, 2.1, 0.4], [4.0, 0.5, 1.0], [4.5, -2.0, 2.0],
                   [0.5, -2.5, 1.0], [0.3, -2.4, 1.1], [-3.0, 0.0, 0.0]])


def flyer(keyrig, name: str = "Ball", frames=FRAMES, points=POINTS):
    ball = bpy.data.objects.new(name, None)
    bpy.context.scene.collection.objects.link(ball)
    for axis in range(3):
        keyrig.anim_data.insert_keys(ball, "location", axis, frames, points[:, axis])
    ball.select_set(True)
    return ball


def channels(ball) -> list:
    action = ball.animation_data.action
    found = [fcurve for layer in action.layers for strip in layer.strips for bag in strip.channelbags
             for fcurve in bag.fcurves] if hasattr(action, "layers") else list(action.fcurves)
    return sorted((fcurve for fcurve in found if fcurve.data_path == "location"), key=lambda fcurve: fcurve.array_index)


def keys_of(fcurve) -> np.ndarray:
    """(n, 6): frame, value, left handle, right handle of each key."""
    return np.array([[*point.co, *point.handle_left, *point.handle_right] for point in fcurve.keyframe_points])


@pytest.mark.parametrize("timing", ["KEEP_FRAMES", "ROVE"])
@pytest.mark.parametrize("path", ["UNIFORM", "CENTRIPETAL", "CHORDAL"])
def test_blender_plays_the_barry_goldman_path(keyrig, scene, run, path: str, timing: str) -> None:
    ball = flyer(keyrig)
    result, message = run("interpolate", mode="CATMULL_ROM", path=path, path_timing=timing, scope="OBJECTS")
    assert result == {"FINISHED"}
    assert f"1 location group along the {path.lower()} path" in message
    curves = channels(ball)
    frames = keys_of(curves[0])[:, 0]
    assert frames[0] == FRAMES[0] and frames[-1] == FRAMES[-1]
    if timing == "KEEP_FRAMES":
        np.testing.assert_array_equal(frames, FRAMES)
    t = knots(POINTS, ALPHAS[path])
    size = np.ptp(POINTS, axis=0).max()
    for key in range(1, len(FRAMES) - 2):
        samples = np.linspace(frames[key], frames[key + 1], 1000)
        shown = np.array([[fcurve.evaluate(frame) for fcurve in curves] for frame in samples])
        at = t[key] + (samples - frames[key]) / (frames[key + 1] - frames[key]) * (t[key + 1] - t[key])
        expected = pyramid(POINTS[key - 1:key + 3], t[key - 1:key + 3], at)
        assert np.abs(shown - expected).max() <= 1e-5 * size, (path, timing, key)


def test_roving_keys_have_one_velocity_on_both_sides(keyrig, scene, run) -> None:
    ball = flyer(keyrig)
    assert run("interpolate", mode="CATMULL_ROM", path="CENTRIPETAL", path_timing="ROVE", scope="OBJECTS")[0] == {
        "FINISHED"}
    for fcurve in channels(ball):
        keys = keys_of(fcurve)
        left = (keys[1:-1, 1] - keys[1:-1, 3]) / (keys[1:-1, 0] - keys[1:-1, 2])
        right = (keys[1:-1, 5] - keys[1:-1, 1]) / (keys[1:-1, 4] - keys[1:-1, 0])
        np.testing.assert_allclose(left, right, rtol=1e-5, atol=1e-6)
        assert {point.handle_left_type for point in fcurve.keyframe_points} == {"FREE"}


def test_other_channels_and_partial_groups_get_the_per_channel_spline(keyrig, scene, run) -> None:
    ball = flyer(keyrig)
    keyrig.anim_data.insert_keys(ball, "rotation_euler", 2, FRAMES, np.linspace(0.0, 1.0, len(FRAMES)))
    half = flyer(keyrig, "Half")
    channels(half)[1].lock = True
    result, message = run("interpolate", mode="CATMULL_ROM", path="CENTRIPETAL", scope="OBJECTS")
    assert result == {"FINISHED"}
    # The rotation and Half's two location channels left: 3 other F-curves, per channel.
    assert message.startswith("Spline: ") and " keys on 3 other F-curves, per channel; " in message
    assert ('1 location group along the centripetal path, per channel: location in "HalfAction" without channel Y '
            "(not keyed, or not editable)") in message


@pytest.mark.parametrize("change, message", [
    (lambda curves: curves[2].keyframe_points.insert(20.0, 0.5),
     'location in "BallAction": channels X and Z are keyed on different frames (8 and 9 keys; frames only one has: 20)'),
    (lambda curves: [curve.keyframe_points[3].co.__setitem__(1, curve.keyframe_points[2].co[1]) for curve in curves],
     'location in "BallAction": points: keys 2 and 3 are at the same position'),
])
def test_a_group_the_path_cannot_take_is_refused_and_nothing_changes(keyrig, scene, run, change, message) -> None:
    ball = flyer(keyrig)
    curves = channels(ball)
    change(curves)
    for curve in curves:
        curve.update()
    before = [keys_of(curve).tobytes() for curve in curves]
    result, text = run("interpolate", mode="CATMULL_ROM", path="CENTRIPETAL", scope="OBJECTS")
    assert result == {"CANCELLED"} and text.startswith(message) and text.endswith("nothing was changed")
    assert [keys_of(curve).tobytes() for curve in channels(ball)] == before


def test_the_uniform_path_takes_coincident_keys(keyrig, scene, run) -> None:
    points = POINTS.copy()
    points[3] = points[2]
    ball = flyer(keyrig, points=points)
    assert run("interpolate", mode="CATMULL_ROM", path="UNIFORM", scope="OBJECTS")[0] == {"FINISHED"}
    assert all(np.isfinite(keys_of(curve)).all() for curve in channels(ball))


def test_the_path_options_are_in_the_redo_panel_and_presets(keyrig, scene) -> None:
    assert {"path", "path_timing"} <= set(keyrig.interpolate.MODE_OPTIONS["CATMULL_ROM"])
    assert {"path", "path_timing"} <= set(keyrig.interpolate.PRESETS.keys)
    assert "Say" not in bpy.ops.keyrig.interpolate.get_rna_type().properties["path_timing"].enum_items["KEEP_FRAMES"].description
    assert "Free" in bpy.ops.keyrig.interpolate.get_rna_type().properties["path_timing"].enum_items["KEEP_FRAMES"].description


def test_the_continuity_panel_reads_the_path_g1_kept_and_c1_roving(keyrig, scene, run) -> None:
    ball = flyer(keyrig)
    curves = channels(ball)
    for timing, c1 in (("KEEP_FRAMES", False), ("ROVE", True)):
        assert run("interpolate", mode="CATMULL_ROM", path="CENTRIPETAL", path_timing=timing, scope="OBJECTS")[0] == {
            "FINISHED"}
        classes = keyrig.interpolate_ui.path_continuity_of(curves[1], channels(ball))
        assert len(classes) == len(FRAMES) - 2 and all(join.g1 for join in classes)
        assert all(join.c1 for join in classes) is c1
    assert keyrig.interpolate_ui.path_continuity_of(curves[1], curves[:2]) is None  # z is not among them


def test_a_one_key_group_is_left_to_the_per_channel_spline_and_nan_is_refused(keyrig, scene, run) -> None:
    flyer(keyrig)
    flyer(keyrig, "Still", frames=FRAMES[:1], points=POINTS[:1])
    result, message = run("interpolate", mode="CATMULL_ROM", path="CENTRIPETAL", scope="OBJECTS")
    assert result == {"FINISHED"}
    assert 'per channel: location in "StillAction" with fewer than 2 keys' in message
    bpy.ops.wm.read_homefile(use_empty=True)
    ball = flyer(keyrig)
    curves = channels(ball)
    curves[1].keyframe_points[4].co[1] = float("nan")
    before = [keys_of(curve).tobytes() for curve in curves]
    result, message = run("interpolate", mode="CATMULL_ROM", path="CENTRIPETAL", scope="OBJECTS")
    assert result == {"CANCELLED"} and "nothing was changed" in message
    assert [keys_of(curve).tobytes() for curve in channels(ball)] == before


def test_undo_puts_the_path_back(keyrig, scene) -> None:
    ball = flyer(keyrig)
    before = [keys_of(curve).tobytes() for curve in channels(ball)]
    bpy.ops.ed.undo_push(message="base")
    bpy.ops.ed.undo_push(message="before path")
    assert bpy.ops.keyrig.interpolate(mode="CATMULL_ROM", path="CHORDAL", path_timing="ROVE",
                                      scope="OBJECTS") == {"FINISHED"}
    assert [keys_of(curve).tobytes() for curve in channels(bpy.data.objects["Ball"])] != before
    bpy.ops.ed.undo()
    assert [keys_of(curve).tobytes() for curve in channels(bpy.data.objects["Ball"])] == before
