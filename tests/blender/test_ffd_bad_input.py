"""The FFD operators on bad input: a clear message, and nothing changed."""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from test_ffd_modifier import (
    cage_of, cloud, editing_a_moved_cage, evaluated, mesh_object, modifier_of, move_cage, original,
)


def _unchanged(names: set[str]) -> None:
    assert {obj.name for obj in bpy.data.objects} == names
    assert all(not obj.modifiers for obj in bpy.data.objects)


def test_an_object_without_points_is_refused(keyrig, scene, run) -> None:
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.select_set(True)
    result, message = run("ffd_add")
    assert result == {"CANCELLED"} and "'Camera' is a camera, which has no points to deform" in message
    _unchanged({"Camera"})


def test_objects_without_points_beside_a_mesh_are_skipped_and_counted(keyrig, scene, run) -> None:
    empty = bpy.data.objects.new("Empty", None)
    scene.collection.objects.link(empty)
    empty.select_set(True)
    mesh_object("Blob", cloud())
    result, message = run("ffd_add")
    assert result == {"FINISHED"} and "skipped 1 object the FFD cannot deform" in message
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
    assert run("ffd_add", resolution=(3, 3, 3), padding=0.0)[0] == {"FINISHED"}
    cage = original(cage_of(keyrig, obj))
    thickness = np.ptp(cage[:, 2])
    assert thickness == pytest.approx(0.02, rel=1e-5)  # 1% of the plane's size, 2
    assert np.abs(evaluated(obj) - grid).max() <= 1e-6
    move_cage(cage_of(keyrig, obj), seed=1)
    assert np.isfinite(evaluated(obj)).all()


@pytest.mark.parametrize("resolution", [(14, 3, 3), (3, 3, 65)])
def test_more_than_13_points_per_axis_are_refused(keyrig, scene, run, resolution) -> None:
    mesh_object("Blob", cloud())
    result, message = run("ffd_add", resolution=resolution)
    # Refused with the reason, not clamped to 13 by the property without a word.
    assert result == {"CANCELLED"} and message.startswith(
        f"Resolution {resolution} is refused: at most 13 control points per axis. The modifier's cost grows "
        "with the control points: 2197 at 13³ already evaluate about 10× slower than Blender's Lattice")
    _unchanged({"Blob"})


@pytest.mark.parametrize("operator", ["ffd_add", "ffd_set_resolution"])
def test_the_deprecated_divisions_are_degrees_and_say_so(keyrig, scene, run, monkeypatch, operator) -> None:
    obj = mesh_object("Blob", cloud())
    if operator == "ffd_set_resolution":
        assert run("ffd_add", resolution=(2, 2, 2))[0] == {"FINISHED"}
    # What the redo panel re-runs with: the properties as execute() leaves them.
    operator_type = getattr(keyrig.ffd_operators, f"KEYRIG_OT_{operator}")
    execute, left = operator_type.execute, {}

    def recording(self, context: bpy.types.Context) -> set[str]:
        result = execute(self, context)
        left.update(resolution=tuple(self.resolution), divisions=self.properties.is_property_set("divisions"))
        return result

    monkeypatch.setattr(operator_type, "execute", recording)
    result, message = run(operator, divisions=(1, 2, 3), target="Blob")
    monkeypatch.undo()
    assert left == {"resolution": (2, 3, 4), "divisions": False}
    # Degrees (1, 2, 3) are 2×3×4 control points, as if resolution=(2, 3, 4) were passed.
    assert result == {"FINISHED"} and "2×3×4" in message
    assert message.endswith("; divisions is deprecated: pass resolution, control points per axis")
    assert len(cage_of(keyrig, obj).data.vertices) == 2 * 3 * 4
    divisions = getattr(bpy.ops.keyrig, operator).get_rna_type().properties["divisions"]
    assert divisions.is_hidden and divisions.is_skip_save
    # Refusals speak points whatever the script passed.
    result, message = run(operator, divisions=(13, 1, 1), target="Blob")
    assert result == {"CANCELLED"} and message.startswith("Resolution (14, 2, 2) is refused: at most 13 control points")


@pytest.mark.parametrize("operator", ["ffd_add", "ffd_set_resolution"])
def test_divisions_and_resolution_together_are_refused(keyrig, scene, run, operator) -> None:
    obj = mesh_object("Blob", cloud())
    if operator == "ffd_set_resolution":
        assert run("ffd_add", resolution=(2, 2, 2))[0] == {"FINISHED"}
    before = [(each.name, len(each.modifiers), len(each.data.vertices)) for each in bpy.data.objects]
    result, message = run(operator, divisions=(2, 2, 2), resolution=(2, 2, 2), target=obj.name)
    assert result == {"CANCELLED"} and message == (
        "Pass resolution (control points per axis) or the deprecated divisions (degrees), not both; "
        "nothing was changed")
    assert [(each.name, len(each.modifiers), len(each.data.vertices)) for each in bpy.data.objects] == before


def test_large_cages_are_allowed_with_a_note_on_cost(keyrig, scene, run) -> None:
    mesh_object("Blob", cloud())
    result, message = run("ffd_add", resolution=(8, 8, 8))
    assert result == {"FINISHED"} and "512 control points evaluate slower" in message


def test_a_deleted_cage_makes_the_modifier_a_no_op_and_the_panel_warn(keyrig, scene, run) -> None:
    from test_ffd_ui import draw_panel

    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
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
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    cage = cage_of(keyrig, obj)
    cage.name = "Something Else"
    move_cage(cage, seed=3)
    assert np.abs(evaluated(obj) - original(obj)).max() > 1e-3
    assert run("ffd_reset", target="Blob")[0] == {"FINISHED"}
    assert np.abs(evaluated(obj) - original(obj)).max() <= 1e-6


def test_a_cage_with_lost_vertices_is_reported(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    cage = cage_of(keyrig, obj)
    cage.data.vertices.add(1)
    result, message = run("ffd_set_resolution", resolution=(4, 4, 4), target="Blob")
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
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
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
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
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
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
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


def _keyrig_group(kind: str) -> bpy.types.NodeTree:
    (group,) = [tree for tree in bpy.data.node_groups if tree.get("keyrig_ffd", {}).get("kind") == kind]
    return group


def _remove_the_layer_group() -> None:
    bpy.data.node_groups.remove(_keyrig_group("layer"))


def _delete_a_node_in_the_row_group() -> None:
    row = _keyrig_group("row")
    row.nodes.remove(next(node for node in row.nodes if node.bl_idname == "GeometryNodeSampleIndex"))


def _swap_the_sum_group_for_a_users_own() -> None:
    own = bpy.data.node_groups.new("My Sum", "GeometryNodeTree")
    for node in _keyrig_group("modifier").nodes:
        if node.type == "GROUP" and node.node_tree == _keyrig_group("sum"):
            node.node_tree = own


BROKEN_GROUPS = {
    "nested group removed": _remove_the_layer_group,
    "node deleted inside": _delete_a_node_in_the_row_group,
    "nested group swapped": _swap_the_sum_group_for_a_users_own,
}


def _deforms_like_the_core(keyrig, obj: bpy.types.Object, seed: int) -> None:
    from test_ffd_modifier import box_size, reference

    moved = move_cage(cage_of(keyrig, obj), seed=seed)
    error = np.abs(evaluated(obj) - reference(keyrig, obj, (2, 2, 2), "BERNSTEIN", moved)).max()
    assert error <= 1e-5 * box_size(keyrig, obj, (2, 2, 2), "BERNSTEIN"), (obj.name, error)


@pytest.mark.parametrize("fault", BROKEN_GROUPS)
def test_a_broken_node_group_is_rebuilt_not_reused(keyrig, scene, run, fault) -> None:
    from test_ffd_ui import draw_panel

    first = mesh_object("First", cloud())
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    broken = modifier_of(first).node_group.name
    BROKEN_GROUPS[fault]()
    labels = " ".join(draw_panel(keyrig).calls["label"])
    assert f"its node group '{broken}' is broken" in labels, labels
    # Baking now would bake no deformation and delete the rig: refused.
    result, message = run("ffd_apply", target="First")
    assert result == {"CANCELLED"} and "is broken" in message and modifier_of(first), message
    second = mesh_object("Second", cloud(seed=1))
    result, message = run("ffd_add", resolution=(3, 3, 3), target="Second")
    assert result == {"FINISHED"}, message
    # Both the new FFD and the one that ran the broken group now deform, on one sound group.
    for seed, obj in enumerate((second, first)):
        _deforms_like_the_core(keyrig, obj, seed)
    assert modifier_of(first).node_group == modifier_of(second).node_group
    assert f"rebuilt the broken node group '{broken}'" in message and "for the FFD of 'First'" in message, message


def test_a_renamed_nested_group_is_still_reused(keyrig, scene, run) -> None:
    first = mesh_object("First", cloud())
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    _keyrig_group("layer").name = "Renamed by a user"
    groups = set(bpy.data.node_groups)
    second = mesh_object("Second", cloud(seed=1))
    result, message = run("ffd_add", resolution=(3, 3, 3), target="Second")
    assert result == {"FINISHED"} and "rebuilt" not in message
    assert set(bpy.data.node_groups) == groups
    for seed, obj in enumerate((first, second)):
        _deforms_like_the_core(keyrig, obj, seed)


def test_keyrigs_tag_on_a_users_own_group_is_not_trusted(keyrig, scene, run) -> None:
    from test_ffd_ui import draw_panel

    first = mesh_object("First", cloud())
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    tag = modifier_of(first).node_group["keyrig_ffd"].to_dict()
    assert run("ffd_remove", target="First")[0] == {"FINISHED"}
    own = bpy.data.node_groups.new("My Deformer", "GeometryNodeTree")
    own.use_fake_user = True
    own["keyrig_ffd"] = tag
    users = mesh_object("User's", cloud(seed=2))
    users.modifiers.new("Own Nodes", "NODES").node_group = own
    # The user's modifier is not a KeyRig FFD: the panel offers a new FFD, with no traceback.
    assert [idname for idname, *_ in draw_panel(keyrig).calls["operator"]] == ["keyrig.ffd_add"]
    result, message = run("ffd_add", resolution=(3, 3, 3), target="First")
    assert result == {"FINISHED"}, message
    assert modifier_of(first).node_group != own and not own.nodes and own.use_fake_user
    assert users.modifiers["Own Nodes"].node_group == own
    _deforms_like_the_core(keyrig, first, seed=4)


def test_a_group_of_an_older_recipe_is_trusted_as_it_is(keyrig, scene, run) -> None:
    from test_ffd_ui import draw_panel

    first = mesh_object("First", cloud())
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    old = modifier_of(first).node_group
    for tree in bpy.data.node_groups:  # as a file from KeyRig's first recipe has them
        tree["keyrig_ffd"]["recipe"] = 1
        del tree["keyrig_ffd_fingerprint"]
    labels = " ".join(draw_panel(keyrig).calls["label"])
    assert "broken" not in labels, labels
    mesh_object("Second", cloud(seed=1))
    result, message = run("ffd_add", resolution=(3, 3, 3), target="Second")
    assert result == {"FINISHED"} and "rebuilt" not in message, message
    assert modifier_of(first).node_group == old and modifier_of(bpy.data.objects["Second"]).node_group != old
    _deforms_like_the_core(keyrig, first, seed=5)
    assert run("ffd_bake_shape_key", target="First")[0] == {"FINISHED"}


@pytest.mark.parametrize("option", ["padding", "strength"])
def test_a_nan_padding_or_strength_is_refused(keyrig, scene, run, option) -> None:
    mesh_object("Blob", cloud())
    result, message = run("ffd_add", resolution=(3, 3, 3), **{option: float("nan")})
    assert result == {"CANCELLED"} and f"{option.capitalize()} must be a finite number" in message
    _unchanged({"Blob"})


@pytest.mark.parametrize("scale, padding", [(1e30, 0.05), (1.0, 1e20)])
def test_a_cage_beyond_single_precision_is_refused(keyrig, scene, run, scale, padding) -> None:
    # Geometry Nodes' float32 sums of squares overflow past about 1e19: NaN, where this was added.
    mesh_object("Blob", cloud() * scale)
    result, message = run("ffd_add", resolution=(3, 3, 3), padding=padding)
    assert result == {"CANCELLED"} and "The cage around 'Blob' would reach" in message
    assert "beyond ±1e+15" in message
    _unchanged({"Blob"})


def test_coordinates_up_to_1e15_get_an_identity_ffd(keyrig, scene, run) -> None:
    points = cloud() * 1e14
    obj = mesh_object("Blob", points)
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    assert np.abs(evaluated(obj) - points).max() <= 1e-6 * 1e14


def test_a_zero_scale_is_refused_and_warned_about(keyrig, scene, run) -> None:
    from test_ffd_ui import draw_panel

    obj = mesh_object("Blob", cloud())
    obj.scale = (1.0, 0.0, 1.0)
    bpy.context.view_layer.update()
    for orientation in ("LOCAL", "WORLD"):
        result, message = run("ffd_add", resolution=(3, 3, 3), orientation=orientation)
        assert result == {"CANCELLED"} and "'Blob' has a zero scale on some axis" in message
    _unchanged({"Blob"})
    obj.scale = (1.0, 1e-30, 1.0)  # tiny still inverts: the FFD works
    bpy.context.view_layer.update()
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    assert np.abs(evaluated(obj) - original(obj)).max() <= 1e-6
    obj.scale = (0.0, 0.0, 0.0)  # keyed to vanish, say
    bpy.context.view_layer.update()
    bpy.context.view_layer.objects.active = obj
    labels = " ".join(draw_panel(keyrig).calls["label"])
    assert "The FFD cannot deform 'Blob' as shown:" in labels and "zero scale" in labels, labels
    for operator in ("ffd_apply", "ffd_bake_shape_key"):
        result, message = run(operator, target="Blob")
        assert result == {"CANCELLED"} and "zero scale" in message, (operator, message)
    assert run("ffd_reset", target="Blob")[0] == {"FINISHED"}


def _nan_cage_point(cage: bpy.types.Object) -> None:
    points = original(cage)
    points[4] = (np.nan, 0.0, np.inf)
    cage.data.vertices.foreach_set("co", points.astype(np.float32).ravel())
    cage.data.update()


def test_a_cage_point_at_nan_is_refused_until_reset(keyrig, scene, run) -> None:
    from test_ffd_ui import draw_panel

    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    cage = cage_of(keyrig, obj)
    _nan_cage_point(cage)
    before = original(obj)
    bpy.context.view_layer.objects.active = obj
    labels = " ".join(draw_panel(keyrig).calls["label"])
    assert "at NaN or infinity (point 4 first)" in labels, labels
    for operator, options in (("ffd_apply", {}), ("ffd_bake_shape_key", {}),
                              ("ffd_set_resolution", {"resolution": (4, 4, 4)})):
        result, message = run(operator, target="Blob", **options)
        assert result == {"CANCELLED"} and "Reset Cage puts them back at rest" in message, (operator, message)
    np.testing.assert_array_equal(original(obj), before)
    assert obj.data.shape_keys is None and len(original(cage)) == 27
    assert run("ffd_reset", target="Blob")[0] == {"FINISHED"}
    assert np.isfinite(original(cage)).all()
    assert run("ffd_apply", target="Blob")[0] == {"FINISHED"}
    assert np.abs(original(obj) - before).max() <= 1e-6


def test_baking_a_mesh_with_a_vertex_at_nan_is_refused_naming_it(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    points = original(obj)
    points[7, 1] = np.nan
    obj.data.vertices.foreach_set("co", points.astype(np.float32).ravel())
    obj.data.update()
    for operator in ("ffd_apply", "ffd_bake_shape_key"):
        result, message = run(operator, target="Blob")
        assert result == {"CANCELLED"} and "non-finite" in message and "vertex 7" in message, message
    assert obj.data.shape_keys is None and modifier_of(obj) is not None


def test_a_cage_in_edit_mode_is_shown_and_baked(keyrig, scene, run) -> None:
    from test_ffd_ui import draw_panel

    with editing_a_moved_cage(keyrig, run, seed=5) as (obj, shown):
        labels = " ".join(draw_panel(keyrig).calls["label"])
        assert "Blob: 3×3×3 Bernstein" in labels and "cannot" not in labels, labels
        assert run("ffd_bake_shape_key", target="Blob", name="Bent", keep_modifier=True)[0] == {"FINISHED"}
    baked = np.array([point.co for point in obj.data.shape_keys.key_blocks["Bent"].data])
    assert np.abs(baked - shown).max() <= 1e-5
