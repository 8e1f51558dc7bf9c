"""The retime operators in Blender: round trips, exact frame-rate conversion, real-time motion,
pins, the whole scene, undo, and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

import bpy
from test_interpolate import FRAMES, HEIGHTS, blender_samples, curves_of, key_ball, object_with_linked_action, snapshot


def _keys(keyrig, animated) -> dict:
    return {path: keyrig.anim_data.read_keys(fcurve) for path, fcurve in curves_of(keyrig, animated).items()}


def _spline_ball(keyrig, name: str = "Ball"):
    ball = key_ball(keyrig, name)
    assert bpy.ops.keyrig.interpolate(mode="CATMULL_ROM", scope="OBJECTS") == {"FINISHED"}
    return ball


def test_scale_then_inverse_scale_restores_every_key_and_handle(keyrig, scene, run) -> None:
    ball = _spline_ball(keyrig)
    before = _keys(keyrig, ball)
    assert run("retime_scale", factor=1.25, pivot=3.0, scope="OBJECTS")[0] == {"FINISHED"}
    assert run("retime_scale", factor=0.8, pivot=3.0, scope="OBJECTS")[0] == {"FINISHED"}
    for path, keys in _keys(keyrig, ball).items():
        for name in ("co", "handle_left", "handle_right"):
            np.testing.assert_allclose(getattr(keys, name), getattr(before[path], name), rtol=1e-6, atol=1e-5)


def test_scaling_keeps_the_motion_in_seconds(keyrig, scene, run) -> None:
    ball = _spline_ball(keyrig)
    fcurve = curves_of(keyrig, ball)[("location", 2)]
    old = blender_samples(fcurve, np.linspace(FRAMES[0], FRAMES[-1], 400))
    run("retime_scale", factor=1.5, pivot=1.0, scope="OBJECTS")
    # Math to illustrate: with f(t) = 1 + 1.5 (t − 1), the retimed curve at f(t) is the original at t.
    new = blender_samples(fcurve, 1.0 + 1.5 * (np.linspace(FRAMES[0], FRAMES[-1], 400) - 1.0))
    np.testing.assert_allclose(new, old, atol=1e-5 * np.ptp(HEIGHTS))


def test_24_to_30_and_back_is_exact_on_key_frames(keyrig, scene, run) -> None:
    ball = key_ball(keyrig)
    for fcurve in curves_of(keyrig, ball).values():
        points = fcurve.keyframe_points
        points.foreach_set("co", np.column_stack((np.arange(0, 48 * len(points), 48), HEIGHTS)).astype(np.float32).ravel())
        fcurve.update()
    before = _keys(keyrig, ball)
    run("retime_fps", fps_from=24, fps_to=30, pivot_from="FRAME", pivot=0.0, scope="OBJECTS")
    assert list(_keys(keyrig, ball)[("location", 2)].co[:, 0]) == [0, 60, 120, 180, 240, 300]
    run("retime_fps", fps_from=30, fps_to=24, pivot_from="FRAME", pivot=0.0, scope="OBJECTS")
    for path, keys in _keys(keyrig, ball).items():
        assert keys.co.tobytes() == before[path].co.tobytes(), path


def test_converting_the_scene_to_ntsc_sets_blenders_rate(keyrig, scene, run) -> None:
    _spline_ball(keyrig)
    scene.render.fps, scene.render.fps_base = 24, 1.0
    scene.frame_start, scene.frame_end = 1, 240
    scene.timeline_markers.new("Hit", frame=48)
    assert run("retime_fps", fps_from=24, fps_to=29.97, scope="SCENE")[0] == {"FINISHED"}
    assert (scene.render.fps, scene.render.fps_base) == (30, pytest.approx(1.001))
    # Math to illustrate: frame f at 24 fps is (f − 1)/24 s after the start, frame 1, which stays;
    # at 30000/1001 fps that is frame 1 + (f − 1)·30000/(1001·24).
    assert scene.timeline_markers["Hit"].frame == round(1 + 47 * 30000 / (1001 * 24))
    assert (scene.frame_start, scene.frame_end) == (1, round(1 + 239 * 30000 / (1001 * 24)))


def test_fps_conversion_keeps_the_motion_in_real_time(keyrig, scene, run) -> None:
    ball = _spline_ball(keyrig)
    fcurve = curves_of(keyrig, ball)[("location", 2)]
    # Seconds after the scene's start (frame 1), the pivot of a frame-rate conversion.
    seconds = np.linspace((FRAMES[0] - 1) / 24, (FRAMES[-1] - 1) / 24, 400)
    old = blender_samples(fcurve, 1 + seconds * 24)
    run("retime_fps", fps_from=24, fps_to=29.97, scope="OBJECTS")
    new = blender_samples(fcurve, 1 + seconds * 30000 / 1001)
    np.testing.assert_allclose(new, old, atol=1e-5 * np.ptp(HEIGHTS))


def _pins(*pairs: tuple[float, float]) -> list[dict]:
    # Blender converts a list of dicts into a collection only when each names every property,
    # the built-in "name" of a property group included.
    return [{"name": f"pin {index}", "old": old, "new": new} for index, (old, new) in enumerate(pairs)]


def test_pins_report_the_deviation_the_core_computes(keyrig, scene, run) -> None:
    ball = _spline_ball(keyrig)
    before = _keys(keyrig, ball)
    pins = ((1.0, 1.0), (8.0, 12.0), (20.0, 22.0))
    result, message = run("retime_pins", pins=_pins(*pins), scope="OBJECTS")
    assert result == {"FINISHED"}
    timing = keyrig.core.timing
    time_map = timing.PinMap(pins)
    after = _keys(keyrig, ball)
    for path in before:
        np.testing.assert_allclose(after[path].co[:, 0], time_map(before[path].co[:, 0]), atol=1e-4)
    # The worst of the curves, each against the exact composition v(f⁻¹(t)).
    deviation = max(timing.max_deviation(before[path], after[path], time_map) for path in before)
    reported = float(message.split("max deviation ")[1].split(";")[0])
    assert reported == pytest.approx(deviation, rel=1e-2)
    assert reported > 1e-3  # a pin map really bends the motion: this is no rounding noise


@pytest.mark.parametrize("subframes", ["KEEP", "SNAP"])
def test_curves_retimed_together_and_one_by_one_report_the_worst_deviation(keyrig, scene, run, subframes) -> None:
    # A curve with a modifier is retimed on its own, the others together (all on their own when
    # snapping): the report is still the worst curve's, each against the exact composition.
    ball = _spline_ball(keyrig)
    curves_of(keyrig, ball)[("location", 0)].modifiers.new("GENERATOR")
    before = _keys(keyrig, ball)
    pins = ((1.0, 1.0), (8.0, 12.0), (20.0, 22.0))
    result, message = run("retime_pins", pins=_pins(*pins), scope="OBJECTS", subframes=subframes)
    assert result == {"FINISHED"}
    time_map = keyrig.core.timing.PinMap(pins)
    after = _keys(keyrig, ball)
    deviations = {path: keyrig.core.timing.max_deviation(before[path], after[path], time_map) for path in before}
    reported = float(message.split("max deviation ")[1].split(";")[0].split(" ")[0])
    assert reported == pytest.approx(max(deviations.values()), rel=1e-2)
    assert min(deviations.values()) > 0 and len(before) >= 2


def test_pins_that_do_not_increase_are_refused_and_nothing_changes(keyrig, scene, run) -> None:
    ball = _spline_ball(keyrig)
    before = snapshot(keyrig, ball)
    for pins in (((1.0, 1.0), (10.0, 8.0), (20.0, 6.0)), ((1.0, 1.0), (1.0, 5.0))):
        result, message = run("retime_pins", pins=_pins(*pins), scope="OBJECTS")
        assert result == {"CANCELLED"} and "pins" in message and message.endswith("nothing was changed")
    assert snapshot(keyrig, ball) == before


def test_undo_restores_keys_markers_and_frame_range(keyrig, scene, run) -> None:
    _spline_ball(keyrig)
    scene.timeline_markers.new("Contact", frame=13)
    scene.frame_start, scene.frame_end = 1, 20
    before = (snapshot(keyrig, bpy.data.objects["Ball"]), [m.frame for m in scene.timeline_markers],
              scene.frame_start, scene.frame_end)
    bpy.ops.ed.undo_push(message="base")
    bpy.ops.ed.undo_push(message="before retime")
    assert run("retime_scale", factor=2.0, pivot=1.0, scope="SCENE")[0] == {"FINISHED"}
    assert bpy.context.scene.frame_end == 39
    bpy.ops.ed.undo()
    scene = bpy.context.scene
    after = (snapshot(keyrig, bpy.data.objects["Ball"]), [m.frame for m in scene.timeline_markers],
             scene.frame_start, scene.frame_end)
    assert after == before


def test_whole_scene_skips_excluded_objects_and_moves_nla_strips(keyrig, scene, run) -> None:
    ball = _spline_ball(keyrig)
    camera = key_ball(keyrig, "Camera")
    track = ball.animation_data.nla_tracks.new()
    strip = track.strips.new("Take", 30, camera.animation_data.action)
    camera_before = snapshot(keyrig, camera)
    start, end = strip.frame_start, strip.frame_end
    assert run("retime_scale", factor=2.0, pivot=0.0, scope="SCENE", exclude="Camera")[0] == {"FINISHED"}
    assert snapshot(keyrig, camera) == camera_before
    assert (strip.frame_start, strip.frame_end) == pytest.approx((2 * start, 2 * end))
    assert keyrig.anim_data.read_keys(curves_of(keyrig, ball)[("location", 2)]).co[-1, 0] == pytest.approx(40.0)


def test_headless_scripts_retime_the_objects_they_name(keyrig, scene, run) -> None:
    assert bpy.context.area is None
    left = _spline_ball(keyrig, "Left")
    right = _spline_ball(keyrig, "Right")
    left_before = snapshot(keyrig, left)
    for obj in bpy.context.selected_objects:
        obj.select_set(obj.name == "Right")
    assert run("retime_scale", factor=0.5, pivot=1.0)[0] == {"FINISHED"}
    assert snapshot(keyrig, left) == left_before
    assert keyrig.anim_data.read_keys(curves_of(keyrig, right)[("location", 2)]).co[-1, 0] == pytest.approx(10.5)


BAD_SCALES = {"zero": 0.0, "negative": -1.0, "nan": float("nan"), "inf": float("inf")}


@pytest.mark.parametrize("factor", BAD_SCALES.values(), ids=BAD_SCALES.keys())
def test_bad_factors_are_refused(keyrig, scene, run, factor) -> None:
    ball = _spline_ball(keyrig)
    before = snapshot(keyrig, ball)
    result, message = run("retime_scale", factor=factor, scope="OBJECTS")
    if math.isinf(factor):
        # Blender's float properties store inf as the largest float32: the keys would land there.
        assert result == {"CANCELLED"} and "beyond ±16777216" in message
    else:
        assert result == {"CANCELLED"} and message.startswith("factor")
    assert snapshot(keyrig, ball) == before


def test_fps_zero_is_refused(keyrig, scene, run) -> None:
    ball = _spline_ball(keyrig)
    before = snapshot(keyrig, ball)
    result, message = run("retime_fps", fps_from=24, fps_to=0, scope="OBJECTS")
    assert result == {"CANCELLED"} and "0" in message and message.endswith("nothing was changed")
    assert snapshot(keyrig, ball) == before


def test_a_pivot_outside_the_keys_still_scales_about_it(keyrig, scene, run) -> None:
    ball = _spline_ball(keyrig)
    run("retime_scale", factor=2.0, pivot=-100.0, scope="OBJECTS")
    frames = keyrig.anim_data.read_keys(curves_of(keyrig, ball)[("location", 2)]).co[:, 0]
    np.testing.assert_allclose(frames, -100.0 + 2.0 * (FRAMES + 100.0), rtol=1e-6)


def test_negative_frames_retime_like_any_other(keyrig, scene, run) -> None:
    ball = key_ball(keyrig)
    for fcurve in curves_of(keyrig, ball).values():
        fcurve.keyframe_points.foreach_set("co", np.column_stack((FRAMES - 40.0, HEIGHTS)).astype(np.float32).ravel())
        fcurve.update()
    run("retime_scale", factor=0.5, pivot=0.0, scope="OBJECTS")
    frames = keyrig.anim_data.read_keys(curves_of(keyrig, ball)[("location", 2)]).co[:, 0]
    np.testing.assert_allclose(frames, 0.5 * (FRAMES - 40.0), rtol=1e-6)


def test_keys_that_would_merge_at_huge_frames_are_refused(keyrig, scene, run) -> None:
    ball = key_ball(keyrig)
    fcurve = curves_of(keyrig, ball)[("location", 2)]
    fcurve.keyframe_points.foreach_set(
        "co", np.column_stack((1_000_000.0 + np.arange(6) * 0.5, HEIGHTS)).astype(np.float32).ravel())
    fcurve.update()
    before = snapshot(keyrig, ball)
    # At a million frames float32 steps are 1/16 frame: keys 0.5 apart squeezed by 0.1 would be
    # 0.05 apart, which float32 cannot hold there (though Blender would not merge them at 0.05).
    result, message = run("retime_scale", factor=0.1, pivot=1_000_000.0, scope="OBJECTS")
    assert result == {"CANCELLED"} and message.startswith('location[2] in "') and "keys" in message
    assert snapshot(keyrig, ball) == before


def test_an_empty_selection_is_reported(keyrig, scene, run) -> None:
    result, message = run("retime_scale", factor=2.0, scope="OBJECTS")
    assert (result, message) == ({"CANCELLED"}, "Nothing to retime: no objects selected")


def test_snapping_refuses_keys_that_would_collide(keyrig, scene, run) -> None:
    ball = key_ball(keyrig)
    before = snapshot(keyrig, ball)
    # Frames 4 and 5.5 scaled by 0.2 about 0 land on 0.8 and 1.1: both snap to frame 1.
    result, message = run("retime_scale", factor=0.2, pivot=0.0, subframes="SNAP", scope="OBJECTS")
    assert result == {"CANCELLED"} and "snap" in message
    assert snapshot(keyrig, ball) == before
    result, message = run("retime_scale", factor=0.2, pivot=0.0, subframes="SNAP_KEEP_COLLIDING", scope="OBJECTS")
    assert result == {"FINISHED"} and "colliding keys kept on sub-frames" in message
    assert all(len(fcurve.keyframe_points) == len(FRAMES) for fcurve in curves_of(keyrig, ball).values())


def test_linked_actions_are_not_retimed(keyrig, scene, run, tmp_path) -> None:
    user = object_with_linked_action(keyrig, tmp_path / "library.blend")
    before = snapshot(keyrig, user)
    result, message = run("retime_scale", factor=2.0, scope="OBJECTS")
    assert (result, message) == ({"CANCELLED"}, "No keys to retime (skipped 2 linked F-curves)")
    assert snapshot(keyrig, user) == before
