"""Motion trails: the path the keys make, from core.trail's forward kinematics, equals Blender's own
world positions (object ``matrix_world``, pose bone head in world space after ``frame_set``) at
every frame of a 250-frame range, for every rotation mode, through rotated, non-uniformly scaled
and animated parents; chains the keys alone do not give are stepped and still match."""

from __future__ import annotations

import importlib
import random

import bpy
import numpy as np
import pytest

FRAMES = np.arange(1.0, 251.0)
MODES = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "QUATERNION", "AXIS_ANGLE")


@pytest.fixture
def trails(keyrig):
    return importlib.import_module(keyrig.__name__ + ".trails")


def link(obj: bpy.types.Object) -> bpy.types.Object:
    bpy.context.scene.collection.objects.link(obj)
    return obj


def key_randomly(target, rng: random.Random, frames=(1, 37, 90, 151, 212, 250), scale: bool = True) -> None:
    """Key location, rotation (in the target's mode) and scale at ``frames``, each at random."""
    prop = {"QUATERNION": "rotation_quaternion", "AXIS_ANGLE": "rotation_axis_angle"}.get(
        target.rotation_mode, "rotation_euler")
    for frame in frames:
        target.location = [rng.uniform(-2.0, 2.0) for _ in range(3)]
        setattr(target, prop, [rng.uniform(-2.0, 2.0) for _ in range(len(getattr(target, prop)))])
        target.keyframe_insert("location", frame=frame)
        target.keyframe_insert(prop, frame=frame)
        if scale:
            target.scale = [rng.uniform(0.6, 1.6) for _ in range(3)]
            target.keyframe_insert("scale", frame=frame + 5)


def parented_object(mode: str, seed: int = 1) -> bpy.types.Object:
    """An empty in rotation ``mode`` with random keys and delta transforms, under a rotated,
    non-uniformly scaled parent that is itself animated and has a parent inverse."""
    rng = random.Random(seed)
    root = link(bpy.data.objects.new("Root", None))
    root.location, root.rotation_euler, root.scale = (0.5, -1.0, 2.0), (0.2, 0.4, -0.3), (1.0, 2.0, 0.5)
    parent = link(bpy.data.objects.new("Parent", None))
    parent.parent = root
    parent.rotation_mode = "YZX"
    parent.location, parent.rotation_euler, parent.scale = (1.0, 2.0, 3.0), (0.3, -0.5, 1.1), (1.5, 0.7, 2.0)
    parent.matrix_parent_inverse = root.matrix_world.inverted()
    for frame, angles in ((1, (0.3, -0.5, 1.1)), (120, (1.2, 0.4, -0.8)), (250, (-0.4, 2.0, 0.1))):
        parent.rotation_euler = angles
        parent.keyframe_insert("rotation_euler", frame=frame)
    child = link(bpy.data.objects.new("Child", None))
    child.parent = parent
    child.matrix_parent_inverse = parent.matrix_world.inverted()
    child.rotation_mode = mode
    child.delta_location, child.delta_scale = (0.1, 0.2, -0.3), (1.1, 0.9, 1.2)
    if mode == "QUATERNION":
        child.delta_rotation_quaternion = (0.9, 0.1, 0.3, -0.2)
    elif mode != "AXIS_ANGLE":
        child.delta_rotation_euler = (0.2, -0.1, 0.4)
    key_randomly(child, rng)
    return child


def armature_chain(mode: str, seed: int = 2, connected: bool = True) -> bpy.types.Object:
    """A rotated, animated armature object with a 3-bone chain Upper > Lower > Hand in ``mode``,
    every bone keyed at random; Lower is connected to Upper (its location keys play no part)."""
    rng = random.Random(seed)
    armature = link(bpy.data.objects.new("Rig", bpy.data.armatures.new("Rig")))
    armature.rotation_euler, armature.scale = (0.4, 0.1, -0.7), (1.2, 1.2, 1.2)
    bpy.context.view_layer.objects.active = armature
    bpy.ops.object.mode_set(mode="EDIT")
    bones = armature.data.edit_bones
    upper = bones.new("Upper")
    upper.head, upper.tail, upper.roll = (0.0, 0.0, 1.0), (0.3, 0.2, 2.0), 0.4
    lower = bones.new("Lower")
    lower.head, lower.tail, lower.roll = (0.3, 0.2, 2.0), (1.0, 0.5, 2.5), -0.2
    lower.parent, lower.use_connect = upper, connected
    hand = bones.new("Hand")
    hand.head, hand.tail = (1.2, 0.5, 2.6), (1.5, 0.9, 2.7)
    hand.parent = lower
    bpy.ops.object.mode_set(mode="OBJECT")
    for name in ("Upper", "Lower", "Hand"):
        pose_bone = armature.pose.bones[name]
        pose_bone.rotation_mode = mode
        key_randomly(pose_bone, rng)
    for frame, location in ((1, (0.0, 0.0, 0.0)), (100, (1.0, -2.0, 0.5)), (250, (-1.0, 0.5, 2.0))):
        armature.location = location
        armature.keyframe_insert("location", frame=frame)
    armature.keyframe_insert("rotation_euler", frame=1)
    armature.rotation_euler = (1.0, -0.3, 0.2)
    armature.keyframe_insert("rotation_euler", frame=200)
    return armature


def moving_target(prop: str, end: tuple[float, float, float]) -> bpy.types.Object:
    """An empty "Target" whose ``prop`` is keyed from its default at frame 1 to ``end`` at 250."""
    target = link(bpy.data.objects.new("Target", None))
    target.keyframe_insert(prop, frame=1)
    setattr(target, prop, end)
    target.keyframe_insert(prop, frame=250)
    return target


def blender_path(obj: bpy.types.Object, bone: str = "") -> np.ndarray:
    """Blender's own world positions at FRAMES: matrix_world's origin, or the pose bone's head in
    world space, after frame_set."""
    scene = bpy.context.scene
    out = []
    for frame in FRAMES:
        scene.frame_set(int(frame))
        matrix = np.array(obj.matrix_world)
        head = np.array(obj.pose.bones[bone].head) if bone else np.zeros(3)
        out.append(matrix[:3, :3] @ head + matrix[:3, 3])
    return np.array(out)


def assert_same_path(got: np.ndarray, want: np.ndarray) -> None:
    scale = max(1.0, float(np.linalg.norm(np.ptp(want, axis=0))))
    assert got.shape == want.shape
    assert np.abs(got - want).max() <= 1e-5 * scale


def trail_of(trails, obj: bpy.types.Object, bone: str = "") -> tuple[np.ndarray, str]:
    return trails.path(bpy.context.scene, bpy.context.view_layer, obj, bone, FRAMES)


@pytest.mark.parametrize("mode", MODES)
def test_object_path_through_scaled_animated_parents(scene, trails, mode):
    child = parented_object(mode)
    got, stepped = trail_of(trails, child)
    assert stepped == ""
    assert_same_path(got, blender_path(child))


@pytest.mark.parametrize("mode", MODES)
def test_bone_path_in_rotated_animated_armature(scene, trails, mode):
    armature = armature_chain(mode)
    for bone in ("Upper", "Lower", "Hand"):
        got, stepped = trail_of(trails, armature, bone)
        assert stepped == ""
        assert_same_path(got, blender_path(armature, bone))


def test_armature_parented_to_an_object(scene, trails):
    armature = armature_chain("XYZ", connected=False)
    holder = link(bpy.data.objects.new("Holder", None))
    holder.rotation_euler, holder.scale = (0.0, 0.7, 0.3), (2.0, 1.0, 0.5)
    holder.keyframe_insert("rotation_euler", frame=1)
    holder.rotation_euler = (1.0, 0.2, -0.5)
    holder.keyframe_insert("rotation_euler", frame=250)
    armature.parent = holder
    got, stepped = trail_of(trails, armature, "Hand")
    assert stepped == ""
    assert_same_path(got, blender_path(armature, "Hand"))


def test_one_key_and_unkeyed_channels(scene, trails):
    parent = link(bpy.data.objects.new("Parent", None))
    parent.rotation_euler = (0.0, 0.0, 0.8)
    parent.keyframe_insert("rotation_euler", index=2, frame=50)
    child = link(bpy.data.objects.new("Child", None))
    child.parent, child.location = parent, (1.0, 0.0, 0.0)
    child.keyframe_insert("location", index=1, frame=1)
    child.location.y = 3.0
    child.keyframe_insert("location", index=1, frame=200)
    got, stepped = trail_of(trails, child)
    assert stepped == ""
    assert_same_path(got, blender_path(child))


def test_constrained_parent_is_stepped_and_matches(scene, trails):
    child = parented_object("XYZ")
    target = moving_target("location", (3.0, -2.0, 1.0))
    child.parent.constraints.new("COPY_LOCATION").target = target
    got, stepped = trail_of(trails, child)
    assert stepped == "'Parent' has constraints"
    assert_same_path(got, blender_path(child))


def test_child_of_bone_constraint_is_stepped_and_matches(scene, trails):
    armature = armature_chain("QUATERNION")
    target = moving_target("rotation_euler", (0.0, 1.0, 2.0))
    armature.pose.bones["Upper"].constraints.new("CHILD_OF").target = target
    got, stepped = trail_of(trails, armature, "Hand")
    assert stepped == "bone 'Upper' of 'Rig' has constraints"
    assert_same_path(got, blender_path(armature, "Hand"))


@pytest.mark.parametrize("case", ("driver", "modifier", "linear", "nla", "bounce"))
def test_what_the_keys_alone_do_not_give_is_stepped(scene, trails, case):
    child = parented_object("ZXY", seed=5)
    fcurve = next(fcurve for fcurve in every_fcurve(child) if fcurve.data_path == "location" and fcurve.array_index == 0)
    if case == "driver":
        driver = child.driver_add("scale", 1).driver
        driver.expression = "1 + frame / 100"
    elif case == "modifier":
        fcurve.modifiers.new("NOISE")
    elif case == "linear":
        fcurve.extrapolation = "LINEAR"
    elif case == "nla":
        child.animation_data.action_influence = 0.5
    else:
        fcurve.keyframe_points[1].interpolation = "BOUNCE"
    got, stepped = trail_of(trails, child)
    assert stepped
    assert_same_path(got, blender_path(child))


# keyrig.trail_move_key

OFFSET = (0.3, -0.7, 1.1)


def every_fcurve(obj: bpy.types.Object) -> list[bpy.types.FCurve]:
    action = obj.animation_data.action
    if hasattr(action, "fcurves"):
        return list(action.fcurves)
    return [fcurve for layer in action.layers for strip in layer.strips for bag in strip.channelbags
            for fcurve in bag.fcurves]


def every_key(obj: bpy.types.Object) -> dict[tuple[str, int], np.ndarray]:
    """Every F-curve's key frames and values (co) of the object's action, by channel."""
    out = {}
    for fcurve in every_fcurve(obj):
        co = np.empty(2 * len(fcurve.keyframe_points), dtype=np.float32)
        fcurve.keyframe_points.foreach_get("co", co)
        out[fcurve.data_path, fcurve.array_index] = co.reshape(-1, 2)
    return out


def position_at(obj: bpy.types.Object, bone: str, frame: int) -> np.ndarray:
    bpy.context.scene.frame_set(frame)
    matrix = np.array(obj.matrix_world)
    head = np.array(obj.pose.bones[bone].head) if bone else np.zeros(3)
    return matrix[:3, :3] @ head + matrix[:3, 3]


def assert_moved(run, obj: bpy.types.Object, bone: str, frame: int, solved: str = "") -> str:
    """Move the key at ``frame`` by OFFSET; its world position there moves by OFFSET and no other
    key of any channel changes."""
    before_position = position_at(obj, bone, frame)
    before_keys = every_key(obj)
    result, message = run("trail_move_key", object=obj.name, bone=bone, frame=frame, offset=OFFSET)
    assert result == {"FINISHED"}, message
    assert solved in message if solved else "stepping" not in message
    after = position_at(obj, bone, frame)
    scale = max(1.0, float(np.linalg.norm(before_position)))
    assert np.abs(after - (before_position + OFFSET)).max() <= 1e-5 * scale
    location = (f'pose.bones["{bone}"].location' if bone else "location")
    for channel, co in every_key(obj).items():
        old = before_keys[channel]
        assert np.array_equal(co[:, 0], old[:, 0])
        changed = np.flatnonzero(co[:, 1] != old[:, 1])
        if channel[0] == location:
            assert np.all(old[changed, 0] == frame)
        else:
            assert len(changed) == 0, channel
    return message


@pytest.mark.parametrize("mode", MODES)
def test_move_object_key_through_scaled_animated_parents(scene, run, mode):
    child = parented_object(mode)
    assert_moved(run, child, "", 90)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("bone", ("Upper", "Hand"))
def test_move_bone_key_in_rotated_animated_armature(scene, run, mode, bone):
    assert_moved(run, armature_chain(mode), bone, 151)


def test_move_with_constrained_parent_converges(scene, run):
    armature = armature_chain("XYZ")
    target = moving_target("rotation_euler", (0.0, 1.0, 2.0))
    armature.pose.bones["Upper"].constraints.new("CHILD_OF").target = target
    assert_moved(run, armature, "Hand", 90, solved="solved by stepping the depsgraph: bone 'Upper' of 'Rig' has constraints")


def test_move_with_half_constrained_tip_converges(scene, run):
    child = parented_object("QUATERNION")
    target = link(bpy.data.objects.new("Target", None))
    target.location = (4.0, 1.0, -2.0)
    constraint = child.constraints.new("COPY_LOCATION")
    constraint.target, constraint.influence = target, 0.5
    assert_moved(run, child, "", 212, solved="'Child' has constraints")


def refused(run, obj: bpy.types.Object, bone: str, frame: float, expected: str, offset=OFFSET) -> None:
    before = every_key(obj)
    result, message = run("trail_move_key", object=obj.name, bone=bone, frame=frame, offset=offset)
    assert result == {"CANCELLED"}
    assert expected in message and message.endswith("nothing was changed"), message
    after = every_key(obj)
    assert before.keys() == after.keys()
    for channel in before:
        assert before[channel].tobytes() == after[channel].tobytes()


def test_move_refusals_change_nothing(scene, run):
    child = parented_object("XYZ")
    refused(run, child, "", 91, "'Child' has no key at frame 91 on location X, Y, Z")
    child.keyframe_insert("location", index=1, frame=60)
    refused(run, child, "", 60, "no key at frame 60 on location X, Z")
    child.lock_location[2] = True
    refused(run, child, "", 90, "'Child' has its Z location locked")
    child.lock_location[2] = False
    armature = armature_chain("XYZ")
    refused(run, armature, "Lower", 90, "bone 'Lower' is connected to its parent, so it cannot translate")
    refused(run, armature, "Nope", 90, "'Rig' has no bone called 'Nope'")
    refused(run, child, "Hand", 90, "'Child' is not an armature")
    refused(run, child, "", 90, "The offset must be finite", offset=(0.0, float("nan"), 0.0))
    target = link(bpy.data.objects.new("Target", None))
    child.constraints.new("COPY_LOCATION").target = target
    refused(run, child, "", 90, "does not follow its location keys")
    result, message = run("trail_move_key", object="Missing", frame=1, offset=OFFSET)
    assert result == {"CANCELLED"} and "There is no object called 'Missing'" in message


def test_move_refuses_locked_curve_and_linked_action(scene, run, tmp_path, keyrig):
    child = parented_object("XYZ")
    fcurve = next(fcurve for fcurve in every_fcurve(child) if fcurve.data_path == "location" and fcurve.array_index == 1)
    fcurve.lock = True
    refused(run, child, "", 90, "location[1] in")
    fcurve.lock = False
    library = tmp_path / "library.blend"
    bpy.data.libraries.write(str(library), {child.animation_data.action})
    with bpy.data.libraries.load(str(library), link=True) as (source, target):
        target.actions = list(source.actions)
    (linked,) = target.actions
    child.animation_data.action = linked
    if keyrig.anim_data.LAYERED_ACTIONS:
        child.animation_data.action_slot = linked.slots[0]
    refused(run, child, "", 90, "is linked from a library")



# Sliding a trail key in time (Alt+drag in keyrig.trail_edit)


def test_slide_moves_every_transform_key_of_the_frame_and_restores(scene, keyrig):
    trail_keys = importlib.import_module(keyrig.__name__ + ".trail_keys")
    armature = armature_chain("QUATERNION", connected=False)
    before = every_key(armature)
    slide = trail_keys.find_slide("Rig", "Hand", 90.0)
    assert (slide.low, slide.high) == (37.0, 151.0)
    assert sorted({fcurve.data_path for fcurve in slide.fcurves}) == [
        'pose.bones["Hand"].location', 'pose.bones["Hand"].rotation_quaternion']
    assert slide.slide(400.0) == 150.0
    after = every_key(armature)
    for channel, co in after.items():
        old = before[channel]
        if channel[0] in ('pose.bones["Hand"].location', 'pose.bones["Hand"].rotation_quaternion'):
            assert np.array_equal(co[:, 0], np.where(old[:, 0] == 90.0, 150.0, old[:, 0]))
            assert np.array_equal(co[:, 1], old[:, 1])
        else:
            assert np.array_equal(co, old), channel
    slide.restore()
    assert all(every_key(armature)[channel].tobytes() == co.tobytes() for channel, co in before.items())


def test_slide_refusals(scene, keyrig):
    trail_keys = importlib.import_module(keyrig.__name__ + ".trail_keys")
    refusal = importlib.import_module(keyrig.__name__ + ".deform_operators").Refusal
    child = parented_object("XYZ")
    with pytest.raises(refusal, match="'Child' has no transform key at frame 91"):
        trail_keys.find_slide("Child", "", 91.0)
    child.keyframe_insert("location", frame=89)
    child.keyframe_insert("location", frame=91)
    with pytest.raises(refusal, match="has no free frame between its neighbours"):
        trail_keys.find_slide("Child", "", 90.0)


# A curve KeyRig interpolated stays that spline when its key moves.


def handles_of(obj: bpy.types.Object, channel: tuple[str, int]) -> np.ndarray:
    fcurve = next(fcurve for fcurve in every_fcurve(obj) if (fcurve.data_path, fcurve.array_index) == channel)
    out = np.empty(2 * len(fcurve.keyframe_points), dtype=np.float32)
    fcurve.keyframe_points.foreach_get("handle_right", out)
    return out.reshape(-1, 2)


@pytest.mark.parametrize("mode", ("NATURAL", "CATMULL_ROM"))
def test_an_interpolated_curve_is_planned_again_in_its_mode(scene, run, keyrig, mode):
    child = parented_object("XYZ")
    child.select_set(True)
    bpy.context.view_layer.objects.active = child
    assert run("interpolate", mode=mode, scope="OBJECTS", tension=0.0)[0] == {"FINISHED"}
    assert_moved(run, child, "", 151)
    interpolation = keyrig.core.interpolation
    for axis in range(3):
        fcurve = next(fcurve for fcurve in every_fcurve(child) if (fcurve.data_path, fcurve.array_index) == ("location", axis))
        keys = keyrig.anim_data.read_keys(fcurve)
        keys.select[:] = True
        want = interpolation.plan(mode, keys, interpolation.Options()).keys
        # The moved key's neighbours have new handles: the curve is the spline through the new keys.
        assert np.allclose(keys.handle_right, want.handle_right, atol=1e-5)
        assert np.allclose(keys.handle_left, want.handle_left, atol=1e-5)


def test_a_curve_edited_since_keeps_its_handles(scene, run):
    child = parented_object("XYZ")
    child.select_set(True)
    bpy.context.view_layer.objects.active = child
    assert run("interpolate", mode="NATURAL", scope="OBJECTS")[0] == {"FINISHED"}
    fcurve = next(fcurve for fcurve in every_fcurve(child) if (fcurve.data_path, fcurve.array_index) == ("location", 0))
    point = fcurve.keyframe_points[0]
    point.handle_left_type = point.handle_right_type = "FREE"
    point.handle_right.y += 0.5  # a hand edit: no longer NATURAL's spline
    before = handles_of(child, ("location", 0))
    assert_moved(run, child, "", 151)
    after = handles_of(child, ("location", 0))
    untouched = np.flatnonzero(np.abs(every_key(child)["location", 0][:, 0] - 151.0) > 0.5)
    # Not planned again: the edited handle stays, and so do the others (to Blender's own
    # realigning of ALIGNED handles in update()).
    assert np.array_equal(after[0], before[0])
    assert np.allclose(after[untouched], before[untouched], rtol=1e-6, atol=1e-6)
