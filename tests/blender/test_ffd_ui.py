"""The FFD panel of the 3D Viewport's KeyRig tab, checked against Blender's RNA."""

from __future__ import annotations

from types import SimpleNamespace

import bpy
import numpy as np
import pytest

from recording_layout import RecordingLayout, menu_entry
from test_ffd_modifier import cage_of, cloud, evaluated, mesh_object, modifier_of, move_cage, original


def draw_panel(keyrig) -> RecordingLayout:
    layout = RecordingLayout()
    keyrig.ffd_ui.KEYRIG_PT_view_3d_ffd.draw(SimpleNamespace(layout=layout), bpy.context)
    return layout


def _operator_properties(idname: str):
    module, name = idname.split(".")
    return getattr(getattr(bpy.ops, module), name).get_rna_type().properties


def test_the_panel_offers_a_new_ffd_with_the_scene_settings(keyrig, scene) -> None:
    scene.keyrig_ffd.resolution = (2, 3, 4)
    scene.keyrig_ffd.basis = "BSPLINE"
    layout = draw_panel(keyrig)
    ((idname, _, _, button),) = layout.calls["operator"]
    assert idname == "keyrig.ffd_add" and tuple(button.resolution) == (2, 3, 4) and button.basis == "BSPLINE"
    assert set(vars(button)) <= set(_operator_properties(idname).keys())
    for data, name in layout.calls["prop"]:
        assert name in data.bl_rna.properties, name


def test_the_panels_new_ffd_default_makes_the_3x3x3_cage_it_is_labelled(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    ((idname, _, _, button),) = draw_panel(keyrig).calls["operator"]
    assert idname == "keyrig.ffd_add" and tuple(button.resolution) == (3, 3, 3)
    assert run("ffd_add", **vars(button))[0] == {"FINISHED"}
    bpy.context.view_layer.objects.active = obj
    assert "Blob: 3×3×3 Bernstein" in draw_panel(keyrig).calls["label"]
    assert len(cage_of(keyrig, obj).data.vertices) == 3 * 3 * 3


def test_every_size_a_user_sees_is_a_resolution_in_control_points(keyrig, scene) -> None:
    for idname in ("keyrig.ffd_add", "keyrig.ffd_set_resolution"):
        properties = _operator_properties(idname)
        shown = [prop for prop in properties if not prop.is_hidden and prop.type == "INT" and prop.is_array]
        assert [(prop.identifier, prop.name) for prop in shown] == [("resolution", "Resolution")], idname
        assert shown[0].description.startswith("Control points per axis (u, v, w), as Blender's Lattice counts them: "
                                                "2 is trilinear"), idname
        assert (shown[0].hard_min, shown[0].soft_max) == (1, 13) and tuple(shown[0].default_array) == (3, 3, 3)
        assert properties["divisions"].is_hidden, idname
    settings = scene.keyrig_ffd.bl_rna.properties
    assert "divisions" not in settings and settings["resolution"].name == "Resolution"
    assert keyrig.ffd_operators.PRESETS.keys[0] == "resolution"


def test_the_trilinear_preset_gives_a_2x2x2_cage(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    result, message = run("ffd_add", preset="Trilinear 2x2x2")
    assert result == {"FINISHED"} and "Added a 2×2×2 Linear FFD to 'Blob'" in message
    assert len(cage_of(keyrig, obj).data.vertices) == 2 * 2 * 2


class _DialogRecorder:
    """A window manager that records the props dialog an operator asks for."""

    def __init__(self) -> None:
        self.dialogs: list[dict] = []

    def invoke_props_dialog(self, operator, **options) -> set[str]:
        self.dialogs.append(options)
        return {"RUNNING_MODAL"}


def _set_resolution_call(given: dict, ghosts: dict | None = None) -> SimpleNamespace:
    """A stand-in for a keyrig.ffd_set_resolution call (background Blender never calls invoke):
    ``given`` are the caller's values, ``ghosts`` values Blender brings back from the last run."""
    ghosts = ghosts or {}
    values = {"target": "Blob", "resolution": (3, 3, 3), **ghosts, **given}
    call = SimpleNamespace(**values)
    call.properties = SimpleNamespace(
        is_property_set=lambda name, ghost=True: name in given or (not ghost and name in ghosts))
    call.execute = lambda context: {"FINISHED"}
    return call


def test_set_resolution_opens_a_dialog_at_the_rigs_current_size(keyrig, scene, run) -> None:
    mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(2, 3, 4))[0] == {"FINISHED"}
    bpy.context.view_layer.objects.active = bpy.data.objects["Blob"]
    # The panel's button gives only the object: the size is the dialog's to ask.
    (button,) = [button for idname, text, _, button in draw_panel(keyrig).calls["operator"]
                 if idname == "keyrig.ffd_set_resolution" and text == "Set Resolution…"]
    assert vars(button) == {"target": "Blob"}
    operator_type = keyrig.ffd_operators.KEYRIG_OT_ffd_set_resolution
    manager = _DialogRecorder()
    for ghosts in ({}, {"resolution": (6, 6, 6)}):  # what the last run was given does not count
        call = _set_resolution_call({}, ghosts)
        assert operator_type.invoke(call, SimpleNamespace(window_manager=manager), None) == {"RUNNING_MODAL"}
        assert tuple(call.resolution) == (2, 3, 4)
    assert manager.dialogs[-1] == {"title": "Set the FFD Resolution of 'Blob'", "confirm_text": "Set Resolution"}
    # A caller's resolution, or deprecated divisions, is theirs: the dialog starts there.
    for given in ({"resolution": (5, 5, 5)}, {"divisions": (1, 1, 1)}):
        call = _set_resolution_call(given)
        assert [rig.obj.name for rig in keyrig.ffd_operators.start_at_current_size(call, bpy.context)] == ["Blob"]
        assert tuple(call.resolution) == given.get("resolution", (3, 3, 3))
    # Nothing to resize: execute says why instead of an empty dialog.
    call = _set_resolution_call({"target": "Nobody"})
    assert operator_type.invoke(call, SimpleNamespace(window_manager=manager), None) == {"FINISHED"}
    assert len(manager.dialogs) == 2
    # The dialog and the redo panel show the resolution alone.
    layout = RecordingLayout()
    operator_type.draw(SimpleNamespace(layout=layout, resolution=(2, 3, 4)), bpy.context)
    assert [name for _, name in layout.calls["prop"]] == ["resolution"]
    # A script that gives the size runs directly.
    result, message = run("ffd_set_resolution", resolution=(3, 4, 5), target="Blob")
    assert result == {"FINISHED"} and message == "Set the FFD of 'Blob' to 3×4×5 Bernstein by exact degree elevation"


def test_the_panel_shows_the_active_rig_and_its_buttons(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    bpy.context.view_layer.objects.active = obj
    layout = draw_panel(keyrig)
    assert "Blob: 3×3×3 Bernstein" in layout.calls["label"]
    buttons = {idname: button for idname, _, _, button in layout.calls["operator"]}
    assert set(buttons) == {"keyrig.ffd_add", "keyrig.ffd_reset", "keyrig.ffd_remove", "keyrig.ffd_apply",
                            "keyrig.ffd_bake_shape_key", "keyrig.ffd_set_resolution", "keyrig.ffd_set_box"}
    for idname, button in buttons.items():
        assert set(vars(button)) <= set(_operator_properties(idname).keys()), idname
        if idname != "keyrig.ffd_add":
            assert button.target == "Blob"
    # The modifier's own inputs are drawn live: every one resolves to a real property.
    for data, name in layout.calls["prop"]:
        assert name in data.bl_rna.properties or (name.startswith('["') and name[2:-2] in data.keys()), name


def blob_with_a_front_group() -> bpy.types.Object:
    """A Blob whose vertex group "Front" weighs its first half of vertices 1, the rest 0."""
    obj = mesh_object("Blob", cloud())
    count = len(obj.data.vertices)
    obj.vertex_groups.new(name="Front").add(list(range(count // 2)), 1.0, "REPLACE")
    return obj


def vertex_group_menu(keyrig) -> list[tuple[str, str, str]]:
    """The panel's Vertex Group menu as drawn: (text, target, vertex group) of each entry."""
    layout = RecordingLayout()
    bpy.types.KEYRIG_MT_ffd_vertex_group.draw(SimpleNamespace(layout=layout), bpy.context)
    assert {idname for idname, *_ in layout.calls["operator"]} <= {"keyrig.ffd_vertex_group"}
    return [(text, button.target, button.vertex_group) for _, text, _, button in layout.calls["operator"]]


def test_the_panel_shows_the_ffds_mask_as_one_vertex_group_field_as_the_redo_panel_does(keyrig, scene, run) -> None:
    obj = blob_with_a_front_group()
    assert run("ffd_add", resolution=(3, 3, 3), vertex_group="Front")[0] == {"FINISHED"}
    layout = draw_panel(keyrig)  # the new cage is active: the panel shows the FFD it drives
    assert layout.calls["menu"] == ["KEYRIG_MT_ffd_vertex_group"] and layout.calls["menu_text"] == ["Front"]
    assert "Vertex Group" in layout.calls["label"]
    mask = keyrig.node_inputs.identifiers(modifier_of(obj).node_group)["Mask"]
    assert not [prop for _, prop in layout.calls["prop"] if mask in prop], "the Mask input is drawn as well"
    assert vertex_group_menu(keyrig) == [("All Vertices", "Blob", ""), ("Front", "Blob", "Front")]
    run("ffd_vertex_group", target="Blob", vertex_group="")
    assert draw_panel(keyrig).calls["menu_text"] == ["All Vertices"]
    # A Mask value set in Blender's modifier panel is shown, not hidden behind "All Vertices".
    keyrig.node_inputs.set_value(modifier_of(obj), mask, 0.5)
    assert draw_panel(keyrig).calls["menu_text"] == ["All Vertices × 0.50"]


def test_choosing_a_vertex_group_masks_the_deformation_and_all_vertices_clears_it(keyrig, scene, run) -> None:
    obj = blob_with_a_front_group()
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    move_cage(cage_of(keyrig, obj), seed=2)
    rest, count = original(obj), len(obj.data.vertices)
    assert (np.abs(evaluated(obj) - rest).max(axis=1) > 1e-4).all()
    result, message = run("ffd_vertex_group", target="Blob", vertex_group="Front")
    assert result == {"FINISHED"} and message == "The FFD of 'Blob' deforms by the weights of vertex group 'Front'"
    assert keyrig.ffd_rig.vertex_group(modifier_of(obj)) == "Front"
    moved = np.abs(evaluated(obj) - rest).max(axis=1) > 1e-4
    assert moved[: count // 2].all() and not moved[count // 2:].any()
    result, message = run("ffd_vertex_group", target="Blob", vertex_group="")
    assert result == {"FINISHED"} and message == "The FFD of 'Blob' deforms every vertex"
    assert (np.abs(evaluated(obj) - rest).max(axis=1) > 1e-4).all()


def test_a_missing_vertex_group_is_refused_and_changes_nothing(keyrig, scene, run) -> None:
    obj = blob_with_a_front_group()
    assert run("ffd_add", resolution=(3, 3, 3), vertex_group="Front")[0] == {"FINISHED"}
    result, message = run("ffd_vertex_group", target="Blob", vertex_group="Back")
    assert result == {"CANCELLED"} and message == "'Blob' has no vertex group 'Back'; nothing was changed"
    assert keyrig.ffd_rig.vertex_group(modifier_of(obj)) == "Front"


def test_the_vertex_group_redo_panel_searches_the_targets_groups(keyrig, scene, run) -> None:
    obj = blob_with_a_front_group()
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    layout = RecordingLayout()
    operator = SimpleNamespace(layout=layout, target="", vertex_group="Front")
    keyrig.ffd_operators.KEYRIG_OT_ffd_vertex_group.draw(operator, bpy.context)  # the cage is active
    assert layout.calls["prop_search"] == [(operator, "vertex_group", obj, "vertex_groups")]
    properties = _operator_properties("keyrig.ffd_vertex_group")
    assert properties["vertex_group"].name == _operator_properties("keyrig.ffd_add")["vertex_group"].name


def test_a_selected_cage_shows_the_rig_it_drives(keyrig, scene, run) -> None:
    mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(2, 3, 4))[0] == {"FINISHED"}
    assert bpy.context.active_object.name == "Blob FFD Cage"
    assert "Blob: 2×3×4 Bernstein" in draw_panel(keyrig).calls["label"]


@pytest.mark.parametrize("operator, options", [
    ("ffd_apply", {}), ("ffd_bake_shape_key", {}), ("ffd_remove", {}), ("ffd_remove", {"keep_cage": True})])
def test_the_target_stays_active_and_selected_once_its_cage_is_gone(keyrig, scene, run, operator, options) -> None:
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(2, 2, 2))[0] == {"FINISHED"}
    # As after adding: the cage is active and the only selection; the buttons act through it.
    assert bpy.context.view_layer.objects.active.name == "Blob FFD Cage" and not obj.select_get()
    assert run(operator, **options)[0] == {"FINISHED"}
    assert bpy.context.view_layer.objects.active == obj and obj.select_get()


def test_a_new_ffd_goes_before_the_first_modifier_that_generates_geometry(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    for name, kind in (("Bend", "SIMPLE_DEFORM"), ("Subdivision", "SUBSURF"), ("Weld", "WELD")):
        obj.modifiers.new(name, kind)
    result, message = run("ffd_add", resolution=(2, 2, 2))
    assert result == {"FINISHED"}
    assert [modifier.name for modifier in obj.modifiers] == ["Bend", "KeyRig FFD", "Subdivision", "Weld"]
    assert "on 'Blob' it goes before 'Subdivision', so it deforms the mesh itself" in message
    # Deformers only: the FFD goes last, as before.
    other = mesh_object("Other", cloud())
    other.modifiers.new("Bend", "SIMPLE_DEFORM")
    for each in bpy.context.view_layer.objects:
        each.select_set(each == other)
    bpy.context.view_layer.objects.active = other
    result, message = run("ffd_add", resolution=(2, 2, 2))
    assert [modifier.name for modifier in other.modifiers] == ["Bend", "KeyRig FFD"] and "goes before" not in message


def test_the_object_menu_offers_the_ffd_commands(keyrig, scene) -> None:
    entry = menu_entry("VIEW3D_MT_object", keyrig.ffd_ui)
    layout = RecordingLayout()
    entry(SimpleNamespace(layout=layout), bpy.context)
    assert layout.calls["menu"] == ["KEYRIG_MT_object_ffd"]
    layout = RecordingLayout()
    bpy.types.KEYRIG_MT_object_ffd.draw(SimpleNamespace(layout=layout), bpy.context)
    assert [idname for idname, *_ in layout.calls["operator"]] == [
        "keyrig.ffd_add", "keyrig.ffd_reset", "keyrig.ffd_apply", "keyrig.ffd_bake_shape_key", "keyrig.ffd_remove"]
    for idname, *_ in layout.calls["operator"]:
        module, name = idname.split(".")
        assert hasattr(getattr(bpy.ops, module), name), idname


def three_meshes() -> list[bpy.types.Object]:
    objects = [mesh_object(f"Part{index}", cloud(50, seed=index) + index) for index in range(3)]
    for obj in objects:
        obj.select_set(True)
    return objects


def test_with_several_meshes_selected_the_panel_offers_one_shared_cage(keyrig, scene, run) -> None:
    three_meshes()
    layout = draw_panel(keyrig)
    assert (scene.keyrig_ffd, "cage") in layout.calls["prop"]
    ((idname, _, _, button),) = layout.calls["operator"]
    assert idname == "keyrig.ffd_add" and button.shared is True
    assert run("ffd_add", **vars(button))[0] == {"FINISHED"}
    assert len({cage_of(keyrig, obj) for obj in bpy.data.objects if obj.modifiers}) == 1
    scene.keyrig_ffd.cage = "EACH"
    assert draw_panel(keyrig).calls["operator"][-1][3].shared is False


def test_a_shared_cage_lists_its_targets_and_acts_on_all_or_one(keyrig, scene, run) -> None:
    objects = three_meshes()
    assert run("ffd_add", resolution=(3, 3, 3), shared=True)[0] == {"FINISHED"}
    cage = cage_of(keyrig, objects[0])
    assert bpy.context.active_object == cage
    layout = draw_panel(keyrig)
    assert f"{cage.name}: 3×3×3 Bernstein" in layout.calls["label"]
    assert all(obj.name in layout.calls["label"] for obj in objects)
    buttons = [(idname, text, button.target) for idname, text, _, button in layout.calls["operator"]]
    for obj in objects:  # each target's own Apply and Remove
        assert ("keyrig.ffd_apply", "", obj.name) in buttons and ("keyrig.ffd_remove", "", obj.name) in buttons
    for idname, text in (("keyrig.ffd_reset", ""), ("keyrig.ffd_remove", "Remove All"), ("keyrig.ffd_apply", "Apply All"),
                         ("keyrig.ffd_set_resolution", "Set Resolution…"), ("keyrig.ffd_set_box", "Set Box…")):
        assert (idname, text, cage.name) in buttons
    assert "Box, in the cage's space" in layout.calls["label"]
    # A target shows its own settings, says it shares the cage, and its buttons act on it alone.
    bpy.context.view_layer.objects.active = objects[1]
    layout = draw_panel(keyrig)
    assert "Cage shared with 2 other objects" in layout.calls["label"]
    assert {button.target for idname, _, _, button in layout.calls["operator"] if idname != "keyrig.ffd_add"} == {"Part1"}
    assert any(name.endswith("]") or name in data.bl_rna.properties for data, name in layout.calls["prop"])


def test_set_box_moves_the_rest_cage_and_keeps_every_displacement(keyrig, scene, run) -> None:
    objects = three_meshes()
    assert run("ffd_add", resolution=(3, 2, 3), shared=True)[0] == {"FINISHED"}
    cage = cage_of(keyrig, objects[0])
    moved = move_cage(cage, seed=3)
    rest = keyrig.ffd_rig.cage_points(cage)[1]
    box = dict(box_origin=(-2.0, -1.0, -1.5), box_size=(4.0, 3.0, 2.5), box_rotation=(0.2, 0.0, -0.4))
    result, message = run("ffd_set_box", target=cage.name, **box)
    assert result == {"FINISHED"}, message
    lattice = keyrig.core.ffd.box_lattice(*box.values(), (2, 1, 2))
    positions, new_rest = keyrig.ffd_rig.cage_points(cage)
    np.testing.assert_allclose(new_rest, lattice.rest_points(), rtol=0, atol=1e-6)
    np.testing.assert_allclose(positions - new_rest, moved - rest, rtol=0, atol=1e-5)
    for obj in objects:
        rig = keyrig.ffd_rig.Rig.of(obj, modifier_of(obj))
        np.testing.assert_allclose(rig.lattice.axes, lattice.axes, rtol=0, atol=1e-6)
    result, message = run("ffd_set_box", target=cage.name, box_origin=(0, 0, 0), box_size=(1, 0, 1))
    assert result == {"CANCELLED"} and "box_size must be > 0" in message
    np.testing.assert_array_equal(keyrig.ffd_rig.cage_points(cage)[1], new_rest)
