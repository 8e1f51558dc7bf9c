"""One cage over many objects, custom boxes and the outside policies, in Blender: the evaluated
meshes against the core's float64 reference in world space, the shared cage against per-object
cages with the same box, PyGeM's stored result through Add FFD's custom box, what moving the cage
or a target does, and what Reset, Set Resolution, Apply and Remove do to a shared cage."""

from __future__ import annotations

import json
import math
from pathlib import Path

import bpy
import mathutils
import numpy as np
import pytest

from test_ffd_modifier import (
    BASES,
    cloud,
    evaluated,
    frame,
    mesh_object,
    modifier_of,
    move_cage,
    original,
    reference,
    transform,
    vectors,
)

PYGEM = Path(__file__).resolve().parents[1] / "core" / "data" / "pygem"


def three_objects() -> list[bpy.types.Object]:
    """Three selected meshes, turned, scaled and placed apart; the last one is active."""
    placements = [((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 1.0, 1.0)),
                  ((3.0, 0.5, -0.2), (0.3, 0.0, 0.8), (1.0, 2.0, 0.5)),
                  ((1.0, -3.0, 1.0), (0.0, -0.4, 0.0), (0.7, 0.7, 0.7))]
    objects = []
    for index, (location, rotation, scale) in enumerate(placements):
        obj = mesh_object(f"Part{index}", cloud(200, seed=index))
        obj.location, obj.rotation_euler, obj.scale = location, rotation, scale
        objects.append(obj)
    bpy.context.view_layer.update()
    return objects


def cage_of(obj: bpy.types.Object, keyrig) -> bpy.types.Object:
    modifier = modifier_of(obj)
    ids = keyrig.node_inputs.identifiers(modifier.node_group)
    return keyrig.node_inputs.value(modifier, ids["Cage"])


def world_reference(keyrig, obj, degrees, basis, outside="CLAMP", falloff=0.0) -> np.ndarray:
    """The core's FFD of the object's vertices in world space: the cage's frame and points taken
    to the world through the cage's matrix, the vertices through the object's."""
    cage = cage_of(obj, keyrig)
    to_world = np.array(cage.matrix_world)
    lattice = frame(keyrig, obj, degrees, basis)
    world_lattice = keyrig.ffd_operators.into(to_world, lattice)
    rest = vectors(cage.data.attributes["keyrig_rest"].data, "vector", len(cage.data.vertices))
    moved = evaluated(cage)  # its shape keys, hooks and Armature modifier included
    points = transform(to_world, lattice.rest_points() + moved - rest)
    vertices = transform(np.array(obj.matrix_world), original(obj))
    return keyrig.core.ffd.deform(world_lattice, points, vertices, outside, falloff)


def world_evaluated(obj: bpy.types.Object) -> np.ndarray:
    return transform(np.array(obj.matrix_world), evaluated(obj))


def scale_of(keyrig, obj, degrees) -> float:
    cage = cage_of(obj, keyrig)
    lattice = keyrig.ffd_operators.into(np.array(cage.matrix_world), frame(keyrig, obj, degrees, "BERNSTEIN"))
    return float(np.linalg.norm(lattice.axes, axis=1).max())


def shared_rig(run, keyrig) -> tuple[list[bpy.types.Object], bpy.types.Object]:
    """three_objects() on one shared 3×3×3 cage: (the objects, the cage)."""
    objects = three_objects()
    assert run("ffd_add", resolution=(3, 3, 3), shared=True)[0] == {"FINISHED"}
    return objects, cage_of(objects[0], keyrig)


@pytest.mark.parametrize("orientation", ["LOCAL", "WORLD"])
def test_a_shared_cage_deforms_every_object_as_the_core_does_in_world_space(keyrig, scene, run, orientation):
    objects = three_objects()
    degrees = (3, 2, 2)
    result, message = run("ffd_add", resolution=[d + 1 for d in degrees], shared=True, orientation=orientation)
    assert result == {"FINISHED"}, message
    assert "3 objects on the shared cage" in message
    cages = {cage_of(obj, keyrig) for obj in objects}
    assert len(cages) == 1
    cage = cages.pop()
    assert cage.parent is None and bpy.context.active_object == cage
    # The box holds every object's vertices, in world space.
    world = keyrig.ffd_operators.into(np.array(cage.matrix_world), frame(keyrig, objects[0], degrees, "BERNSTEIN"))
    for obj in objects:
        stu = keyrig.core.ffd.local_coordinates(world, transform(np.array(obj.matrix_world), original(obj)))
        assert np.all((stu > -1e-6) & (stu < 1 + 1e-6))
    if orientation == "LOCAL":  # turned as the active object is
        axes = world.axes / np.linalg.norm(world.axes, axis=1)[:, None]
        active = np.array(objects[-1].matrix_world)[:3, :3]
        np.testing.assert_allclose(axes, (active / np.linalg.norm(active, axis=0)).T, atol=1e-6)
    move_cage(cage, seed=7)
    for obj in objects:
        error = np.abs(world_evaluated(obj) - world_reference(keyrig, obj, degrees, "BERNSTEIN")).max()
        assert error <= 1e-5 * scale_of(keyrig, obj, degrees), (obj.name, error)


def test_the_shared_cage_gives_what_a_per_object_cage_with_the_same_box_gives(keyrig, scene, run):
    objects = three_objects()
    degrees = (2, 3, 2)
    assert run("ffd_add", resolution=[d + 1 for d in degrees], shared=True)[0] == {"FINISHED"}
    cage = cage_of(objects[0], keyrig)
    moved = move_cage(cage, seed=8)
    to_world = np.array(cage.matrix_world)
    world_lattice = keyrig.ffd_operators.into(to_world, frame(keyrig, objects[0], degrees, "BERNSTEIN"))
    box_origin, box_size, box_rotation = keyrig.core.ffd.box_of(world_lattice)
    for obj in objects:
        twin = mesh_object(f"{obj.name} twin", original(obj))
        twin.matrix_world = obj.matrix_world
        bpy.context.view_layer.update()
        result, message = run("ffd_add", target=twin.name, resolution=[d + 1 for d in degrees], fit="CUSTOM",
                              orientation="WORLD", box_origin=box_origin, box_size=box_size,
                              box_rotation=box_rotation)
        assert result == {"FINISHED"}, message
        own = cage_of(twin, keyrig)
        assert own.parent == twin
        # The same control points in world space, in the twin's space.
        own.data.vertices.foreach_set("co", transform(np.linalg.inv(np.array(twin.matrix_world)),
                                                      transform(to_world, moved)).astype(np.float32).ravel())
        own.data.update()
        difference = np.abs(world_evaluated(twin) - world_evaluated(obj)).max()
        assert difference <= 1e-5 * float(box_size.max()), (obj.name, difference)
        assert np.abs(world_evaluated(obj) - transform(np.array(obj.matrix_world), original(obj))).max() > 1e-2


def test_moving_the_cage_carries_the_box_and_moving_a_target_moves_it_through_the_box(keyrig, scene, run):
    objects = three_objects()
    degrees = (2, 2, 2)
    assert run("ffd_add", resolution=(3, 3, 3), shared=True)[0] == {"FINISHED"}
    cage = cage_of(objects[0], keyrig)
    # An untouched cage anywhere is exactly the identity.
    cage.location += mathutils.Vector((0.4, -0.3, 0.2))
    cage.rotation_euler = (0.2, 0.1, -0.3)
    bpy.context.view_layer.update()
    for obj in objects:
        assert evaluated(obj).tobytes() == original(obj).tobytes()
    move_cage(cage, seed=9)
    shown = [world_evaluated(obj) for obj in objects]
    # The cage moved: its deformation goes with it (the reference reads the cage's new matrix).
    cage.location += mathutils.Vector((0.5, 0.0, 0.0))
    bpy.context.view_layer.update()
    for obj, before in zip(objects, shown):
        now = world_evaluated(obj)
        assert np.abs(now - before).max() > 1e-3
        assert np.abs(now - world_reference(keyrig, obj, degrees, "BERNSTEIN")).max() <= 1e-5 * scale_of(keyrig, obj, degrees)
    # A target moved: it is deformed by the part of the box it is now in.
    objects[1].location.z += 0.3
    bpy.context.view_layer.update()
    error = np.abs(world_evaluated(objects[1]) - world_reference(keyrig, objects[1], degrees, "BERNSTEIN")).max()
    assert error <= 1e-5 * scale_of(keyrig, objects[1], degrees)


def test_removing_targets_keeps_the_cage_until_the_last_and_a_deleted_cage_is_the_identity(keyrig, scene, run):
    objects, cage = shared_rig(run, keyrig)
    move_cage(cage, seed=10)
    result, message = run("ffd_remove", target=objects[0].name)
    assert result == {"FINISHED"} and "cage" not in message.split("'Part0'")[-1]
    assert cage.name in bpy.data.objects and not keyrig.ffd_rig.ffd_modifiers(objects[0])
    assert {obj for obj, _ in keyrig.ffd_rig.targets_of_cage(cage)} == set(objects[1:])
    name = cage.name
    bpy.data.objects.remove(cage)
    for obj in objects[1:]:
        assert evaluated(obj).tobytes() == original(obj).tobytes()
    result, message = run("ffd_remove", target=objects[1].name)
    assert result == {"FINISHED"}
    assert name not in bpy.data.objects


def test_the_last_target_takes_the_cage_with_it(keyrig, scene, run):
    objects = three_objects()
    assert run("ffd_add", resolution=(2, 2, 2), shared=True)[0] == {"FINISHED"}
    name = cage_of(objects[0], keyrig).name
    for obj in objects[:2]:
        assert run("ffd_remove", target=obj.name)[0] == {"FINISHED"}
        assert name in bpy.data.objects
    result, message = run("ffd_remove", target=objects[2].name)
    assert result == {"FINISHED"} and name in message
    assert name not in bpy.data.objects


def test_a_selected_shared_cage_stands_for_all_its_targets(keyrig, scene, run):
    objects, cage = shared_rig(run, keyrig)
    rest = vectors(cage.data.vertices, "co", len(cage.data.vertices))
    move_cage(cage, seed=11)
    result, message = run("ffd_reset", target=cage.name)
    assert result == {"FINISHED"}
    np.testing.assert_array_equal(vectors(cage.data.vertices, "co", len(cage.data.vertices)), rest)
    move_cage(cage, seed=11)
    before = [world_evaluated(obj) for obj in objects]
    result, message = run("ffd_set_resolution", target=cage.name, resolution=(4, 4, 5))
    assert result == {"FINISHED"}, message
    assert len(cage.data.vertices) == 80
    for obj, shown in zip(objects, before):
        assert keyrig.ffd_rig.Rig.of(obj, modifier_of(obj)).lattice.shape == (4, 4, 5)
        np.testing.assert_allclose(world_evaluated(obj), shown, rtol=0, atol=1e-4)
    name = cage.name
    result, message = run("ffd_apply", target=name)
    assert result == {"FINISHED"}, message
    for obj, shown in zip(objects, before):
        assert not obj.modifiers
        np.testing.assert_allclose(transform(np.array(obj.matrix_world), original(obj)), shown, rtol=0, atol=1e-4)
    assert name not in bpy.data.objects


def test_set_resolution_on_one_target_resizes_the_cage_for_every_target(keyrig, scene, run):
    objects, cage = shared_rig(run, keyrig)
    move_cage(cage, seed=12)
    before = [world_evaluated(obj) for obj in objects]
    result, message = run("ffd_set_resolution", target=objects[0].name, resolution=(4, 3, 3))
    assert result == {"FINISHED"}, message
    assert "3 objects" in message
    for obj, shown in zip(objects, before):
        assert keyrig.ffd_rig.Rig.of(obj, modifier_of(obj)).cage_problem() is None
        np.testing.assert_allclose(world_evaluated(obj), shown, rtol=0, atol=1e-4)


def test_applying_one_target_keeps_the_others_on_the_cage(keyrig, scene, run):
    objects, cage = shared_rig(run, keyrig)
    move_cage(cage, seed=13)
    shown = world_evaluated(objects[1])
    assert run("ffd_apply", target=objects[1].name)[0] == {"FINISHED"}
    np.testing.assert_allclose(transform(np.array(objects[1].matrix_world), original(objects[1])), shown,
                               rtol=0, atol=1e-5)
    assert cage.name in bpy.data.objects
    assert {obj for obj, _ in keyrig.ffd_rig.targets_of_cage(cage)} == {objects[0], objects[2]}


def test_a_hundred_targets_share_one_cage(keyrig, scene, run):
    objects = []
    for index in range(100):
        obj = mesh_object(f"Bit{index:03}", cloud(20, seed=index) * 0.2)
        obj.location = (index % 10, index // 10, 0.0)
        objects.append(obj)
    for obj in objects:
        obj.select_set(True)
    bpy.context.view_layer.update()
    result, message = run("ffd_add", resolution=(3, 3, 2), shared=True)
    assert result == {"FINISHED"}, message
    cage = cage_of(objects[0], keyrig)
    assert len(keyrig.ffd_rig.targets_of_cage(cage)) == 100
    move_cage(cage, seed=14, scale=0.5)
    for obj in objects[::17]:
        error = np.abs(world_evaluated(obj) - world_reference(keyrig, obj, (2, 2, 1), "BERNSTEIN")).max()
        assert error <= 1e-5 * scale_of(keyrig, obj, (2, 2, 1))
    assert run("ffd_remove", target=objects[50].name)[0] == {"FINISHED"}
    assert len(keyrig.ffd_rig.targets_of_cage(cage)) == 99


# --- cages that move with the rig -----------------------------------------------------------


def armature(name: str = "Rig") -> tuple[bpy.types.Object, str]:
    """An armature with one bone "Cage" from (0, 0, 0) to (0, 0, 1), in Object Mode."""
    data = bpy.data.armatures.new(name)
    rig = bpy.data.objects.new(name, data)
    bpy.context.scene.collection.objects.link(rig)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="EDIT")
    bone = data.edit_bones.new("Cage")
    bone.head, bone.tail = (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)
    bpy.ops.object.mode_set(mode="OBJECT")
    return rig, "Cage"


def key_pose(rig: bpy.types.Object, frames: dict[int, dict]) -> None:
    """Key the bone's location and scale at each frame."""
    bone = rig.pose.bones["Cage"]
    for frame_number, pose in frames.items():
        bone.location = pose.get("location", (0.0, 0.0, 0.0))
        bone.scale = pose.get("scale", (1.0, 1.0, 1.0))
        bone.keyframe_insert("location", frame=frame_number)
        bone.keyframe_insert("scale", frame=frame_number)


FRAMES = {1: {}, 12: {"location": (0.3, -0.2, 0.5), "scale": (1.4, 1.0, 0.6)},
          24: {"location": (-0.4, 0.1, 0.0), "scale": (0.7, 1.2, 1.1)}}


def check_playback(keyrig, objects, degrees, frames=(1, 6, 12, 18, 24)) -> list[np.ndarray]:
    """At each frame, every object against the world reference; returns the shapes seen."""
    shapes = []
    for frame_number in frames:
        bpy.context.scene.frame_set(frame_number)
        for obj in objects:
            shown = world_evaluated(obj)
            error = np.abs(shown - world_reference(keyrig, obj, degrees, "BERNSTEIN")).max()
            assert error <= 1e-5 * scale_of(keyrig, obj, degrees), (frame_number, obj.name, error)
            shapes.append(shown)
    return shapes


def test_a_deformed_cage_parented_to_a_bone_carries_its_deformation_along(keyrig, scene, run):
    objects, cage = shared_rig(run, keyrig)
    move_cage(cage, seed=20)
    rig, bone = armature()
    matrix = cage.matrix_world.copy()
    cage.parent, cage.parent_type, cage.parent_bone = rig, "BONE", bone
    cage.matrix_world = matrix
    key_pose(rig, FRAMES)
    shapes = check_playback(keyrig, objects, (2, 2, 2))
    assert np.abs(shapes[0] - shapes[6]).max() > 1e-2  # it did move objects[0] between frames


def test_a_cage_squashed_by_an_armature_modifier_squashes_every_target(keyrig, scene, run):
    objects, cage = shared_rig(run, keyrig)
    rig, bone = armature()
    group = cage.vertex_groups.new(name=bone)
    group.add(list(range(len(cage.data.vertices))), 1.0, "REPLACE")
    modifier = cage.modifiers.new("Armature", "ARMATURE")
    modifier.object = rig
    key_pose(rig, FRAMES)
    shapes = check_playback(keyrig, objects, (2, 2, 2))
    assert np.abs(shapes[0] - shapes[6]).max() > 1e-2


def test_hooks_and_shape_keys_on_the_cage_deform_the_targets(keyrig, scene, run):
    objects, cage = shared_rig(run, keyrig)
    handle = bpy.data.objects.new("Handle", None)
    bpy.context.scene.collection.objects.link(handle)
    handle.location = transform(np.array(cage.matrix_world), original(cage))[0]
    hook = cage.modifiers.new("Hook", "HOOK")
    hook.object = handle
    hook.vertex_indices_set([0, 1])
    bpy.context.view_layer.update()
    hook.matrix_inverse = handle.matrix_world.inverted()
    for frame_number, offset in ((1, 0.0), (24, 0.6)):
        handle.location.x += offset
        handle.keyframe_insert("location", frame=frame_number)
    cage.shape_key_add(name="Basis", from_mix=False)
    key = cage.shape_key_add(name="Bulge", from_mix=False)
    points = vectors(cage.data.vertices, "co", len(cage.data.vertices))
    key.data.foreach_set("co", (points + [0.0, 0.0, 0.3]).astype(np.float32).ravel())
    for frame_number, value in ((1, 0.0), (12, 1.0), (24, 0.5)):
        key.value = value
        key.keyframe_insert("value", frame=frame_number)
    shapes = check_playback(keyrig, objects, (2, 2, 2))
    assert np.abs(shapes[0] - shapes[3]).max() > 1e-2


# --- custom boxes -------------------------------------------------------------------------------


def test_a_custom_box_in_the_objects_space_is_box_lattice(keyrig, scene, run):
    obj = mesh_object("Blob", cloud())
    obj.rotation_euler = (0.3, 0.0, 0.5)
    box = dict(box_origin=(-1.5, -2.5, 0.0), box_size=(3.5, 4.0, 2.0), box_rotation=(0.1, -0.2, 0.3))
    result, message = run("ffd_add", resolution=(3, 4, 3), fit="CUSTOM", orientation="LOCAL", **box)
    assert result == {"FINISHED"}, message
    lattice = frame(keyrig, obj, (2, 3, 2), "BERNSTEIN")
    expected = keyrig.core.ffd.box_lattice(*box.values(), (2, 3, 2))
    np.testing.assert_allclose(lattice.origin, expected.origin, rtol=0, atol=1e-6)
    np.testing.assert_allclose(lattice.axes, expected.axes, rtol=0, atol=1e-6)
    moved = move_cage(cage_of(obj, keyrig), seed=15)
    error = np.abs(evaluated(obj) - reference(keyrig, obj, (2, 3, 2), "BERNSTEIN", moved)).max()
    assert error <= 1e-5 * 4.0


def pygem_case():
    """PyGeM's sphere test (tests/core/test_ffd_pygem.py has its conventions): the points, the
    stored result, the box with PyGeM's rotation as a Blender 'XYZ' Euler, and the displacement of
    each control point."""
    parameters = json.loads((PYGEM / "parameters_test_ffd_sphere.json").read_text())
    x, y, z = (math.radians(angle) for angle in parameters["rotation_angle_degrees"])
    # PyGeM's rotation is Rx(x)·Ry(y)·Rz(z); mathutils gives its 'XYZ' Euler (Rz·Ry·Rx) directly.
    rotation = (mathutils.Matrix.Rotation(x, 3, "X") @ mathutils.Matrix.Rotation(y, 3, "Y")
                @ mathutils.Matrix.Rotation(z, 3, "Z"))
    euler = tuple(rotation.to_euler("XYZ"))
    size = np.array(parameters["box_length"])
    counts = parameters["n_control_points"]
    mu = np.zeros((*counts, 3))
    for weight in parameters["mu"]:
        mu[(*weight["index"], "xyz".index(weight["axis"]))] = weight["value"]
    displacement = (mu.reshape(-1, 3) * size) @ np.array(rotation).T
    box = dict(box_origin=parameters["box_origin"], box_size=size.tolist(), box_rotation=euler)
    return (np.load(PYGEM / "meshpoints_sphere_orig.npy"), np.load(PYGEM / "meshpoints_sphere_mod.npy"),
            counts, box, displacement)


def test_add_ffd_with_a_custom_rotated_box_reproduces_pygems_stored_result(keyrig, scene, run):
    points, expected, counts, box, displacement = pygem_case()
    obj = mesh_object("Sphere", points)
    result, message = run("ffd_add", resolution=counts, fit="CUSTOM", orientation="WORLD", outside="UNTOUCHED", **box)
    assert result == {"FINISHED"}, message
    cage = cage_of(obj, keyrig)
    # The user's move: each control point dragged by PyGeM's displacement.
    rest = vectors(cage.data.vertices, "co", len(cage.data.vertices))
    cage.data.vertices.foreach_set("co", (rest + displacement).astype(np.float32).ravel())
    cage.data.update()
    shown = evaluated(obj)
    size = float(np.ptp(points, axis=0).max())
    assert np.abs(shown - expected).max() <= 1e-5 * size
    stored = original(obj)
    unmoved = np.linalg.norm(expected - points, axis=1) < 1e-9
    assert 1000 < unmoved.sum() < len(points) - 1000
    assert shown[unmoved].tobytes() == stored[unmoved].tobytes()


# --- outside the box ------------------------------------------------------------------------


@pytest.mark.parametrize("basis", BASES)
@pytest.mark.parametrize("outside, falloff", [("UNTOUCHED", 0.0), ("FALLOFF", 0.6)])
def test_untouched_and_falloff_match_the_core(keyrig, scene, run, basis, outside, falloff):
    inside = cloud()
    obj = mesh_object("Blob", inside)
    degrees = (3, 2, 3)
    result, message = run("ffd_add", resolution=[d + 1 for d in degrees], basis=basis, padding=0.0,
                          outside=outside, falloff=falloff)
    assert result == {"FINISHED"}, message
    spread = np.vstack([inside, inside * 1.6 + 0.2, inside - 0.7])
    obj.data.vertices.add(len(spread) - len(inside))
    obj.data.vertices.foreach_set("co", spread.astype(np.float32).ravel())
    obj.data.update()
    moved = move_cage(cage_of(obj, keyrig), seed=16, scale=0.2)
    expected = reference(keyrig, obj, degrees, basis, moved, outside, falloff)
    shown = evaluated(obj)
    size = float(np.linalg.norm(frame(keyrig, obj, degrees, basis).axes, axis=1).max())
    assert np.abs(shown - expected).max() <= 1e-5 * size
    stored = original(obj)
    lattice = frame(keyrig, obj, degrees, basis)
    stu = keyrig.core.ffd.local_coordinates(lattice, stored)
    gap = np.linalg.norm((stu - np.clip(stu, 0, 1)) @ lattice.axes, axis=1)
    still = gap > (falloff + 1e-3 if outside == "FALLOFF" else 1e-3 * size)
    assert still.sum() > 100
    assert shown[still].tobytes() == stored[still].tobytes()
    fading = (gap > 1e-3) & (gap < falloff - 1e-3)
    if outside == "FALLOFF":
        assert np.all(np.linalg.norm(shown[fading] - stored[fading], axis=1) > 0)


def test_the_outside_policy_reads_back_from_the_modifier(keyrig, scene, run):
    for index, (outside, falloff) in enumerate([("CLAMP", 0.0), ("EXTRAPOLATE", 0.0), ("UNTOUCHED", 0.0),
                                                ("FALLOFF", 0.25)]):
        obj = mesh_object(f"Blob{index}", cloud())
        assert run("ffd_add", target=obj.name, outside=outside, falloff=falloff)[0] == {"FINISHED"}
        assert keyrig.ffd_rig.outside_of(modifier_of(obj)) == (outside, falloff)


# --- refusals -------------------------------------------------------------------------------


def snapshot() -> tuple:
    return (sorted(obj.name for obj in bpy.data.objects), sorted(mesh.name for mesh in bpy.data.meshes),
            sorted((obj.name, modifier.name) for obj in bpy.data.objects for modifier in obj.modifiers))


BAD_OPTIONS = {
    "zero-size box": (dict(fit="CUSTOM", box_size=(1.0, 0.0, 1.0)), "box_size must be > 0 on every axis"),
    "NaN box": (dict(fit="CUSTOM", box_origin=(0.0, math.nan, 0.0)), "box_origin must be finite"),
    "NaN rotation": (dict(fit="CUSTOM", box_rotation=(0.0, 0.0, math.nan)), "box_rotation must be finite"),
    "negative falloff": (dict(outside="FALLOFF", falloff=-0.5), "Falloff must be a distance >= 0"),
    "zero falloff": (dict(outside="FALLOFF", falloff=0.0), "Falloff must be > 0"),
    "NaN falloff": (dict(outside="FALLOFF", falloff=math.nan), "Falloff must be a finite number"),
}


@pytest.mark.parametrize("options, words", BAD_OPTIONS.values(), ids=list(BAD_OPTIONS))
@pytest.mark.parametrize("shared", [False, True])
def test_bad_boxes_and_falloffs_are_refused_changing_nothing(keyrig, scene, run, options, words, shared):
    three_objects()
    before = snapshot()
    result, message = run("ffd_add", shared=shared, **options)
    assert result == {"CANCELLED"}
    assert words in message and "nothing was changed" in message
    assert snapshot() == before


def test_a_shared_cage_over_objects_of_two_scenes_is_refused(keyrig, scene, run):
    here = mesh_object("Here", cloud())
    other = bpy.data.scenes.new("Other")
    there = bpy.data.objects.new("There", bpy.data.meshes.new("There"))
    there.data.vertices.add(1)
    other.collection.objects.link(there)
    before = snapshot()
    with bpy.context.temp_override(selected_objects=[here, there], active_object=here):
        result, message = run("ffd_add", shared=True)
    assert result == {"CANCELLED"}
    assert "'There' is not in the scene 'Scene'" in message
    assert snapshot() == before


def test_a_shared_cage_over_a_linked_object_is_refused(keyrig, scene, run, tmp_path):
    from test_ffd_bad_input import _linked_source

    linked = _linked_source(tmp_path)
    local = mesh_object("Local", cloud())
    before = snapshot()
    with bpy.context.temp_override(selected_objects=[local, linked], active_object=local):
        result, message = run("ffd_add", shared=True)
    assert result == {"CANCELLED"} and "'Source' is linked from" in message
    assert snapshot() == before


def test_a_deleted_target_leaves_the_others_on_the_cage(keyrig, scene, run):
    objects, cage = shared_rig(run, keyrig)
    name = cage.name
    move_cage(cage, seed=17)
    bpy.data.objects.remove(objects[0])
    survivors = objects[1:]
    assert {obj for obj, _ in keyrig.ffd_rig.targets_of_cage(cage)} == set(survivors)
    for obj in survivors:
        error = np.abs(world_evaluated(obj) - world_reference(keyrig, obj, (2, 2, 2), "BERNSTEIN")).max()
        assert error <= 1e-5 * scale_of(keyrig, obj, (2, 2, 2))
    result, message = run("ffd_remove", target=name)
    assert result == {"FINISHED"} and "Part1" in message and "Part2" in message
    assert name not in bpy.data.objects


def test_bake_on_a_shared_cage_keys_every_target_and_keeps_the_cage_if_asked(keyrig, scene, run):
    objects, cage = shared_rig(run, keyrig)
    move_cage(cage, seed=18)
    shown = [evaluated(obj) for obj in objects]
    result, message = run("ffd_bake_shape_key", target=cage.name, name="Squash", keep_modifier=True)
    assert result == {"FINISHED"}, message
    for obj, positions in zip(objects, shown):
        key = obj.data.shape_keys.key_blocks["Squash"]
        np.testing.assert_array_equal(vectors(key.points, "co", len(key.points)), positions)
        assert key.value == 0.0 and modifier_of(obj)
    assert len(keyrig.ffd_rig.targets_of_cage(cage)) == 3
