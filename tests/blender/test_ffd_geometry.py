"""The FFD on every geometry type Geometry Nodes deforms, on each Blender that has the type: the
evaluated points against the core's float64 reference (the points as evaluated with the FFD off,
deformed by the core), Apply where Blender allows it, and clear refusals elsewhere.

The types are those this Blender offers: Grease Pencil v3 from 4.3 (4.2 has the legacy kind, whose
refusal is tested instead)."""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from test_ffd_modifier import cloud, modifier_of, move_cage, reference
from test_ffd_shared import cage_of



def _positions(data) -> np.ndarray:
    attribute = data.attributes["position"]
    values = np.empty(len(attribute.data) * 3, dtype=np.float32)
    attribute.data.foreach_get("vector", values)
    return values.reshape(-1, 3).astype(np.float64)


def _set_positions(data, points: np.ndarray) -> None:
    data.attributes["position"].data.foreach_set("vector", np.asarray(points, np.float32).ravel())
    if hasattr(data, "update_tag"):
        data.update_tag()


def _link(obj: bpy.types.Object) -> bpy.types.Object:
    bpy.context.scene.collection.objects.link(obj)
    for other in bpy.context.view_layer.objects:
        other.select_set(False)
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    return obj


def make_curves() -> bpy.types.Object:
    curves = bpy.data.hair_curves.new("Hair")
    curves.add_curves([20] * 10)
    _set_positions(curves, cloud(186, seed=1)[:200])
    return _link(bpy.data.objects.new("Hair", curves))


def make_point_cloud() -> bpy.types.Object:
    points = cloud(386, seed=2)
    cloud_data = bpy.data.pointclouds.new("Points")
    if hasattr(cloud_data, "resize"):  # 5.2 and on
        cloud_data.resize(len(points))
        obj = _link(bpy.data.objects.new("Points", cloud_data))
    else:  # before 5.2 a point cloud can only be grown by an operator
        bpy.data.pointclouds.remove(cloud_data)
        experimental = bpy.context.preferences.experimental
        if hasattr(experimental, "use_new_point_cloud_type"):  # the add operator's poll wants it
            experimental.use_new_point_cloud_type = True
        operators = dir(bpy.ops.object)
        add = bpy.ops.object.pointcloud_random_add if "pointcloud_random_add" in operators else bpy.ops.object.pointcloud_add
        add()
        obj = bpy.context.active_object
        points = cloud(len(obj.data.points) - 14, seed=2)
    _set_positions(obj.data, points)
    return obj


def make_curve() -> bpy.types.Object:
    data = bpy.data.curves.new("Wire", type="CURVE")
    data.dimensions = "3D"
    points = cloud(30, seed=3)
    poly = data.splines.new("POLY")
    poly.points.add(len(points) - 1)
    poly.points.foreach_set("co", np.hstack([points, np.ones((len(points), 1))]).astype(np.float32).ravel())
    bezier = data.splines.new("BEZIER")
    bezier.bezier_points.add(4)
    anchors = cloud(0, seed=4)[:5]
    for point, anchor in zip(bezier.bezier_points, anchors):
        point.handle_left_type = point.handle_right_type = "FREE"
        point.co, point.handle_left, point.handle_right = anchor, anchor - 0.1, anchor + 0.1
    return _link(bpy.data.objects.new("Wire", data))


def make_text() -> bpy.types.Object:
    data = bpy.data.curves.new("Title", type="FONT")
    data.body = "KeyRig"
    obj = _link(bpy.data.objects.new("Title", data))
    bpy.context.view_layer.update()
    return obj


def _grease_pencils():
    return bpy.data.grease_pencils_v3 if hasattr(bpy.data, "grease_pencils_v3") else bpy.data.grease_pencils


def make_grease_pencil() -> bpy.types.Object:
    data = _grease_pencils().new("Sketch")
    drawing = data.layers.new("Lines").frames.new(1).drawing
    drawing.add_strokes([25, 25])
    _set_positions(drawing, cloud(36, seed=5))
    return _link(bpy.data.objects.new("Sketch", data))


MAKERS = {"CURVES": make_curves, "POINTCLOUD": make_point_cloud, "CURVE": make_curve, "FONT": make_text}
if hasattr(bpy.types, "GreasePencilDrawing"):  # Grease Pencil v3 (4.3 and on); 4.2 has the legacy kind
    MAKERS["GREASEPENCIL"] = make_grease_pencil


def evaluated_points(obj: bpy.types.Object) -> np.ndarray:
    """The points the modifier moved, as evaluated: the attribute of Curves, point clouds and the
    current drawing; a curve's or text's evaluated geometry (from 4.5), or on 4.2 a converted
    Curves copy of a curve and the evaluated mesh of a text."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    shown = obj.evaluated_get(depsgraph)
    if obj.type in ("CURVES", "POINTCLOUD", "MESH"):
        return _positions(shown.data)
    if obj.type == "GREASEPENCIL":
        return _positions(shown.data.layers[0].current_frame().drawing)
    if hasattr(shown, "evaluated_geometry"):
        geometry = shown.evaluated_geometry()  # kept alive while it is read
        return _positions(geometry.curves if geometry.curves is not None else geometry.mesh)
    if obj.type == "FONT":
        mesh = shown.to_mesh()
        try:
            return _positions(mesh)
        finally:
            shown.to_mesh_clear()
    before = set(bpy.data.objects)
    selected = [other for other in bpy.context.view_layer.objects if other.select_get()]
    active = bpy.context.view_layer.objects.active
    for other in selected:
        other.select_set(False)
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj  # 4.2's convert polls the view layer's active object
    bpy.ops.object.convert(target="CURVES", keep_original=True)
    (copy,) = set(bpy.data.objects) - before
    for other in bpy.context.view_layer.objects:
        other.select_set(other in selected)
    bpy.context.view_layer.objects.active = active
    try:
        return _positions(copy.data)
    finally:
        data = copy.data
        bpy.data.objects.remove(copy)
        bpy.data.hair_curves.remove(data)


@pytest.mark.parametrize("kind", MAKERS)
def test_every_geometry_type_deforms_as_the_core_does(keyrig, scene, run, kind):
    obj = MAKERS[kind]()
    before = evaluated_points(obj)
    result, message = run("ffd_add", resolution=(3, 3, 2))
    assert result == {"FINISHED"}, message
    assert obj.type == kind and modifier_of(obj)
    moved = move_cage(cage_of(obj, keyrig), seed=6, scale=0.2)
    shown = evaluated_points(obj)
    assert shown.shape == before.shape
    expected = reference(keyrig, obj, (2, 2, 1), "BERNSTEIN", moved, points=before)
    size = float(np.ptp(before, axis=0).max())
    assert np.abs(shown - expected).max() <= 1e-5 * size
    assert np.abs(shown - before).max() > 1e-2 * size


def under_a_moved_cage(keyrig, run, kind: str, seed: int) -> bpy.types.Object:
    """A new object of `kind` with a 3×3×3 FFD whose cage is moved."""
    obj = MAKERS[kind]()
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    move_cage(cage_of(obj, keyrig), seed=seed)
    return obj


@pytest.mark.parametrize("kind", ["CURVES", "POINTCLOUD"])
def test_apply_writes_the_deformed_points_into_curves_and_point_clouds(keyrig, scene, run, kind):
    obj = under_a_moved_cage(keyrig, run, kind, seed=7)
    shown = evaluated_points(obj)
    result, message = run("ffd_apply", target=obj.name)
    assert result == {"FINISHED"}, message
    assert not obj.modifiers
    np.testing.assert_array_equal(_positions(obj.data), shown)


def _snapshot(obj: bpy.types.Object) -> tuple:
    return (sorted(o.name for o in bpy.data.objects), [m.name for m in obj.modifiers],
            evaluated_points(obj).tobytes())


@pytest.mark.parametrize("kind", [kind for kind in ("CURVE", "FONT", "GREASEPENCIL") if kind in MAKERS])
def test_apply_refuses_types_blender_cannot_apply_to_and_changes_nothing(keyrig, scene, run, kind):
    obj = under_a_moved_cage(keyrig, run, kind, seed=8)
    before = _snapshot(obj)
    result, message = run("ffd_apply", target=obj.name)
    assert result == {"CANCELLED"} and "nothing was changed" in message
    words = "current frame only" if kind == "GREASEPENCIL" else "convert it to a mesh"
    assert words in message
    assert _snapshot(obj) == before


@pytest.mark.parametrize("kind", ["CURVES", "POINTCLOUD"])
def test_bake_to_shape_key_refuses_types_without_shape_keys(keyrig, scene, run, kind):
    obj = under_a_moved_cage(keyrig, run, kind, seed=9)
    before = _snapshot(obj)
    result, message = run("ffd_bake_shape_key", target=obj.name)
    assert result == {"CANCELLED"} and "has no shape keys: use Apply instead" in message
    assert _snapshot(obj) == before


def test_a_curve_converted_to_a_mesh_keeps_its_shape_and_leaves_its_cage_without_targets(keyrig, scene, run):
    obj = make_curve()
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    cage = cage_of(obj, keyrig)
    move_cage(cage, seed=9)
    for other in bpy.context.view_layer.objects:
        other.select_set(other == obj)
    bpy.context.view_layer.objects.active = obj  # 4.2's convert polls the view layer's active object
    assert bpy.ops.object.convert(target="MESH") == {"FINISHED"}
    converted = bpy.data.objects["Wire"]
    assert converted.type == "MESH" and not keyrig.ffd_rig.ffd_modifiers(converted)
    assert keyrig.ffd_rig.targets_of_cage(cage) == []
    result, message = run("ffd_reset", target=cage.name)
    assert result == {"CANCELLED"} and f"No KeyRig FFD to work on ('{cage.name}')" in message
    # The converted mesh takes a new FFD like any other.
    assert run("ffd_add", target=converted.name)[0] == {"FINISHED"}


def test_a_surface_is_refused_with_the_reason(keyrig, scene, run):
    bpy.ops.surface.primitive_nurbs_surface_surface_add()
    surface = bpy.context.active_object
    result, message = run("ffd_add")
    assert result == {"CANCELLED"}
    assert (f"'{surface.name}' is a surface, which Blender {bpy.app.version_string} cannot give a Geometry Nodes "
            "modifier") in message
    assert not surface.modifiers


def test_a_legacy_grease_pencil_is_refused_naming_the_version(keyrig, scene, run):
    data = bpy.data.grease_pencils.new("Old")
    stroke = data.layers.new("Lines").frames.new(1).strokes.new()
    stroke.points.add(3)
    obj = _link(bpy.data.objects.new("Old", data))
    result, message = run("ffd_add")
    assert result == {"CANCELLED"}
    assert "'Old' is a legacy Grease Pencil, which Geometry Nodes cannot deform in Blender 4.2" in message
    assert not obj.modifiers


# Legacy Grease Pencil data can be made only where it is the Grease Pencil (before 4.3; 4.5 keeps
# its types beside grease_pencils_v3, but cannot make one).
if not hasattr(bpy.types, "GPencilStroke") or hasattr(bpy.data, "grease_pencils_v3"):
    del test_a_legacy_grease_pencil_is_refused_naming_the_version
