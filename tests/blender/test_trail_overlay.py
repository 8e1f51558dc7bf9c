"""The trail overlay's data (what the draw handler draws, without a GPU): which trails show, exact
trails at once, stepped trails filled in by the timer, the range clamped, deleted objects and
changed keys forgotten. Drawing itself is checked in the real window (tools/real_blender)."""

from __future__ import annotations

import importlib

import bpy
import numpy as np
import pytest

from test_trail import armature_chain, blender_path, moving_target, parented_object


@pytest.fixture
def overlay(keyrig):
    module = importlib.import_module(keyrig.__name__ + ".trail_overlay")
    yield module
    module._on_load()


def select_only(*objects) -> None:
    for obj in bpy.context.scene.objects:
        obj.select_set(obj in objects)
    bpy.context.view_layer.objects.active = objects[-1]


def show(scene, before: int, after: int, frame: int) -> None:
    settings = scene.keyrig_trail
    settings.before, settings.after, settings.show = before, after, True
    scene.frame_set(frame)


def select_bones(keyrig, armature, names) -> None:
    bpy.ops.object.mode_set(mode="POSE")
    for pose_bone in armature.pose.bones:
        if keyrig.anim_data.POSE_BONE_SELECT:
            pose_bone.select = pose_bone.name in names
        else:
            pose_bone.bone.select = pose_bone.name in names


def test_selected_objects_show_exact_trails(scene, overlay):
    child = parented_object("QUATERNION")
    select_only(child)
    show(scene, 40, 60, 100)
    (item,) = overlay.ensure(bpy.context)
    assert (item.name, item.bone, item.stepped, item.pending) == ("Child", "", "", [])
    assert np.array_equal(item.frames, np.arange(60.0, 161.0))
    assert np.array_equal(item.key_frames, [90.0, 151.0])
    want = blender_path(child)[59:160]
    assert np.abs(item.positions - want).max() < 1e-5 * max(1.0, np.linalg.norm(np.ptp(want, axis=0)))


def test_pose_mode_shows_the_selected_bones(scene, overlay, keyrig):
    armature = armature_chain("ZXY", connected=False)
    select_only(armature)
    select_bones(keyrig, armature, {"Upper", "Hand"})
    show(scene, 10, 10, 50)
    assert sorted(item.bone for item in overlay.ensure(bpy.context)) == ["Hand", "Upper"]
    bpy.ops.object.mode_set(mode="OBJECT")
    assert [(item.name, item.bone) for item in overlay.ensure(bpy.context)] == [("Rig", "")]


def test_constrained_trail_is_stepped_by_the_timer(scene, overlay):
    child = parented_object("XYZ")
    target = moving_target("location", (3.0, -2.0, 1.0))
    child.parent.constraints.new("COPY_LOCATION").target = target
    select_only(child)
    show(scene, 30, 30, 120)
    (item,) = overlay.ensure(bpy.context)
    assert item.stepped == "'Parent' has constraints" and len(item.pending) == 61
    assert np.isnan(item.positions).all()
    while item.pending:
        overlay._step()
    assert scene.frame_current == 120
    assert np.abs(item.positions - blender_path(child)[89:150]).max() < 1e-5 * 10
    # Stepped positions are kept while the range moves: only the new frame is stepped.
    scene.frame_set(121)
    (moved,) = overlay.ensure(bpy.context)
    assert moved.pending == [60]
    # The constraint's target moving changes the trail: it is stepped again.
    target.location.x += 1.0
    bpy.context.view_layer.update()
    assert ("Child", "") not in overlay._cache
    assert len(overlay.ensure(bpy.context)[0].pending) == 61


def test_range_is_clamped_with_a_note(scene, overlay):
    child = parented_object("XYZ")
    select_only(child)
    show(scene, 0, 0, 5)
    (item,) = overlay.ensure(bpy.context)
    assert np.array_equal(item.frames, [5.0, 6.0])
    overlay._on_load()
    show(scene, 100000, 100000, 5)
    (item,) = overlay.ensure(bpy.context)
    assert len(item.frames) == overlay.trail.MAX_FRAMES and not np.isnan(item.positions).any()


def test_deleted_object_is_forgotten_without_error(scene, overlay):
    child = parented_object("XYZ")
    other = parented_object("YZX", seed=4)
    other.constraints.new("COPY_ROTATION").target = child
    select_only(child, other)
    show(scene, 20, 20, 50)
    assert len(overlay.ensure(bpy.context)) == 2
    stepped = overlay._cache["Child.001", ""]
    bpy.data.objects.remove(other)
    overlay._step()
    assert stepped.pending == []
    assert [item.name for item in overlay.ensure(bpy.context)] == ["Child"]
    assert list(overlay._cache) == [("Child", "")]


def test_a_moved_key_redraws_the_trail(scene, overlay, run):
    child = parented_object("AXIS_ANGLE")
    select_only(child)
    show(scene, 20, 20, 90)
    (item,) = overlay.ensure(bpy.context)
    before = item.positions[20].copy()
    assert run("trail_move_key", object="Child", frame=90, offset=(0.0, 0.0, 1.0))[0] == {"FINISHED"}
    bpy.context.view_layer.update()
    assert ("Child", "") not in overlay._cache
    (item,) = overlay.ensure(bpy.context)
    assert np.abs(item.positions[20] - (before + [0.0, 0.0, 1.0])).max() < 1e-5


def test_vertex_data_leaves_out_frames_not_computed(scene, overlay):
    child = parented_object("XYZ")
    select_only(child)
    show(scene, 5, 5, 90)
    (item,) = overlay.ensure(bpy.context)
    item.positions[3] = np.nan
    colours = {"before": (0, 0, 1, 1), "after": (1, 0, 0, 1), "key": (1, 1, 1, 1), "hover": (1, 1, 0, 1),
               "current": (0, 1, 0, 1)}
    data = overlay.vertex_data(item, 90.0, colours, speed=False)
    assert len(data["segments"]) == 2 * 8 and len(data["ticks"]) == 10
    assert len(data["keys"]) == 1 and np.array_equal(data["current"], item.positions[5:6].astype(np.float32))
    assert np.allclose(data["colours"][0], [0, 0, 1, 0.6]) and np.allclose(data["colours"][-1], [1, 0, 0, 1])
    fast = overlay.vertex_data(item, 90.0, colours, speed=True)
    assert fast["colours"].shape == (16, 4) and np.all(fast["colours"][:, 3] == 1)
