"""keyrig.quaternion_continuity and keyrig.euler_continuity on objects and pose bones: the rotation
at every key as it was (Blender's own matrices), the sweep between keys the short way after, and
bad input refused with nothing changed."""

from __future__ import annotations

import math

import bpy
import numpy as np
import pytest
from mathutils import Euler, Quaternion

FRAMES = (1.0, 11.0, 21.0, 31.0)


def key_rotations(target, prop: str, values: list) -> None:
    """Key ``target``'s ``prop`` (an object or a pose bone) at FRAMES."""
    for frame, value in zip(FRAMES, values):
        setattr(target, prop, value)
        target.keyframe_insert(prop, frame=frame)


def quaternion_rig(keyrig, bone: bool):
    """A quaternion rotation keyed 0°, 80°, 160°, 240° about z with the 160° key's sign flipped:
    between the second and third keys it spins the long way.  An object, or its armature's bone."""
    if bone:
        armature = bpy.data.objects.new("Rig", bpy.data.armatures.new("Rig"))
        bpy.context.scene.collection.objects.link(armature)
        bpy.context.view_layer.objects.active = armature
        bpy.ops.object.mode_set(mode="EDIT")
        edit = armature.data.edit_bones.new("Arm")
        edit.tail = (0.0, 1.0, 0.0)
        bpy.ops.object.mode_set(mode="OBJECT")
        target = armature.pose.bones["Arm"]
    else:
        armature = target = bpy.data.objects.new("Spinner", None)
        bpy.context.scene.collection.objects.link(target)
    target.rotation_mode = "QUATERNION"
    values = [Quaternion((0.0, 0.0, 1.0), math.radians(angle)) for angle in (0, 80, 160, 240)]
    values[2] = -values[2]
    key_rotations(target, "rotation_quaternion", values)
    armature.select_set(True)
    return armature, target


def fcurves(obj, data_path: str) -> list:
    action = obj.animation_data.action
    found = [fcurve for layer in getattr(action, "layers", []) for strip in layer.strips
             for bag in strip.channelbags for fcurve in bag.fcurves] if hasattr(action, "layers") else list(action.fcurves)
    return sorted((fcurve for fcurve in found if fcurve.data_path == data_path), key=lambda fcurve: fcurve.array_index)


def sampled(obj, data_path: str, frames: np.ndarray) -> np.ndarray:
    """The channels as Blender evaluates them at ``frames``: (len(frames), channels)."""
    return np.array([[fcurve.evaluate(frame) for fcurve in fcurves(obj, data_path)] for frame in frames])


def swept_degrees(quaternions: np.ndarray) -> float:
    """The angle turned through along a densely sampled quaternion path, in degrees."""
    rotations = [Quaternion(q).normalized() for q in quaternions]
    return sum(math.degrees(a.rotation_difference(b).angle) for a, b in zip(rotations, rotations[1:]))


@pytest.mark.parametrize("bone", [False, True], ids=["object", "pose bone"])
def test_a_flipped_quaternion_key_turns_the_short_way_with_every_key_unchanged(keyrig, scene, run, bone: bool) -> None:
    obj, target = quaternion_rig(keyrig, bone)
    data_path = 'pose.bones["Arm"].rotation_quaternion' if bone else "rotation_quaternion"
    keys_before = sampled(obj, data_path, np.array(FRAMES))
    between = np.linspace(11.0, 21.0, 201)
    long_way = swept_degrees(sampled(obj, data_path, between))
    result, message = run("quaternion_continuity", scope="OBJECTS")
    assert result == {"FINISHED"}
    assert message == "Quaternion Continuity: 2 keys rewritten in 1 of 1 rotation_quaternion group"
    keys_after = sampled(obj, data_path, np.array(FRAMES))
    for before, after in zip(keys_before, keys_after):
        difference = Quaternion(before).to_matrix() - Quaternion(after).to_matrix()
        assert max(abs(value) for row in difference for value in row) < 1e-6
    short_way = swept_degrees(sampled(obj, data_path, between))
    assert long_way > 270 and short_way == pytest.approx(80.0, abs=1.0)
    # Whole keys flipped: the 160° and 240° keys, all four channels and their handles.
    assert np.allclose(keys_after[2:], -keys_before[2:], atol=1e-7) and np.allclose(keys_after[:2], keys_before[:2])
    assert run("quaternion_continuity", scope="OBJECTS")[1].startswith("Quaternion Continuity: 0 keys rewritten")


def test_an_euler_wrap_becomes_a_turn_on_and_a_flipped_triple_the_nearer_one(keyrig, scene, run) -> None:
    spinner = bpy.data.objects.new("Spinner", None)
    scene.collection.objects.link(spinner)
    spinner.rotation_mode = "ZXY"
    near = Euler(np.radians([10.0, 80.0, 20.0]), "ZXY")
    # (x, y, z) = (12, 82, 22) written the other way: first + 180, 180 - middle, last + 180, where
    # ZXY's first axis is Z, its middle X and its last Y.
    other = Euler(np.radians([180.0 - 12.0, 82.0 + 180.0, 22.0 + 180.0]), "ZXY")
    key_rotations(spinner, "rotation_euler", [Euler(np.radians([0, 0, 350])), Euler(np.radians([0, 0, 10])), near, other])
    spinner.select_set(True)
    matrices = [Euler(row, "ZXY").to_matrix() for row in sampled(spinner, "rotation_euler", np.array(FRAMES))]
    result, message = run("euler_continuity", scope="OBJECTS")
    assert result == {"FINISHED"}
    assert message == "Euler Continuity: 3 keys rewritten in 1 of 1 rotation_euler group"
    after = sampled(spinner, "rotation_euler", np.array(FRAMES))
    assert np.degrees(after[1]) == pytest.approx([0, 0, 370], abs=1e-4)
    assert np.degrees(after[3]) - np.degrees(after[2]) == pytest.approx([2, 2, 2], abs=1e-3)
    for matrix, row in zip(matrices, after):
        difference = matrix - Euler(row, "ZXY").to_matrix()
        assert max(abs(value) for line in difference for value in line) < 1e-5


def refused_with_nothing_changed(run, obj, message: str) -> None:
    frames = np.linspace(1, 31, 61)
    before = sampled(obj, "rotation_quaternion", frames)
    assert run("quaternion_continuity", scope="OBJECTS") == ({"CANCELLED"}, message)
    assert np.array_equal(sampled(obj, "rotation_quaternion", frames), before)


def test_channels_keyed_on_different_frames_are_refused_and_nothing_changes(keyrig, scene, run) -> None:
    obj, _ = quaternion_rig(keyrig, bone=False)
    fcurves(obj, "rotation_quaternion")[3].keyframe_points.insert(15.0, 0.1)
    refused_with_nothing_changed(run, obj, 'rotation_quaternion in "SpinnerAction": channels W and Z are keyed on '
                                 "different frames (4 and 5 keys; frames only one has: 15); nothing was changed")


def test_a_group_with_a_locked_channel_is_left_whole(keyrig, scene, run) -> None:
    obj, _ = quaternion_rig(keyrig, bone=False)
    fcurves(obj, "rotation_quaternion")[0].lock = True
    refused_with_nothing_changed(run, obj, 'No whole rotation_quaternion group to change (skipped rotation_quaternion '
                                 'in "SpinnerAction" without channel W (not keyed, or not editable))')


def test_undo_restores_the_flipped_keys(keyrig, scene) -> None:
    obj, _ = quaternion_rig(keyrig, bone=False)
    before = sampled(obj, "rotation_quaternion", np.array(FRAMES))
    bpy.ops.ed.undo_push(message="base")
    bpy.ops.ed.undo_push(message="before continuity")
    assert bpy.ops.keyrig.quaternion_continuity(scope="OBJECTS") == {"FINISHED"}
    assert not np.array_equal(sampled(bpy.data.objects["Spinner"], "rotation_quaternion", np.array(FRAMES)), before)
    bpy.ops.ed.undo()
    assert np.array_equal(sampled(bpy.data.objects["Spinner"], "rotation_quaternion", np.array(FRAMES)), before)


def test_nothing_selected_is_refused_by_poll(keyrig, scene) -> None:
    for operator in (bpy.ops.keyrig.quaternion_continuity, bpy.ops.keyrig.euler_continuity):
        assert not operator.poll()


def test_interpolate_fixes_the_rotations_first_unless_told_not_to(keyrig, scene, run) -> None:
    obj, _ = quaternion_rig(keyrig, bone=False)
    keys = sampled(obj, "rotation_quaternion", np.array(FRAMES))
    result, message = run("interpolate", mode="CATMULL_ROM", scope="OBJECTS", quaternion_continuity=False)
    assert result == {"FINISHED"} and "flipped" not in message
    assert np.allclose(sampled(obj, "rotation_quaternion", np.array(FRAMES)), keys)
    result, message = run("interpolate", mode="CATMULL_ROM", scope="OBJECTS")
    assert result == {"FINISHED"} and message.endswith("; 2 quaternion keys flipped first")
    assert np.allclose(sampled(obj, "rotation_quaternion", np.array(FRAMES)), keys * [[1], [1], [-1], [-1]], atol=1e-7)
    assert swept_degrees(sampled(obj, "rotation_quaternion", np.linspace(11.0, 21.0, 201))) == pytest.approx(80, abs=1)


def test_a_refused_interpolation_puts_the_rotation_keys_back(keyrig, scene, run) -> None:
    obj, _ = quaternion_rig(keyrig, bone=False)
    broken = keyrig.anim_data.insert_keys(obj, "location", 0, np.array([1.0, 5.0, 9.0]), np.array([0.0, 1.0, 0.0]))
    broken.keyframe_points.foreach_set("co", np.array([1.0, 0.0, 5.0, 1.0, 5.0, 0.0], dtype=np.float32))
    curves = fcurves(obj, "rotation_quaternion")
    before = [[tuple(point.co) + tuple(point.handle_left) + tuple(point.handle_right) for point in curve.keyframe_points]
              for curve in curves]
    result, message = run("interpolate", mode="CATMULL_ROM", scope="OBJECTS")
    assert result == {"CANCELLED"} and message.endswith("nothing was changed")
    after = [[tuple(point.co) + tuple(point.handle_left) + tuple(point.handle_right) for point in curve.keyframe_points]
             for curve in fcurves(obj, "rotation_quaternion")]
    assert after == before


def test_a_wheel_keyed_on_one_euler_channel_unwinds_it(keyrig, scene, run) -> None:
    wheel = bpy.data.objects.new("Wheel", None)
    scene.collection.objects.link(wheel)
    keyrig.anim_data.insert_keys(wheel, "rotation_euler", 1, np.array(FRAMES), np.radians([0.0, 170.0, -20.0, 150.0]))
    wheel.select_set(True)
    result, message = run("euler_continuity", scope="OBJECTS")
    assert result == {"FINISHED"} and message == "Euler Continuity: 2 keys rewritten in 1 of 1 rotation_euler group"
    (curve,) = fcurves(wheel, "rotation_euler")
    # Each key 170° on from the one before: the wheel keeps turning the way it was going.
    np.testing.assert_allclose(np.degrees([point.co[1] for point in curve.keyframe_points]), [0, 170, 340, 510],
                               atol=1e-4)


def test_bspline_puts_quaternion_keys_back_on_unit_length(keyrig, scene, run) -> None:
    obj, _ = quaternion_rig(keyrig, bone=False)
    before = sampled(obj, "rotation_quaternion", np.array(FRAMES))
    result, message = run("interpolate", mode="BSPLINE", scope="OBJECTS")
    assert result == {"FINISHED"}
    correction = float(message.rpartition("largest correction ")[2].rstrip(")"))
    assert "quaternion keys normalised" in message and correction > 0.01
    after = sampled(obj, "rotation_quaternion", np.array(FRAMES))
    np.testing.assert_allclose(np.linalg.norm(after, axis=1), 1.0, rtol=0, atol=1e-6)
    # Evenly spaced turns about one axis: the B-spline's inner keys lie on the chords, scaled in
    # towards the origin, and normalised they are the same rotations (after the sign fix).
    np.testing.assert_allclose(np.abs(after), np.abs(before), atol=1e-5)


def test_bspline_leaves_a_quaternion_group_with_a_locked_channel_alone(keyrig, scene, run) -> None:
    obj, _ = quaternion_rig(keyrig, bone=False)
    fcurves(obj, "rotation_quaternion")[0].lock = True
    before = sampled(obj, "rotation_quaternion", np.linspace(1, 31, 61))
    result, message = run("interpolate", mode="BSPLINE", scope="OBJECTS")
    assert result == {"CANCELLED"}
    assert "3 F-curves with quaternion keys outside a whole rotation_quaternion group" in message
    assert np.array_equal(sampled(obj, "rotation_quaternion", np.linspace(1, 31, 61)), before)
