"""The FFD operators on bad input: a clear message, and nothing changed."""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from test_ffd_modifier import cage_of, cloud, evaluated, mesh_object, modifier_of, move_cage, original


def _unchanged(names: set[str]) -> None:
    assert {obj.name for obj in bpy.data.objects} == names
    assert all(not obj.modifiers for obj in bpy.data.objects)


def test_a_non_mesh_object_is_refused(keyrig, scene, run) -> None:
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.select_set(True)
    result, message = run("ffd_add")
    assert result == {"CANCELLED"} and "'Camera' is a camera, not a mesh" in message
    _unchanged({"Camera"})


def test_non_meshes_beside_a_mesh_are_skipped_and_counted(keyrig, scene, run) -> None:
    empty = bpy.data.objects.new("Empty", None)
    scene.collection.objects.link(empty)
    empty.select_set(True)
    mesh_object("Blob", cloud())
    result, message = run("ffd_add")
    assert result == {"FINISHED"} and "skipped 1 object that are not meshes" in message
    assert not empty.modifiers and modifier_of(bpy.data.objects["Blob"])


def test_an_empty_mesh_is_refused(keyrig, scene, run) -> None:
    mesh_object("Nothing", np.empty((0, 3)))
    result, message = run("ffd_add")
    assert result == {"CANCELLED"} and "'Nothing' has no vertices" in message
    _unchanged({"Nothing"})


def test_nan_coordinates_are_refused_naming_the_vertex(keyrig, scene, run) -> None:
    points = cloud()
    points[5] = np.nan
    mesh_object("Broken", points)
    result, message = run("ffd_add")
    assert result == {"CANCELLED"} and "non-finite" in message and "vertex 5" in message
    _unchanged({"Broken"})


def test_a_flat_selection_gets_a_minimum_thickness(keyrig, scene, run) -> None:
    grid = np.array([[x, y, 0.0] for x in np.linspace(-1, 1, 5) for y in np.linspace(-1, 1, 5)])
    obj = mesh_object("Plane", grid)
    assert run("ffd_add", divisions=(2, 2, 2), padding=0.0)[0] == {"FINISHED"}
    cage = original(cage_of(keyrig, obj))
    thickness = np.ptp(cage[:, 2])
    assert thickness == pytest.approx(0.02, rel=1e-5)  # 1% of the plane's size, 2
    assert np.abs(evaluated(obj) - grid).max() <= 1e-6
    move_cage(cage_of(keyrig, obj), seed=1)
    assert np.isfinite(evaluated(obj)).all()


@pytest.mark.parametrize("divisions", [(13, 2, 2), (2, 2, 64)])
def test_degrees_above_12_are_refused(keyrig, scene, run, divisions) -> None:
    mesh_object("Blob", cloud())
    result, message = run("ffd_add", divisions=divisions)
    assert result == {"CANCELLED"} and "at most 12 per axis" in message
    _unchanged({"Blob"})


def test_large_cages_are_allowed_with_a_note_on_cost(keyrig, scene, run) -> None:
    mesh_object("Blob", cloud())
    result, message = run("ffd_add", divisions=(7, 7, 7))
    assert result == {"FINISHED"} and "512 control points evaluate slower" in message


def test_a_deleted_cage_makes_the_modifier_a_no_op_and_the_panel_warn(keyrig, scene, run) -> None:
    from test_ffd_ui import draw_panel

    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", divisions=(2, 2, 2))[0] == {"FINISHED"}
    move_cage(cage_of(keyrig, obj), seed=2)
    bpy.data.objects.remove(cage_of(keyrig, obj))
    bpy.context.view_layer.objects.active = obj
    assert np.abs(evaluated(obj) - original(obj)).max() == 0.0
    labels = " ".join(draw_panel(keyrig).calls["label"])
    assert "cage is missing" in labels
    for operator in ("ffd_apply", "ffd_reset", "ffd_set_resolution", "ffd_bake_shape_key"):
        result, message = run(operator, target="Blob")
        assert result == {"CANCELLED"} and "cage" in message, operator
    assert run("ffd_remove", target="Blob")[0] == {"FINISHED"} and not obj.modifiers


def test_a_renamed_cage_keeps_working(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", divisions=(2, 2, 2))[0] == {"FINISHED"}
    cage = cage_of(keyrig, obj)
    cage.name = "Something Else"
    move_cage(cage, seed=3)
    assert np.abs(evaluated(obj) - original(obj)).max() > 1e-3
    assert run("ffd_reset", target="Blob")[0] == {"FINISHED"}
    assert np.abs(evaluated(obj) - original(obj)).max() <= 1e-6


def test_a_cage_with_lost_vertices_is_reported(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", divisions=(2, 2, 2))[0] == {"FINISHED"}
    cage = cage_of(keyrig, obj)
    cage.data.vertices.add(1)
    result, message = run("ffd_set_resolution", divisions=(3, 3, 3), target="Blob")
    assert result == {"CANCELLED"} and "28 vertices, not the 27 control points" in message


def test_edit_mode_is_refused(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    bpy.ops.object.mode_set(mode="EDIT")
    try:
        result, message = run("ffd_add")
        assert result == {"CANCELLED"} and "'Blob' is in Edit Mode" in message
    finally:
        bpy.ops.object.mode_set(mode="OBJECT")
    assert not obj.modifiers and len(bpy.data.objects) == 1


def _linked_source(tmp_path) -> bpy.types.Object:
    """A fresh file whose scene holds the object "Source", linked from a library written first."""
    mesh_object("Source", cloud())
    library = tmp_path / "library.blend"
    bpy.data.libraries.write(str(library), {bpy.data.objects["Source"]})
    bpy.ops.wm.read_homefile(use_empty=True)
    with bpy.data.libraries.load(str(library), link=True) as (source, target):
        target.objects = ["Source"]
    (linked,) = target.objects
    bpy.context.scene.collection.objects.link(linked)
    return linked


def test_a_linked_object_is_refused(keyrig, scene, run, tmp_path) -> None:
    linked = _linked_source(tmp_path)
    result, message = run("ffd_add", target="Source")
    assert result == {"CANCELLED"} and "is linked from" in message
    assert not linked.modifiers and len(bpy.data.objects) == 1


def test_an_override_gets_an_ffd_but_its_linked_mesh_is_not_baked(keyrig, scene, run, tmp_path) -> None:
    override = _linked_source(tmp_path).override_create(remap_local_usages=True)
    assert run("ffd_add", target=override.name)[0] == {"FINISHED"}
    move_cage(cage_of(keyrig, override), seed=4)
    before = original(override)
    result, message = run("ffd_apply", target=override.name)
    assert result == {"CANCELLED"} and "from a library" in message
    np.testing.assert_array_equal(original(override), before)
    assert modifier_of(override)


def test_a_shared_mesh_is_applied_once_per_object(keyrig, scene, run) -> None:
    first = mesh_object("First", cloud())
    second = bpy.data.objects.new("Second", first.data)
    scene.collection.objects.link(second)
    second.location = (5.0, 0.0, 0.0)
    second.select_set(True)
    rest = original(first)
    assert run("ffd_add", divisions=(2, 2, 2))[0] == {"FINISHED"}
    for obj in (first, second):
        move_cage(cage_of(keyrig, obj), seed=len(obj.name))
    shown = {obj.name: evaluated(obj) for obj in (first, second)}
    for obj in (first, second):
        obj.select_set(True)
    result, message = run("ffd_apply")
    assert result == {"FINISHED"} and "its own copy of the shared mesh" in message
    assert first.data != second.data
    for obj in (first, second):
        np.testing.assert_allclose(original(obj), shown[obj.name], rtol=0, atol=1e-6)
        assert np.abs(original(obj) - rest).max() > 1e-3  # deformed once, by its own cage


def test_applying_a_mesh_with_shape_keys_is_refused(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    obj.shape_key_add(name="Basis")
    assert run("ffd_add", divisions=(2, 2, 2))[0] == {"FINISHED"}
    result, message = run("ffd_apply", target="Blob")
    assert result == {"CANCELLED"} and "Bake to Shape Key" in message
    assert modifier_of(obj)


def test_no_ffd_to_work_on_is_reported(keyrig, scene, run) -> None:
    mesh_object("Blob", cloud())
    for operator in ("ffd_reset", "ffd_apply", "ffd_remove", "ffd_set_resolution", "ffd_bake_shape_key"):
        result, message = run(operator)
        assert result == {"CANCELLED"} and "No KeyRig FFD to work on ('Blob')" in message, operator
    result, message = run("ffd_reset", target="Nobody")
    assert result == {"CANCELLED"} and "no object called 'Nobody'" in message


def _convert_to_curve(cage: bpy.types.Object) -> None:
    with bpy.context.temp_override(active_object=cage, object=cage, selected_objects=[cage],
                                   selected_editable_objects=[cage]):
        assert bpy.ops.object.convert(target="CURVE") == {"FINISHED"}


def _delete_a_point(cage: bpy.types.Object) -> None:
    import bmesh

    mesh = bmesh.new()
    mesh.from_mesh(cage.data)
    mesh.verts.ensure_lookup_table()
    bmesh.ops.delete(mesh, geom=[mesh.verts[-1]], context="VERTS")
    mesh.to_mesh(cage.data)
    mesh.free()
    cage.data.update()


def _remove_rest(cage: bpy.types.Object) -> None:
    cage.data.attributes.remove(cage.data.attributes["keyrig_rest"])
    cage.data.update()


UNUSABLE_CAGES = {
    # fault: (how the cage is broken, what the panel says)
    "curve": (_convert_to_curve, "its cage 'Blob FFD Cage' is not a mesh"),
    "lost point": (_delete_a_point, "its cage 'Blob FFD Cage' has 26 vertices, not the 27 control points"),
    "no rest": (_remove_rest, "its cage 'Blob FFD Cage' has no keyrig_rest attribute"),
}


@pytest.mark.parametrize("fault", UNUSABLE_CAGES)
def test_an_unusable_cage_leaves_the_mesh_unchanged_and_the_panel_says_why(keyrig, scene, run, fault) -> None:
    from test_ffd_ui import draw_panel

    breaking, reason = UNUSABLE_CAGES[fault]
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", divisions=(2, 2, 2))[0] == {"FINISHED"}
    cage = cage_of(keyrig, obj)
    move_cage(cage, seed=13)
    assert np.abs(evaluated(obj) - original(obj)).max() > 1e-3  # a working cage does move it
    breaking(cage)
    bpy.context.view_layer.update()
    # The node tree itself passes the mesh through, bit for bit: no Python runs at evaluation.
    np.testing.assert_array_equal(evaluated(obj), original(obj))
    bpy.context.view_layer.objects.active = obj
    labels = " ".join(draw_panel(keyrig).calls["label"])
    assert "The FFD leaves 'Blob' unchanged:" in labels and reason in labels, labels
    for operator in ("ffd_apply", "ffd_reset", "ffd_set_resolution", "ffd_bake_shape_key"):
        result, message = run(operator, target="Blob")
        assert result == {"CANCELLED"} and reason in message, (operator, message)

