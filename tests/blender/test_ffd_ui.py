"""The FFD panel of the 3D Viewport's KeyRig tab, checked against Blender's RNA."""

from __future__ import annotations

from types import SimpleNamespace

import bpy
import pytest

from recording_layout import RecordingLayout, menu_entry
from test_ffd_modifier import cloud, mesh_object


def draw_panel(keyrig) -> RecordingLayout:
    layout = RecordingLayout()
    keyrig.ffd_ui.KEYRIG_PT_view_3d_ffd.draw(SimpleNamespace(layout=layout), bpy.context)
    return layout


def _operator_properties(idname: str):
    module, name = idname.split(".")
    return getattr(getattr(bpy.ops, module), name).get_rna_type().properties


def test_the_panel_offers_a_new_ffd_with_the_scene_settings(keyrig, scene) -> None:
    scene.keyrig_ffd.divisions = (1, 2, 3)
    scene.keyrig_ffd.basis = "BSPLINE"
    layout = draw_panel(keyrig)
    ((idname, _, _, button),) = layout.calls["operator"]
    assert idname == "keyrig.ffd_add" and tuple(button.divisions) == (1, 2, 3) and button.basis == "BSPLINE"
    assert set(vars(button)) <= set(_operator_properties(idname).keys())
    for data, name in layout.calls["prop"]:
        assert name in data.bl_rna.properties, name


def test_the_panel_shows_the_active_rig_and_its_buttons(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", divisions=(2, 2, 2))[0] == {"FINISHED"}
    bpy.context.view_layer.objects.active = obj
    layout = draw_panel(keyrig)
    assert "Blob: 3×3×3 Bernstein" in layout.calls["label"]
    buttons = {idname: button for idname, _, _, button in layout.calls["operator"]}
    assert set(buttons) == {"keyrig.ffd_add", "keyrig.ffd_reset", "keyrig.ffd_remove", "keyrig.ffd_apply",
                            "keyrig.ffd_bake_shape_key", "keyrig.ffd_set_resolution"}
    for idname, button in buttons.items():
        assert set(vars(button)) <= set(_operator_properties(idname).keys()), idname
        if idname != "keyrig.ffd_add":
            assert button.target == "Blob"
    # The modifier's own inputs are drawn live: every one resolves to a real property.
    for data, name in layout.calls["prop"]:
        assert name in data.bl_rna.properties or (name.startswith('["') and name[2:-2] in data.keys()), name


def test_a_selected_cage_shows_the_rig_it_drives(keyrig, scene, run) -> None:
    mesh_object("Blob", cloud())
    assert run("ffd_add", divisions=(1, 2, 3))[0] == {"FINISHED"}
    assert bpy.context.active_object.name == "Blob FFD Cage"
    assert "Blob: 2×3×4 Bernstein" in draw_panel(keyrig).calls["label"]


@pytest.mark.parametrize("operator, options", [
    ("ffd_apply", {}), ("ffd_bake_shape_key", {}), ("ffd_remove", {}), ("ffd_remove", {"keep_cage": True})])
def test_the_target_stays_active_and_selected_once_its_cage_is_gone(keyrig, scene, run, operator, options) -> None:
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", divisions=(1, 1, 1))[0] == {"FINISHED"}
    # As after adding: the cage is active and the only selection; the buttons act through it.
    assert bpy.context.view_layer.objects.active.name == "Blob FFD Cage" and not obj.select_get()
    assert run(operator, **options)[0] == {"FINISHED"}
    assert bpy.context.view_layer.objects.active == obj and obj.select_get()


def test_a_new_ffd_goes_before_the_first_modifier_that_generates_geometry(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    for name, kind in (("Bend", "SIMPLE_DEFORM"), ("Subdivision", "SUBSURF"), ("Weld", "WELD")):
        obj.modifiers.new(name, kind)
    result, message = run("ffd_add", divisions=(1, 1, 1))
    assert result == {"FINISHED"}
    assert [modifier.name for modifier in obj.modifiers] == ["Bend", "KeyRig FFD", "Subdivision", "Weld"]
    assert "on 'Blob' it goes before 'Subdivision', so it deforms the mesh itself" in message
    # Deformers only: the FFD goes last, as before.
    other = mesh_object("Other", cloud())
    other.modifiers.new("Bend", "SIMPLE_DEFORM")
    for each in bpy.context.view_layer.objects:
        each.select_set(each == other)
    bpy.context.view_layer.objects.active = other
    result, message = run("ffd_add", divisions=(1, 1, 1))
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
