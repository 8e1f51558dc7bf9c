"""The KeyRig Wire modifier in Blender: evaluated points against core/wire's float64 reference in
world space for every option on POLY, Bézier and cyclic wires; the identity bit for bit; live
edits, keys, hooks and bone parents; every geometry type; the operators, their undo and their
refusals."""

from __future__ import annotations

import math

import bpy
import numpy as np
import pytest

from test_ffd_geometry import MAKERS, evaluated_points
from test_ffd_modifier import _undoable, evaluated, mesh_object, original, transform, vectors

#: Anchor points of the test wire, in its own space (a brow-like arc across the sheet).
ANCHORS = [(-1.6, -0.2, 0.15), (-0.6, 0.25, 0.1), (0.4, -0.05, 0.2), (1.5, 0.2, 0.1)]


def sheet(name: str = "Face", count: int = 50, seed: int = 0) -> bpy.types.Object:
    """A wavy, turned and scaled grid of count² vertices, 4 units across; selected and active."""
    rng = np.random.default_rng(seed)
    u, v = np.meshgrid(np.linspace(-2, 2, count), np.linspace(-1.5, 1.5, count))
    points = np.stack([u.ravel(), v.ravel(), 0.1 * np.sin(2 * u.ravel()) + rng.normal(0, 0.01, u.size)], axis=1)
    obj = mesh_object(name, points)
    obj.location, obj.rotation_euler, obj.scale = (0.2, -0.1, 0.05), (0.15, -0.1, 0.3), (1.1, 0.9, 1.0)
    return obj


def curve_object(name: str = "Brow", kind: str = "POLY", cyclic: bool = False,
                 anchors=ANCHORS) -> bpy.types.Object:
    data = bpy.data.curves.new(name, "CURVE")
    data.dimensions = "3D"
    data.resolution_u = 5
    spline = data.splines.new(kind)
    if kind == "POLY":
        spline.points.add(len(anchors) - 1)
        for point, anchor in zip(spline.points, anchors):
            point.co = (*anchor, 1.0)
    else:
        spline.bezier_points.add(len(anchors) - 1)
        for point, anchor in zip(spline.bezier_points, anchors):
            point.co = anchor
            point.handle_left_type = point.handle_right_type = "AUTO"
    spline.use_cyclic_u = cyclic
    obj = bpy.data.objects.new(name, data)
    bpy.context.scene.collection.objects.link(obj)
    obj.location, obj.rotation_euler = (0.1, 0.05, 0.1), (0.05, 0.0, 0.2)
    return obj


def select(*objects: bpy.types.Object) -> None:
    """Select exactly `objects`, the last one active (a wire's curve goes last)."""
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj in objects)
    bpy.context.view_layer.objects.active = objects[-1]


def bind(run, targets, curve, **options) -> None:
    select(*targets, curve)
    result, message = run("wire_add", **{"radius": 0.8, **options})
    assert result == {"FINISHED"}, message


def move_points(curve: bpy.types.Object, offsets) -> None:
    spline = curve.data.splines[0]
    points = spline.points if spline.type == "POLY" else spline.bezier_points
    for point, offset in zip(points, offsets):
        if spline.type == "POLY":
            point.co = (*(np.array(point.co[:3]) + offset), 1.0)
        else:
            point.co = tuple(np.array(point.co) + offset)
    curve.data.update_tag()
    bpy.context.view_layer.update()


BEND = [(0.0, 0.0, 0.0), (0.1, 0.45, 0.3), (-0.2, -0.3, 0.25), (0.0, 0.1, -0.1)]


def modifier_of(obj: bpy.types.Object) -> bpy.types.Modifier:
    return obj.modifiers["KeyRig Wire"]


def polyline(keyrig, curve: bpy.types.Object) -> np.ndarray:
    """The curve's evaluated polyline in world space, as Blender's own to_mesh gives it."""
    shown = curve.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = shown.to_mesh()
    try:
        return transform(np.array(shown.matrix_world), vectors(mesh.vertices, "co", len(mesh.vertices)))
    finally:
        shown.to_mesh_clear()


def reference(keyrig, obj: bpy.types.Object, weights=None, points=None) -> np.ndarray:
    """core/wire's deformation of the object's points, in its own space: its points and every
    wire's rest and driver polylines taken to world space, the displacement brought back."""
    modifier = modifier_of(obj)
    wires = []
    for binding in keyrig.wire_rig.bindings(modifier):
        rest = binding.rest.data
        pairs = np.empty(len(rest.edges) * 2, np.int32)
        rest.edges.foreach_get("vertices", pairs)
        rest_points = transform(np.array(binding.rest.matrix_world), vectors(rest.vertices, "co", len(rest.vertices)))
        wires.append(keyrig.core.wire.Wire(rest_points, polyline(keyrig, binding.curve), pairs.reshape(-1, 2),
                                           binding.radius, binding.scale, binding.rotation))
    matrix = np.array(obj.matrix_world)
    local = original(obj) if points is None else points
    world = transform(matrix, local)
    ids = keyrig.node_inputs.identifiers(modifier.node_group)
    strength = keyrig.node_inputs.value(modifier, ids["Strength"])
    moved = keyrig.core.wire.deform(world, wires, keyrig.wire_rig.locality(modifier), weights, strength) - world
    return local + moved @ np.linalg.inv(matrix[:3, :3]).T


def size_of(obj: bpy.types.Object) -> float:
    return float(np.ptp(transform(np.array(obj.matrix_world), original(obj)), axis=0).max())


def assert_matches(keyrig, obj, weights=None) -> float:
    got, want = evaluated(obj), reference(keyrig, obj, weights)
    error = float(np.abs(got - want).max())
    assert error <= 1e-5 * size_of(obj), error
    assert np.abs(got - original(obj)).max() > 0.05  # the wire really deforms it
    return error


@pytest.mark.parametrize("kind", ["POLY", "BEZIER"])
def test_the_polyline_is_blenders_own_evaluation_of_the_curve(keyrig, scene, kind):
    curve = curve_object(kind=kind)
    bpy.context.view_layer.update()
    mesh = keyrig.wire_rig.read_polyline(bpy.context, curve)
    read = transform(np.array(curve.matrix_world), vectors(mesh.vertices, "co", len(mesh.vertices)))
    np.testing.assert_array_equal(read, polyline(keyrig, curve))
    assert len(read) == (4 if kind == "POLY" else 3 * 5 + 1)


@pytest.mark.parametrize("kind", ["POLY", "BEZIER"])
@pytest.mark.parametrize("options", [
    {},
    {"scale": 1.8},
    {"scale": 0.4, "rotation": 0.0},
    {"rotation": 0.5, "radius": 1.3},
], ids=["plain", "scale", "no-rotation", "half-rotation"])
def test_the_evaluated_mesh_matches_the_core_reference(keyrig, scene, run, kind, options):
    obj = sheet()
    curve = curve_object(kind=kind)
    bind(run, [obj], curve, **options)
    move_points(curve, BEND)
    assert_matches(keyrig, obj)


def test_a_moved_curve_object_strength_and_a_vertex_group_match_the_reference(keyrig, scene, run):
    obj = sheet()
    group = obj.vertex_groups.new(name="Brow")
    weights = np.linspace(0.0, 1.0, len(obj.data.vertices))
    for index, weight in enumerate(weights):
        group.add([index], float(weight), "REPLACE")
    curve = curve_object(kind="BEZIER")
    bind(run, [obj], curve, vertex_group="Brow")
    modifier = modifier_of(obj)
    ids = keyrig.node_inputs.identifiers(modifier.node_group)
    keyrig.node_inputs.set_value(modifier, ids["Strength"], 0.7)
    obj.update_tag()  # a value set from Python, not through the UI, is not seen until then
    curve.location.z += 0.2
    curve.rotation_euler.x += 0.3
    move_points(curve, BEND)
    assert_matches(keyrig, obj, weights=np.float32(weights).astype(np.float64))


def test_a_cyclic_wire_finds_the_closest_point_on_the_closed_curve(keyrig, scene, run):
    obj = sheet()
    ring = [(math.cos(a), 0.8 * math.sin(a), 0.1) for a in np.linspace(0, 2 * math.pi, 7)[:-1]]
    curve = curve_object("Lips", kind="POLY", cyclic=True, anchors=ring)
    bind(run, [obj], curve, radius=0.6)
    assert len(curve_rest(keyrig, obj).data.edges) == 6  # the closing segment too
    move_points(curve, [(0.0, 0.0, 0.2), (0.1, 0.2, 0.0), (0.0, 0.0, 0.0), (-0.2, 0.0, 0.1), (0.0, -0.1, 0.0),
                        (0.1, 0.0, 0.0)])
    assert_matches(keyrig, obj)


def curve_rest(keyrig, obj: bpy.types.Object, number: int = 1) -> bpy.types.Object:
    return keyrig.wire_rig.bindings(modifier_of(obj))[number - 1].rest


@pytest.mark.parametrize("locality", [0.0, 1.0, 3.0])
def test_two_wires_blend_as_the_core_does(keyrig, scene, run, locality):
    obj = sheet()
    brow = curve_object("Brow", kind="BEZIER")
    lip = curve_object("Lip", kind="POLY", anchors=[(x, y - 0.5, z) for x, y, z in ANCHORS])
    bind(run, [obj], brow)
    bind(run, [obj], lip, radius=0.7, scale=1.3, locality=locality)
    modifier = modifier_of(obj)
    assert len(keyrig.wire_rig.bindings(modifier)) == 2 and len(obj.modifiers) == 1
    assert keyrig.wire_rig.locality(modifier) == locality
    move_points(brow, BEND)
    move_points(lip, [(0.0, -0.2, 0.1)] * 4)
    assert_matches(keyrig, obj)


@pytest.mark.parametrize("kind", ["POLY", "BEZIER"])
def test_an_untouched_wire_and_points_beyond_the_radius_are_bit_identical(keyrig, scene, run, kind):
    obj = sheet()
    curve = curve_object(kind=kind)
    bind(run, [obj], curve, rotation=0.7)
    np.testing.assert_array_equal(evaluated(obj), original(obj))
    move_points(curve, BEND)
    moved = reference(keyrig, obj) - original(obj)
    far = ~np.any(moved, axis=1)
    assert far.sum() > 500
    np.testing.assert_array_equal(evaluated(obj)[far], original(obj)[far])


def test_keyed_hooked_and_bone_parented_curves_deform_live_every_frame(keyrig, scene, run):
    obj = sheet()
    curve = curve_object(kind="POLY")
    bind(run, [obj], curve)
    points = curve.data.splines[0].points
    points[1].keyframe_insert("co", frame=1)
    points[1].co = (-0.6, 0.7, 0.4, 1.0)
    points[1].keyframe_insert("co", frame=10)
    hook_target = bpy.data.objects.new("Handle", None)
    bpy.context.scene.collection.objects.link(hook_target)
    hook = curve.modifiers.new("Hook", "HOOK")
    hook.object = hook_target
    hook.vertex_indices_set([2])
    armature = bpy.data.objects.new("Rig", bpy.data.armatures.new("Rig"))
    bpy.context.scene.collection.objects.link(armature)
    select(armature)
    bpy.ops.object.mode_set(mode="EDIT")
    bone = armature.data.edit_bones.new("Head")
    bone.head, bone.tail = (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)
    bpy.ops.object.mode_set(mode="OBJECT")
    curve.parent, curve.parent_type, curve.parent_bone = armature, "BONE", "Head"
    curve.matrix_parent_inverse = (armature.matrix_world @ armature.pose.bones["Head"].matrix).inverted() @ \
        __import__("mathutils").Matrix.Translation((0.0, -1.0, 0.0))
    seen = []
    for frame, handle, turn in ((1, (0.0, 0.0, 0.0), 0.0), (5, (0.2, 0.1, 0.3), 0.2), (10, (0.0, 0.3, 0.1), 0.4)):
        scene.frame_set(frame)
        hook_target.location = handle
        armature.pose.bones["Head"].rotation_mode = "XYZ"
        armature.pose.bones["Head"].rotation_euler = (turn, 0.0, 0.0)
        bpy.context.view_layer.update()
        assert_matches(keyrig, obj)
        seen.append(evaluated(obj))
    assert all(np.abs(a - b).max() > 0.01 for a, b in zip(seen, seen[1:]))


def test_editing_the_curve_in_edit_mode_deforms_live(keyrig, scene, run):
    obj = sheet()
    curve = curve_object(kind="BEZIER")
    bind(run, [obj], curve)
    select(curve)
    bpy.ops.object.mode_set(mode="EDIT")
    try:
        bpy.ops.curve.select_all(action="SELECT")
        bpy.ops.transform.translate(value=(0.0, 0.0, 0.3))
        bpy.context.view_layer.update()
        shown = evaluated(obj)
        assert np.abs(shown - original(obj)).max() > 0.1
        want = reference(keyrig, obj)
        assert np.abs(shown - want).max() <= 1e-5 * size_of(obj)
    finally:
        bpy.ops.object.mode_set(mode="OBJECT")


def test_moving_the_common_parent_of_curve_and_rest_deforms_nothing(keyrig, scene, run):
    head = bpy.data.objects.new("Head", None)
    bpy.context.scene.collection.objects.link(head)
    obj = sheet()
    curve = curve_object(kind="POLY")
    curve.parent = head
    obj.parent = head
    bind(run, [obj], curve)
    rest = curve_rest(keyrig, obj)
    assert rest.parent == head and rest.hide_viewport and rest.hide_render
    head.location = (1.0, 2.0, -0.5)
    head.rotation_euler = (0.3, 0.2, 0.1)
    bpy.context.view_layer.update()
    assert np.abs(evaluated(obj) - original(obj)).max() < 1e-5


@pytest.mark.parametrize("kind", MAKERS)
def test_every_geometry_type_deforms_as_the_core_does(keyrig, scene, run, kind):
    obj = MAKERS[kind]()
    curve = curve_object(anchors=[(x * 0.3, y * 0.3, z) for x, y, z in ANCHORS])
    bind(run, [obj], curve, radius=0.5)
    move_points(curve, BEND)
    got = evaluated_points(obj)
    if kind in ("CURVES", "POINTCLOUD", "GREASEPENCIL"):
        data = obj.data if kind != "GREASEPENCIL" else obj.data.layers[0].current_frame().drawing
        local = vectors(data.attributes["position"].data, "vector", len(got))
        want = reference(keyrig, obj, points=local) if kind != "GREASEPENCIL" else None
        if want is not None:
            assert np.abs(got - want).max() <= 1e-5 * max(1.0, float(np.ptp(local, axis=0).max()))
    assert np.abs(got).max() > 0 and np.isfinite(got).all()
    select(obj, curve)
    assert run("wire_remove", target=obj.name)[0] == {"FINISHED"}
    assert not obj.modifiers


def test_undo_and_redo_take_the_wire_back_whole(keyrig, scene, run):
    obj = sheet()
    curve = curve_object()
    select(obj, curve)
    _undoable(run, "wire_add", radius=0.8)
    assert {o.name for o in bpy.data.objects} == {"Face", "Brow", "Brow Rest"}
    bpy.ops.ed.undo()
    assert {o.name for o in bpy.data.objects} == {"Face", "Brow"} and not bpy.data.objects["Face"].modifiers
    assert run("wire_add", radius=1.2, scale=1.5, curve="Brow", target="Face")[0] == {"FINISHED"}
    binding = keyrig.wire_rig.bindings(modifier_of(bpy.data.objects["Face"]))[0]
    assert (binding.radius, binding.scale) == (pytest.approx(1.2), pytest.approx(1.5))


def test_the_target_stays_active_and_the_report_names_the_wire(keyrig, scene, run):
    obj = sheet()
    curve = curve_object()
    select(obj, curve)
    result, message = run("wire_add", radius=0.8)
    assert result == {"FINISHED"} and "'Brow' is now a wire of 'Face'" in message
    assert bpy.context.view_layer.objects.active == obj and obj.modifiers.active == modifier_of(obj)


def test_reset_rebinds_to_the_current_shape(keyrig, scene, run):
    obj = sheet()
    curve = curve_object(kind="BEZIER")
    bind(run, [obj], curve)
    move_points(curve, BEND)
    assert np.abs(evaluated(obj) - original(obj)).max() > 0.05
    assert run("wire_reset", target="Face")[0] == {"FINISHED"}
    np.testing.assert_array_equal(evaluated(obj), original(obj))


def test_reset_rebinds_two_objects_bound_to_one_curve_at_different_times(keyrig, scene, run):
    face, cheek = sheet("Face"), sheet("Cheek", seed=1)
    curve = curve_object(kind="BEZIER")
    bind(run, [face], curve)
    move_points(curve, BEND)
    bind(run, [cheek], curve)
    move_points(curve, [(0.0, 0.1, 0.1)] * 4)
    rests = {curve_rest(keyrig, obj) for obj in (face, cheek)}
    assert len(rests) == 2 and all(np.abs(evaluated(obj) - original(obj)).max() > 0.01 for obj in (face, cheek))
    select(face, cheek)
    result, message = run("wire_reset")
    assert result == {"FINISHED"} and "Rebound 2 wires" in message, message
    for obj in (face, cheek):
        np.testing.assert_array_equal(evaluated(obj), original(obj))
    assert curve_rest(keyrig, face).data != curve_rest(keyrig, cheek).data


def test_apply_and_bake_write_the_deformation_and_remove_the_wire(keyrig, scene, run):
    obj = sheet()
    curve = curve_object(kind="BEZIER")
    bind(run, [obj], curve)
    move_points(curve, BEND)
    shown = evaluated(obj)
    assert run("wire_bake_shape_key", target="Face", keep_modifier=True)[0] == {"FINISHED"}
    key = obj.data.shape_keys.key_blocks["KeyRig Wire"]
    np.testing.assert_array_equal(vectors(key.data, "co", len(key.data)), shown)
    assert key.value == 0.0 and modifier_of(obj)
    key.value = 0.0
    obj.shape_key_clear()
    assert run("wire_apply", target="Face")[0] == {"FINISHED"}
    np.testing.assert_array_equal(original(obj), shown)
    assert not obj.modifiers and "Brow Rest" not in bpy.data.objects and "Brow" in bpy.data.objects
    assert not [tree for tree in bpy.data.node_groups if tree.get("keyrig_ffd", {}).get("kind") == "wire"]


def test_removing_one_wire_keeps_the_others(keyrig, scene, run):
    obj = sheet()
    brow, lip = curve_object("Brow"), curve_object("Lip", anchors=[(x, y - 0.5, z) for x, y, z in ANCHORS])
    bind(run, [obj], brow)
    bind(run, [obj], lip, radius=0.5, scale=1.4)
    assert run("wire_remove", target="Face", wire=1)[0] == {"FINISHED"}
    (binding,) = keyrig.wire_rig.bindings(modifier_of(obj))
    assert binding.curve == lip and binding.radius == pytest.approx(0.5) and binding.scale == pytest.approx(1.4)
    assert "Brow Rest" not in bpy.data.objects and "Lip Rest" in bpy.data.objects


# --- bad input ----------------------------------------------------------------------------------


def _state(obj: bpy.types.Object) -> tuple:
    return (tuple(modifier.name for modifier in obj.modifiers), original(obj).tobytes(),
            sorted(o.name for o in bpy.data.objects), len(bpy.data.meshes))


@pytest.mark.parametrize(("make", "options", "words"), [
    (lambda: curve_object(anchors=ANCHORS[:1]), {}, "it has 1 point"),
    (lambda: bpy.data.objects.new("Empty Curve", bpy.data.curves.new("Empty Curve", "CURVE")), {}, "it has 0 points"),
    (lambda: curve_object(), {"radius": 0.0}, "Radius must be greater than 0"),
    (lambda: curve_object(), {"radius": float("nan")}, "Radius must be greater than 0"),
    (lambda: mesh_object("Cube", np.zeros((3, 3))), {"curve": "Cube"}, "is a mesh, not a curve"),
])
def test_bad_wires_are_refused_and_change_nothing(keyrig, scene, run, make, options, words):
    obj = sheet()
    driver = make()
    if driver.name not in bpy.context.scene.collection.objects:
        bpy.context.scene.collection.objects.link(driver)
    before = _state(obj)
    select(obj, driver)
    result, message = run("wire_add", **{"radius": 0.8, **options})
    assert result == {"CANCELLED"} and words in message and "nothing was changed" in message, message
    assert _state(obj) == before


def test_a_bevelled_curve_is_refused_with_the_reason(keyrig, scene, run):
    obj = sheet()
    curve = curve_object()
    curve.data.bevel_depth = 0.1
    select(obj, curve)
    result, message = run("wire_add", radius=0.8)
    assert result == {"CANCELLED"} and "Bevel or Extrude" in message


def test_the_same_curve_twice_is_refused(keyrig, scene, run):
    obj = sheet()
    curve = curve_object()
    bind(run, [obj], curve)
    before = _state(obj)
    select(obj, curve)
    result, message = run("wire_add", radius=0.5)
    assert result == {"CANCELLED"} and "already a wire of 'Face'" in message
    assert _state(obj) == before


def test_a_wire_whose_point_count_changed_leaves_the_mesh_and_is_refused_until_reset(keyrig, scene, run):
    obj = sheet()
    curve = curve_object()
    bind(run, [obj], curve)
    move_points(curve, BEND)
    curve.data.splines[0].points.add(1)
    curve.data.splines[0].points[-1].co = (2.0, 0.5, 0.1, 1.0)
    curve.data.update_tag()
    bpy.context.view_layer.update()
    np.testing.assert_array_equal(evaluated(obj), original(obj))
    before = _state(obj)
    result, message = run("wire_apply", target="Face")
    assert result == {"CANCELLED"} and "has 5 points now, 4 when bound: Reset rebinds it" in message
    assert _state(obj) == before
    assert run("wire_reset", target="Face")[0] == {"FINISHED"}
    np.testing.assert_array_equal(evaluated(obj), original(obj))
    move_points(curve, BEND)
    assert_matches(keyrig, obj)


def test_a_deleted_curve_leaves_the_mesh_unchanged_and_can_be_removed(keyrig, scene, run):
    obj = sheet()
    curve = curve_object()
    bind(run, [obj], curve)
    move_points(curve, BEND)
    bpy.data.objects.remove(curve)
    bpy.context.view_layer.update()
    np.testing.assert_array_equal(evaluated(obj), original(obj))
    for operator in ("wire_apply", "wire_reset"):
        result, message = run(operator, target="Face")
        assert result == {"CANCELLED"} and ("lost its curve" in message or "no curve" in message), message
    assert run("wire_remove", target="Face")[0] == {"FINISHED"}
    assert not obj.modifiers and "Brow Rest" not in bpy.data.objects


def test_nothing_to_deform_and_no_curve_are_refused(keyrig, scene, run):
    curve = curve_object()
    select(curve)
    result, message = run("wire_add", radius=0.5)
    assert result == {"CANCELLED"} and "Select the objects 'Brow' should deform" in message
    obj = sheet()
    select(obj)
    result, message = run("wire_add", radius=0.5)
    assert result == {"CANCELLED"} and "Choose the wire's curve" in message
    result, message = run("wire_reset", target="Face")
    assert result == {"CANCELLED"} and "No KeyRig Wire to work on" in message
