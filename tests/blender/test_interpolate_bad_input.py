"""Bad input for keyrig.interpolate: each case gets a clear report and leaves the data untouched."""

from __future__ import annotations

import numpy as np
import pytest

import bpy
from test_interpolate import curves_of, graph_editor, key_ball, object_with_linked_action, snapshot


@pytest.fixture
def reports(capfd) -> list[tuple[str, str]]:
    """What keyrig.interpolate reported, as (level, message), filled in by run()."""
    capfd.readouterr()
    return []


@pytest.fixture
def run(reports, capfd):
    """Call keyrig.interpolate on the selected objects and record its report.  Background Blender
    prints the INFO report of a finished operator and raises RuntimeError for an ERROR report."""

    def call(**options) -> set[str]:
        try:
            result = bpy.ops.keyrig.interpolate(scope="OBJECTS", **options)
        except RuntimeError as error:
            reports.append(("ERROR", str(error).removeprefix("Error: ").strip()))
            return {"CANCELLED"}
        printed = capfd.readouterr().out
        reports.extend(("INFO", line.removeprefix("Info: ")) for line in printed.splitlines() if line.startswith("Info: "))
        return result

    return call


def overwrite_co(fcurve, co: np.ndarray) -> None:
    """Write key positions without update(), as a broken file or another add-on might leave them."""
    fcurve.keyframe_points.foreach_set("co", co.astype(np.float32).ravel())


def test_a_single_key_is_reported_and_left_alone(keyrig, scene, run, reports) -> None:
    single = bpy.data.objects.new("Single", None)
    scene.collection.objects.link(single)
    keyrig.anim_data.insert_keys(single, "location", 0, np.array([5.0]), np.array([1.0]))
    single.select_set(True)
    before = snapshot(keyrig, single)
    assert run(mode="NATURAL") == {"CANCELLED"}
    assert snapshot(keyrig, single) == before
    assert reports == [("ERROR", "No keys to interpolate (skipped 1 F-curve with fewer than 2 keys)")]


def test_no_animation_at_all_is_reported(keyrig, scene, run, reports) -> None:
    empty = bpy.data.objects.new("Static", None)
    scene.collection.objects.link(empty)
    empty.select_set(True)
    assert run(mode="CATMULL_ROM") == {"CANCELLED"}
    assert reports == [("ERROR", 'Nothing to interpolate: "Static" has no action')]


BROKEN = {
    "duplicate": ([1.0, 4.0, 4.0, 11.0, 12.0, 20.0], [0.0, 1.0, 2.0, 0.0, 1.0, 0.0], "frames"),
    "nan": ([1.0, 4.0, 5.5, 11.0, 12.0, 20.0], [0.0, 1.0, np.nan, 0.0, 1.0, 0.0], "finite"),
    "inf": ([1.0, 4.0, 5.5, 11.0, 12.0, 20.0], [0.0, 1.0, np.inf, 0.0, 1.0, 0.0], "finite"),
}


@pytest.mark.parametrize("frames, values, word", BROKEN.values(), ids=BROKEN.keys())
def test_broken_keys_cancel_everything_and_name_the_curve(keyrig, scene, run, reports, frames, values, word) -> None:
    ball = key_ball(keyrig)
    overwrite_co(curves_of(keyrig, ball)[("location", 2)], np.column_stack((frames, values)))
    before = snapshot(keyrig, ball)
    assert run(mode="CATMULL_ROM") == {"CANCELLED"}
    # Nothing changed, not even on the healthy location[0] curve: the operator is all or nothing.
    assert snapshot(keyrig, ball) == before
    ((level, message),) = reports
    assert level == "ERROR"
    assert message.startswith('location[2] in "') and message.endswith("; nothing was changed")
    assert word in message


def test_non_finite_tension_is_refused(keyrig, scene, run, reports) -> None:
    ball = key_ball(keyrig)
    before = snapshot(keyrig, ball)
    assert run(mode="CATMULL_ROM", tension=float("nan")) == {"CANCELLED"}
    assert snapshot(keyrig, ball) == before
    ((level, message),) = reports
    assert level == "ERROR" and "tension" in message


def test_locked_curves_are_skipped_byte_for_byte(keyrig, scene, run, reports) -> None:
    ball = key_ball(keyrig)
    locked = curves_of(keyrig, ball)[("location", 0)]
    locked.lock = True
    before = snapshot(keyrig, ball)[("location", 0)]
    assert run(mode="LINEAR") == {"FINISHED"}
    assert snapshot(keyrig, ball)[("location", 0)] == before
    assert reports == [("INFO", "Linear: 6 keys on 1 F-curve; skipped 1 locked F-curve")]


def test_muted_curves_are_skipped_byte_for_byte(keyrig, scene, run, reports) -> None:
    ball = key_ball(keyrig)
    muted = curves_of(keyrig, ball)[("location", 0)]
    muted.mute = True
    before = snapshot(keyrig, ball)[("location", 0)]
    assert run(mode="CATMULL_ROM") == {"FINISHED"}
    assert snapshot(keyrig, ball)[("location", 0)] == before
    assert reports == [("INFO", "Spline: 6 keys on 1 F-curve; skipped 1 muted F-curve")]
    # Muting is "leave this alone for now", not "gone": a retime still moves its keys in step.
    assert bpy.ops.keyrig.retime_scale(factor=2.0, pivot=1.0, scope="OBJECTS") == {"FINISHED"}
    assert muted.keyframe_points[-1].co.x == pytest.approx(39.0)


def test_bspline_keeps_a_whole_quaternion_group_unit_and_skips_a_partial_one(keyrig, scene, run, reports) -> None:
    ball = key_ball(keyrig)
    ball.rotation_mode = "QUATERNION"
    for frame, angle in ((1, 0.0), (8, 1.0), (15, 2.5), (20, 0.5)):
        ball.rotation_quaternion = (np.cos(angle / 2), np.sin(angle / 2), 0.0, 0.0)
        ball.keyframe_insert("rotation_quaternion", frame=frame)
    assert run(mode="BSPLINE") == {"FINISHED"}
    quaternions = np.column_stack([keys.co[:, 1] for path, keys in sorted(
        (path, keyrig.anim_data.read_keys(fcurve)) for path, fcurve in curves_of(keyrig, ball).items()
        if path[0] == "rotation_quaternion")])
    np.testing.assert_allclose(np.linalg.norm(quaternions, axis=1), 1.0, rtol=0, atol=1e-6)
    assert "; quaternion keys normalised (largest correction " in reports[0][1]
    curves_of(keyrig, ball)[("rotation_quaternion", 3)].lock = True
    before = {path: keys for path, keys in snapshot(keyrig, ball).items() if path[0] == "rotation_quaternion"}
    assert run(mode="BSPLINE") == {"FINISHED"}
    assert {path: keys for path, keys in snapshot(keyrig, ball).items() if path[0] == "rotation_quaternion"} == before
    assert ("3 F-curves with quaternion keys outside a whole rotation_quaternion group (B-spline would take them "
            "off unit length)") in reports[-1][1]


def test_curves_with_modifiers_are_skipped(keyrig, scene, run, reports) -> None:
    ball = key_ball(keyrig)
    for fcurve in curves_of(keyrig, ball).values():
        fcurve.modifiers.new("NOISE")
    before = snapshot(keyrig, ball)
    assert run(mode="NATURAL") == {"CANCELLED"}
    assert snapshot(keyrig, ball) == before
    assert "skipped 2 F-curves with modifiers" in reports[0][1]


def test_discrete_channels_are_skipped(keyrig, scene, run, reports) -> None:
    ball = key_ball(keyrig)
    ball.keyframe_insert("hide_render", frame=1)
    ball.hide_render = True
    ball.keyframe_insert("hide_render", frame=10)
    before = snapshot(keyrig, ball)[("hide_render", 0)]
    assert run(mode="CATMULL_ROM") == {"FINISHED"}
    assert snapshot(keyrig, ball)[("hide_render", 0)] == before
    assert reports[0][1].endswith("skipped 1 discrete (bool/int/enum) F-curve")


def test_an_action_without_a_slot_is_reported(keyrig, scene, run, reports) -> None:
    ball = key_ball(keyrig)
    action = ball.animation_data.action
    before = snapshot(keyrig, ball)
    if keyrig.anim_data.LAYERED_ACTIONS:
        ball.animation_data.action_slot = None
        expected = f'"Ball" has action "{action.name}" but no slot assigned'
    else:
        # Blender 4.2 has no slots: the nearest case is an object whose action was unassigned.
        ball.animation_data.action = None
        expected = '"Ball" has no action'
    assert run(mode="CATMULL_ROM") == {"CANCELLED"}
    assert reports == [("ERROR", f"Nothing to interpolate: {expected}")]
    if keyrig.anim_data.LAYERED_ACTIONS:
        ball.animation_data.action_slot = action.slots[0]
    else:
        ball.animation_data.action = action
    assert snapshot(keyrig, ball) == before


def test_linked_actions_are_skipped(keyrig, scene, run, reports, tmp_path) -> None:
    user = object_with_linked_action(keyrig, tmp_path / "library.blend")
    before = snapshot(keyrig, user)
    assert run(mode="CATMULL_ROM") == {"CANCELLED"}
    assert snapshot(keyrig, user) == before
    assert reports[0][1] == "No keys to interpolate (skipped 2 linked F-curves)"


def _handles(keyrig, action) -> dict:
    slot = action.slots[0] if keyrig.anim_data.LAYERED_ACTIONS else None
    return {
        (fcurve.data_path, fcurve.array_index): keyrig.anim_data.read_keys(fcurve).handle_right.tobytes()
        for fcurve in keyrig.anim_data.action_fcurves(action, slot)
    }


def test_nla_tweak_mode_changes_only_the_tweaked_action(keyrig, scene, run, reports) -> None:
    # The Ball's own action goes into an NLA strip; a second action is pushed on top and tweaked.
    ball = key_ball(keyrig)
    base = ball.animation_data.action
    ball.animation_data.nla_tracks.new().strips.new("Base", 1, base)
    tweaked = key_ball(keyrig, "Donor").animation_data.action
    top = ball.animation_data.nla_tracks.new().strips.new("Tweaked", 30, tweaked)
    ball.animation_data.action = None
    for track in ball.animation_data.nla_tracks:
        for strip in track.strips:
            strip.select = strip == top
    ball.animation_data.use_tweak_mode = True
    assert ball.animation_data.action == tweaked
    base_before, tweaked_before = _handles(keyrig, base), _handles(keyrig, tweaked)
    for other in bpy.context.selected_objects:
        other.select_set(False)
    ball.select_set(True)
    assert run(mode="NATURAL") == {"FINISHED"}
    assert _handles(keyrig, base) == base_before
    assert _handles(keyrig, tweaked) != tweaked_before


def test_an_f_curve_without_keys_is_skipped(keyrig, scene, run, reports) -> None:
    ball = key_ball(keyrig)
    emptied = curves_of(keyrig, ball)[("location", 0)]
    for point in reversed(list(emptied.keyframe_points)):
        emptied.keyframe_points.remove(point)
    assert run(mode="NATURAL") == {"FINISHED"}
    assert len(emptied.keyframe_points) == 0
    assert reports == [("INFO", "Smooth C2: 6 keys on 1 F-curve; skipped 1 F-curve with fewer than 2 keys")]


def test_no_selected_keys_in_the_editor_is_reported(keyrig, scene, reports) -> None:
    ball = key_ball(keyrig)
    for fcurve in curves_of(keyrig, ball).values():
        fcurve.keyframe_points.foreach_set("select_control_point", [False] * len(fcurve.keyframe_points))
    before = snapshot(keyrig, ball)
    with bpy.context.temp_override(**graph_editor()):
        with pytest.raises(RuntimeError, match="No keys to interpolate"):
            bpy.ops.keyrig.interpolate(mode="CATMULL_ROM")
    assert snapshot(keyrig, ball) == before


def test_driver_curves_are_never_touched(keyrig, scene) -> None:
    ball = key_ball(keyrig)
    driver = ball.driver_add("rotation_euler", 0)
    for modifier in list(driver.modifiers):  # a new driver F-curve comes with a Generator
        driver.modifiers.remove(modifier)
    for frame, value in ((0.0, 0.0), (5.0, 1.0), (10.0, 0.0)):
        driver.keyframe_points.insert(frame, value).select_control_point = True
    handles = [tuple(point.handle_right) for point in driver.keyframe_points]
    with bpy.context.temp_override(**graph_editor("DRIVERS")):
        with pytest.raises(RuntimeError, match="skipped 1 driver F-curve"):
            bpy.ops.keyrig.interpolate(mode="LINEAR")
    assert [tuple(point.handle_right) for point in driver.keyframe_points] == handles
    assert {point.interpolation for point in driver.keyframe_points} == {"BEZIER"}


def test_channels_that_match_nothing_are_reported_and_nothing_changes(keyrig, scene, run, reports) -> None:
    ball = key_ball(keyrig)
    before = snapshot(keyrig, ball)
    assert run(mode="CATMULL_ROM", channels="rotation*") == {"CANCELLED"}
    assert snapshot(keyrig, ball) == before
    assert reports == [("ERROR", "Nothing to interpolate: no F-curve matches the channels 'rotation*'")]


def test_channels_outside_the_selected_objects_scope_are_refused(keyrig, scene) -> None:
    ball = key_ball(keyrig)
    before = snapshot(keyrig, ball)
    with pytest.raises(RuntimeError, match="Channels works with the Selected Objects scope only; nothing was changed"):
        bpy.ops.keyrig.interpolate(mode="CATMULL_ROM", scope="AUTO", channels="location")
    assert snapshot(keyrig, ball) == before
