"""The Interpolate panel, its menus, poll messages and the continuity read-out.

Nothing draws in background Blender, so draw() runs against a stand-in layout that records what it
asks for; every property and operator it names is checked against Blender's RNA.
"""

from __future__ import annotations

from types import SimpleNamespace

import bpy
import pytest

from recording_layout import RecordingLayout, menu_entry
from test_interpolate import curves_of, graph_editor, key_ball


def _operator_rna(idname: str):
    module, name = idname.split(".")
    return getattr(getattr(bpy.ops, module), name).get_rna_type()


def _panels(keyrig, space: str) -> list[type]:
    return [cls for cls in keyrig.interpolate_ui.CLASSES if getattr(cls, "bl_space_type", None) == space]


@pytest.mark.parametrize("space", ["GRAPH_EDITOR", "DOPESHEET_EDITOR"])
def test_interpolate_panel_has_a_button_per_interpolator_with_the_panel_options(keyrig, scene, space) -> None:
    settings = scene.keyrig_interpolation
    settings.tension = 0.25
    (main,) = [cls for cls in _panels(keyrig, space) if cls.bl_label == "Interpolate"]
    layout = RecordingLayout()
    main.draw(SimpleNamespace(layout=layout), bpy.context)
    buttons = [call for call in layout.calls["operator"] if call[0] == "keyrig.interpolate"]
    modes = [item.identifier for item in _operator_rna("keyrig.interpolate").properties["mode"].enum_items]
    assert [button.mode for *_, button in buttons] == modes
    # Then the rotation fixes, under their own names.
    assert [call[0] for call in layout.calls["operator"][len(buttons):]] == [
        "keyrig.quaternion_continuity", "keyrig.euler_continuity"]
    icons = bpy.types.UILayout.bl_rna.functions["label"].parameters["icon"].enum_items.keys()
    properties = _operator_rna("keyrig.interpolate").properties
    for idname, text, icon, button in buttons:
        assert idname == "keyrig.interpolate" and text and icon in icons
        assert button.tension == 0.25
        assert set(vars(button)) <= set(properties.keys())


def test_each_interpolator_button_describes_its_own_curve_family(keyrig, scene) -> None:
    (main,) = [cls for cls in _panels(keyrig, "GRAPH_EDITOR") if cls.bl_label == "Interpolate"]
    layout = RecordingLayout()
    main.draw(SimpleNamespace(layout=layout), bpy.context)
    operator = keyrig.interpolate.KEYRIG_OT_interpolate
    tooltips = {}
    for _, text, _, button in [call for call in layout.calls["operator"] if call[0] == "keyrig.interpolate"]:
        given = vars(button)
        # As Blender passes a button's properties: those the button set are set.
        properties = SimpleNamespace(preset="", **given, is_property_set=lambda name, given=given: name in given)
        tooltips[text] = operator.description(bpy.context, properties)
    assert len(set(tooltips.values())) == len(tooltips) == 9
    assert tooltips["Spline"].startswith("Catmull-Rom / cardinal spline")
    assert tooltips["No Overshoot"].startswith("Smooth through every key, never overshooting")
    assert all(tooltip.endswith(". Writes native Blender keys") for tooltip in tooltips.values())
    # Called with no mode given (F3, a script's tooltip), Blender shows the operator's own description.
    unset = SimpleNamespace(preset="", mode="CATMULL_ROM", is_property_set=lambda name: False)
    assert operator.description(bpy.context, unset) == ""


@pytest.mark.parametrize("space", ["GRAPH_EDITOR", "DOPESHEET_EDITOR"])
def test_option_sub_panels_show_real_settings(keyrig, scene, space) -> None:
    options = [cls for cls in _panels(keyrig, space) if cls.bl_label.endswith("Options")]
    assert {cls.bl_label for cls in options} == {
        "Spline Options", "Smooth C2 Options", "Stepped Options", "Ease Options", "Tangents Options", "TCB Options"
    }
    settings = scene.keyrig_interpolation
    for cls in options:
        layout = RecordingLayout()
        cls.draw(SimpleNamespace(layout=layout, mode=cls.mode), bpy.context)
        shown = layout.calls["prop"]
        assert shown, cls.bl_label
        for data, name in shown:
            assert data == settings and name in settings.bl_rna.properties, (cls.bl_label, name)
            assert settings.bl_rna.properties[name].description, name


def test_redo_panel_shows_the_mode_options(keyrig, scene) -> None:
    operator_type = keyrig.interpolate.KEYRIG_OT_interpolate
    operator = SimpleNamespace(layout=RecordingLayout(), **{name: getattr(scene.keyrig_interpolation, name)
                                                            for name in keyrig.interpolate.OPTION_NAMES})
    operator.mode, operator.scope = "TCB", "AUTO"
    operator_type.draw(operator, bpy.context)
    rotations = ["quaternion_continuity", "euler_continuity"]
    assert [name for _, name in operator.layout.calls["prop"]] == ["mode", "scope", "tension", "continuity", "bias",
                                                                   *rotations]
    # The channel filter is the Selected Objects scope's alone.
    operator.layout, operator.scope = RecordingLayout(), "OBJECTS"
    operator_type.draw(operator, bpy.context)
    assert [name for _, name in operator.layout.calls["prop"]] == ["mode", "scope", "channels", "tension", "continuity",
                                                                   "bias", *rotations]


def test_key_and_context_menus_offer_every_interpolator(keyrig, scene) -> None:
    for menu in keyrig.interpolate.MENUS:
        entry = menu_entry(menu, keyrig.interpolate)
        layout = RecordingLayout()
        entry(SimpleNamespace(layout=layout), bpy.context)
        assert layout.calls["operator_menu_enum"] == [("keyrig.interpolate", "mode", "KeyRig Interpolation")]


def test_poll_explains_what_is_missing(keyrig, scene) -> None:
    assert not bpy.ops.keyrig.interpolate.poll()
    with pytest.raises(RuntimeError, match="Select keys in the Graph Editor or Dope Sheet, or select animated objects"):
        bpy.ops.keyrig.interpolate()


@pytest.mark.parametrize(
    "mode, expected",
    [("NATURAL", "C2 G2"), ("LINEAR", "C0 G0"), ("STEPPED", "disjoint")],
)
def test_continuity_read_out_classifies_every_join(keyrig, scene, mode, expected) -> None:
    ball = key_ball(keyrig)
    bpy.ops.keyrig.interpolate(mode=mode, scope="OBJECTS")
    fcurve = curves_of(keyrig, ball)[("location", 2)]
    classes = keyrig.interpolate_ui.continuity_of(fcurve)
    assert len(classes) == len(fcurve.keyframe_points) - 2
    assert {str(result) for result in classes} == {expected}


def test_continuity_panel_draws_for_the_active_curve(keyrig, scene) -> None:
    ball = key_ball(keyrig)
    bpy.ops.keyrig.interpolate(mode="CATMULL_ROM", scope="OBJECTS")
    fcurve = curves_of(keyrig, ball)[("location", 2)]
    (panel,) = [cls for cls in keyrig.interpolate_ui.CLASSES if getattr(cls, "bl_label", "") == "Continuity"]
    classes = keyrig.interpolate_ui.continuity_of(fcurve)
    layout = RecordingLayout()
    with bpy.context.temp_override(**graph_editor(region="UI"), active_editable_fcurve=fcurve):
        panel.draw(SimpleNamespace(layout=layout), bpy.context)
    labels = layout.calls["label"]
    assert labels[0] == "location[2]: 4 joins"
    assert sum(int(label.split(": ")[1]) for label in labels[1:] if label.startswith(("C", "G"))) == len(classes)
