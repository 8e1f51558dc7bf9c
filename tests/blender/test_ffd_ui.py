"""The FFD panel of the 3D Viewport's KeyRig tab, checked against Blender's RNA."""

from __future__ import annotations

from types import SimpleNamespace

import bpy

from recording_layout import RecordingLayout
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
