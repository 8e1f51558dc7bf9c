"""Presets in Blender: every shipped preset against RNA and against the same values passed by
hand, user presets saved and read back exactly, the `preset` property of every tool (redo panel
included), the menus, the header row and the tooltips."""

from __future__ import annotations

import re
from pathlib import Path
from types import SimpleNamespace

import bpy
import pytest

from core import presets
from preset_helpers import FAMILIES, HeaderLayout, as_stored, shipped_names, user_presets, values_of  # noqa: F401
from recording_layout import RecordingLayout
from test_ffd_modifier import cloud, mesh_object
from test_interpolate import key_ball, snapshot

# What issue #6 asks each shipped preset to be (the values that make it that, not all it sets).
INTERPOLATORS = {
    "Spline": dict(mode="CATMULL_ROM", tension=0.0),
    "Smooth C2": dict(mode="NATURAL", natural_end="NATURAL"),
    "Smoothed": dict(mode="BSPLINE"),
    "Linear": dict(mode="LINEAR"),
    "Stepped": dict(mode="STEPPED", step="CURRENT"),
    "Stepped on Twos": dict(mode="STEPPED", step="EVERY", step_every=2),
    "Ease In-Out Sine": dict(mode="EASE", ease="IN_OUT", ease_shape="SINE"),
    "Ease In-Out Cubic": dict(mode="EASE", ease="IN_OUT", ease_shape="CUBIC"),
    "Flat": dict(mode="TANGENT", tangent_type="FLAT"),
    "Plateau": dict(mode="TANGENT", tangent_type="PLATEAU"),
    "Snappy": dict(mode="CATMULL_ROM", tension=0.5),
    "Centripetal Path": dict(mode="CATMULL_ROM", path="CENTRIPETAL"),
    "Overshoot-free": dict(mode="MONOTONE"),
}
FRAME_RATES = {
    "Film 24 to PAL 25": (24.0, 25.0), "PAL 25 to Film 24": (25.0, 24.0),
    "Film 24 to 30": (24.0, 30.0), "30 to Film 24": (30.0, 24.0),
    "Film 24 to NTSC 29.97": (24.0, 29.97), "30 to NTSC 29.97": (30.0, 29.97),
    "60 to Film 24": (60.0, 24.0), "120 to Film 24": (120.0, 24.0),
}
TOOLS = ("keyrig.interpolate", "keyrig.retime_scale", "keyrig.retime_fps", "keyrig.retime_pins")


def _operator(idname: str):
    module, name = idname.split(".")
    return getattr(getattr(bpy.ops, module), name)


def test_the_shipped_presets_are_the_ones_the_issue_asks_for(keyrig, scene) -> None:
    library = keyrig.preset_library
    # Listed in natural order, case aside.
    assert library.names("interpolation") == [
        "Centripetal Path", "Ease In-Out Cubic", "Ease In-Out Sine", "Flat", "Linear", "Overshoot-free", "Plateau", "Smooth C2",
        "Smoothed", "Snappy", "Spline", "Stepped", "Stepped on Twos"]
    assert sorted(library.names("interpolation")) == sorted(INTERPOLATORS) == shipped_names("interpolation")
    for name, expected in INTERPOLATORS.items():
        values = library.load("interpolation", name).values
        assert {key: values[key] for key in expected} == expected, name
    assert library.names("retime") == [
        "30 to Film 24", "30 to NTSC 29.97", "60 to Film 24", "120 to Film 24", "Film 24 to 30",
        "Film 24 to NTSC 29.97", "Film 24 to PAL 25", "PAL 25 to Film 24"]
    assert sorted(library.names("retime")) == sorted(FRAME_RATES) == shipped_names("retime")
    # Every shipped retime preset is a frame-rate conversion: one button each in the Retime panel,
    # ordered by the rate converted from, then the rate converted to.
    assert keyrig.retime_ui.fps_presets() == [
        "Film 24 to PAL 25", "Film 24 to NTSC 29.97", "Film 24 to 30", "PAL 25 to Film 24", "30 to Film 24",
        "30 to NTSC 29.97", "60 to Film 24", "120 to Film 24"]
    for name, (fps_from, fps_to) in FRAME_RATES.items():
        assert library.load("retime", name).values == {"fps_from": fps_from, "fps_to": fps_to}, name


@pytest.mark.parametrize("family", FAMILIES)
def test_every_shipped_preset_validates_against_the_rna_and_has_a_tooltip(keyrig, scene, family) -> None:
    library = keyrig.preset_library
    schema = library.settings_schema(family)
    settings = getattr(scene, library.family(family).settings)
    for name in library.names(family):
        preset = library.load(family, name)
        assert preset.shipped and preset.path.parent == library.SHIPPED / family
        # File names that make, git and every file system take as they are.
        assert all(char.isascii() and (char.isalnum() or char in "_-.") for char in preset.path.stem), preset.path
        assert presets.validate(preset.values, schema, name) == preset.values
        assert preset.description and preset.description[0].isupper() and "\n" not in preset.description
        assert library.describe(family, name) == preset.description
        for key, value in preset.values.items():
            prop = settings.bl_rna.properties[key]
            if prop.type == "ENUM":
                assert value in prop.enum_items.keys()
            elif prop.type in {"INT", "FLOAT"}:
                items = value if prop.is_array else (value,)
                assert all(prop.hard_min <= item <= prop.hard_max for item in items), (name, key)


def test_interpolation_presets_set_their_mode_and_each_of_its_options(keyrig, scene) -> None:
    # So applying one gives the same curve whatever the panel held before.
    mode_options = keyrig.interpolate.MODE_OPTIONS
    for name in keyrig.preset_library.names("interpolation"):
        values = keyrig.preset_library.load("interpolation", name).values
        assert set(values) == {"mode", *mode_options[values["mode"]]}, name


def _interpolated(keyrig, **options) -> dict:
    bpy.ops.wm.read_homefile(use_empty=True)
    ball = key_ball(keyrig)
    assert bpy.ops.keyrig.interpolate(scope="OBJECTS", **options) == {"FINISHED"}
    return snapshot(keyrig, ball)


@pytest.mark.parametrize("name", shipped_names("interpolation"))
def test_an_interpolation_preset_writes_exactly_the_keys_of_its_values_by_hand(keyrig, scene, name) -> None:
    values = keyrig.preset_library.load("interpolation", name).values
    assert _interpolated(keyrig, preset=name) == _interpolated(keyrig, **values)


def test_a_preset_really_changes_the_curve(keyrig, scene) -> None:
    snappy = _interpolated(keyrig, preset="Snappy")
    assert snappy != _interpolated(keyrig, preset="Spline")
    assert snappy == _interpolated(keyrig, mode="CATMULL_ROM", tension=0.5)


def _retimed(keyrig, **options) -> tuple:
    """A whole scene at 24 fps (a spline ball, a marker, the frame range) retimed by retime_fps."""
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 24, 1.0
    scene.frame_start, scene.frame_end = 1, 48
    scene.timeline_markers.new("contact", frame=13)
    ball = key_ball(keyrig)
    assert bpy.ops.keyrig.interpolate(mode="CATMULL_ROM", scope="OBJECTS") == {"FINISHED"}
    assert bpy.ops.keyrig.retime_fps(scope="SCENE", **options) == {"FINISHED"}
    return (snapshot(keyrig, ball), scene.render.fps, scene.render.fps_base, scene.frame_start, scene.frame_end,
            [marker.frame for marker in scene.timeline_markers])


@pytest.mark.parametrize("name", shipped_names("retime"))
def test_a_frame_rate_preset_retimes_exactly_as_its_values_by_hand(keyrig, scene, name) -> None:
    values = keyrig.preset_library.load("retime", name).values
    by_preset = _retimed(keyrig, preset=name)
    assert by_preset == _retimed(keyrig, **values)
    # And it is a real conversion: the scene's rate is the preset's target rate (29.97 is
    # 30000/1001, fps_base a float32 1.001).
    fps, fps_base = by_preset[1:3]
    assert fps / fps_base == pytest.approx(float(keyrig.core.timing.frame_rate(values["fps_to"])), rel=1e-7)


@pytest.mark.parametrize("family", FAMILIES)
def test_applying_a_preset_sets_exactly_its_values_on_the_panel_settings(keyrig, scene, family) -> None:
    for name in keyrig.preset_library.names(family):
        bpy.ops.wm.read_homefile(use_empty=True)
        settings = getattr(bpy.context.scene, keyrig.preset_library.family(family).settings)
        before = values_of(settings)
        assert bpy.ops.keyrig.preset_apply(family=family, name=name) == {"FINISHED"}
        preset = keyrig.preset_library.load(family, name)
        expected = {**before, **{key: as_stored(settings, key, value) for key, value in preset.values.items()}}
        if "fps_from" in preset.values:
            # A rate given for From is kept as typed, and From stops following the scene.
            expected.update(fps_from_typed=expected["fps_from"], fps_from_scene=False)
        assert values_of(settings) == expected, name


def test_applying_a_preset_is_undoable(keyrig, scene) -> None:
    settings = scene.keyrig_interpolation
    settings.tension = -0.25
    bpy.ops.ed.undo_push(message="base")
    bpy.ops.ed.undo_push(message="before the preset")
    before = values_of(settings)
    assert bpy.ops.keyrig.preset_apply(family="interpolation", name="Snappy") == {"FINISHED"}
    assert bpy.context.scene.keyrig_interpolation.tension == 0.5
    bpy.ops.ed.undo()
    assert values_of(bpy.context.scene.keyrig_interpolation) == before


def test_explicit_arguments_win_over_the_preset(keyrig, scene) -> None:
    assert _interpolated(keyrig, preset="Snappy", tension=0.1) == _interpolated(
        keyrig, mode="CATMULL_ROM", tension=0.1, catmull_rom_end="REPEAT")


def test_every_tool_takes_a_preset_by_name_hidden_from_the_redo_panel(keyrig, scene) -> None:
    for idname in TOOLS:
        prop = _operator(idname).get_rna_type().properties["preset"]
        assert prop.type == "STRING" and prop.is_hidden and prop.is_skip_save, idname


def test_a_retime_operator_takes_the_values_of_a_retime_preset_it_has(keyrig, scene, user_presets) -> None:
    # A saved retime preset holds the whole panel; retime_pins takes scope, sub-frames and ease.
    settings = scene.keyrig_retime
    settings.ease, settings.subframes = 0.5, "SNAP_KEEP_COLLIDING"
    assert bpy.ops.keyrig.preset_add(family="retime", name="Soft Pins") == {"FINISHED"}
    pins = [{"name": "", "old": 1.0, "new": 1.0}, {"name": "", "old": 12.0, "new": 16.0}, {"name": "", "old": 20.0, "new": 24.0}]

    def retimed(**options) -> dict:
        bpy.ops.wm.read_homefile(use_empty=True)
        ball = key_ball(keyrig)
        assert bpy.ops.keyrig.retime_pins(pins=pins, **options) == {"FINISHED"}
        return snapshot(keyrig, ball)

    assert retimed(preset="Soft Pins", scope="OBJECTS") == retimed(ease=0.5, subframes="SNAP_KEEP_COLLIDING", scope="OBJECTS")
    assert retimed(preset="Soft Pins", scope="OBJECTS") != retimed(scope="OBJECTS")


def test_a_preset_an_operator_has_no_use_for_is_refused(keyrig, scene) -> None:
    key_ball(keyrig)
    with pytest.raises(RuntimeError, match=r"Film_24_to_30\.toml: sets none of KEYRIG_OT_retime_scale's properties "
                                           r"\(it sets fps_from, fps_to\); nothing was changed"):
        bpy.ops.keyrig.retime_scale(preset="Film 24 to 30", scope="OBJECTS")


def _invoked(operator_type, preset: dict, **explicit) -> SimpleNamespace:
    """``operator_type.invoke`` run on a stand-in operator whose preset holds ``preset`` and whose
    caller set ``explicit``: background Blender never calls invoke (INVOKE_DEFAULT runs execute)."""
    given = set(explicit)
    operator = SimpleNamespace(**{"pivot": 1.0, "fps_from": 24.0, **explicit})

    def apply_preset() -> bool:
        for key, value in preset.items():
            if key not in given:
                setattr(operator, key, value)
                given.add(key)
        return True

    operator.apply_preset = apply_preset
    operator.properties = SimpleNamespace(is_property_set=lambda name, ghost=True: name in given)
    operator.execute = lambda context: {"FINISHED"}
    assert operator_type.invoke(operator, bpy.context, None) == {"FINISHED"}
    return operator


def test_invoke_fills_in_only_what_the_button_and_the_preset_leave_open(keyrig, scene) -> None:
    # The panel's frame-rate buttons invoke retime_fps with a preset: its "from" rate must not be
    # replaced by the scene's, nor the Scale button's pivot by the current frame.
    scene.frame_current, scene.render.fps = 11, 25
    scale, fps = keyrig.retime.KEYRIG_OT_retime_scale, keyrig.retime.KEYRIG_OT_retime_fps
    assert _invoked(scale, {}).pivot == 11
    assert _invoked(scale, {}, pivot=4.0).pivot == 4.0
    assert _invoked(scale, {"pivot": 6.0}).pivot == 6.0
    assert _invoked(fps, {}).fps_from == 25.0
    assert _invoked(fps, {"fps_from": 24.0, "fps_to": 30.0}).fps_from == 24.0
    assert _invoked(fps, {"fps_from": 24.0}, fps_from=30.0).fps_from == 30.0


def test_redo_shows_the_preset_values_and_reruns_with_a_changed_option(keyrig, scene, monkeypatch) -> None:
    """The redo panel re-runs execute() with the operator's properties as the last run left them;
    a wrapped execute() records exactly those."""
    recorded: dict = {}
    operator_type = keyrig.interpolate.KEYRIG_OT_interpolate
    execute = operator_type.execute

    def recording(self, context: bpy.types.Context) -> set[str]:
        result = execute(self, context)
        recorded.update(values_of(self.properties))
        return result

    monkeypatch.setattr(operator_type, "execute", recording)
    key_ball(keyrig)
    bpy.ops.ed.undo_push(message="base")
    bpy.ops.ed.undo_push(message="before interpolate")
    assert bpy.ops.keyrig.interpolate(preset="Snappy", scope="OBJECTS") == {"FINISHED"}
    monkeypatch.undo()
    # What the redo panel shows: the preset's values, and no preset left to apply again.
    assert recorded["preset"] == "" and (recorded["mode"], recorded["tension"]) == ("CATMULL_ROM", 0.5)
    layout = RecordingLayout()
    operator_type.draw(SimpleNamespace(layout=layout, **recorded), bpy.context)
    # The Selected Objects scope shows its channel filter.
    assert [name for _, name in layout.calls["prop"]] == ["mode", "scope", "channels", "tension", "catmull_rom_end",
                                                          "path", "path_timing", "quaternion_continuity",
                                                          "euler_continuity"]
    # The redo panel after the tension is changed to 0.2: undo, run again with those properties.
    bpy.ops.ed.undo()
    assert bpy.ops.keyrig.interpolate(**{**recorded, "tension": 0.2}) == {"FINISHED"}
    redone = snapshot(keyrig, bpy.data.objects["Ball"])
    assert redone == _interpolated(keyrig, mode="CATMULL_ROM", tension=0.2)
    assert redone != _interpolated(keyrig, preset="Snappy")


ODD_INTERPOLATION = dict(
    mode="TCB", tension=-0.123456789, catmull_rom_end="REFLECT", natural_end="PERIODIC", step="NEXT", step_every=7,
    ease="OUT", ease_shape="SINE", strength=0.3141592653589793, tangent_type="CLAMPED", tangent_unit="ANGLE",
    tangent_in=-33.3, tangent_out=1e-7, weight_in=0.01, weight_out=0.999, broken=True, continuity=0.7, bias=-0.9,
)
ODD_RETIME = dict(scope="SCENE", subframes="SNAP", exclude='Camera, "Rig" \\ ünï', factor=1.0 / 3.0, pivot=-12.5,
                  fps_from=23.976, fps_to=59.94, ease=0.95)


@pytest.mark.parametrize("family, odd", [("interpolation", ODD_INTERPOLATION), ("retime", ODD_RETIME)])
def test_a_saved_user_preset_reads_back_exactly(keyrig, scene, user_presets, family, odd) -> None:
    library = keyrig.preset_library
    settings = getattr(scene, library.family(family).settings)
    for key, value in odd.items():
        setattr(settings, key, value)
    saved = values_of(settings)
    assert bpy.ops.keyrig.preset_add(family=family, name="My  Odd_One", tooltip="Odd, but mine") == {"FINISHED"}
    path = user_presets / family / "My_Odd_One.toml"
    assert path.is_file() and not path.resolve().is_relative_to(Path(keyrig.__file__).parent.resolve())
    # The file holds every key of the family, exactly as Blender stores it (float32 values in repr).
    _, values = presets.parse(path.read_bytes(), library.settings_schema(family), str(path))
    assert values == {key: saved[key] for key in library.family(family).keys}
    assert library.names(family)[-1] == "My Odd One" and library.describe(family, "my odd one") == "Odd, but mine"
    bpy.ops.wm.read_homefile(use_empty=True)
    settings = getattr(bpy.context.scene, library.family(family).settings)
    assert values_of(settings) != saved
    assert bpy.ops.keyrig.preset_apply(family=family, name="My Odd One") == {"FINISHED"}
    assert values_of(settings) == saved


def test_a_user_preset_can_be_saved_again_and_removed(keyrig, scene, user_presets) -> None:
    settings = scene.keyrig_interpolation
    settings.tension = 0.3
    assert bpy.ops.keyrig.preset_add(family="interpolation", name="Mine") == {"FINISHED"}
    settings.tension = 0.7
    assert bpy.ops.keyrig.preset_add(family="interpolation", name="mine") == {"FINISHED"}
    assert [path.name for path in (user_presets / "interpolation").iterdir()] == ["mine.toml"]
    assert keyrig.preset_library.load("interpolation", "Mine").values["tension"] == as_stored(settings, "tension", 0.7)
    assert bpy.ops.keyrig.preset_remove(family="interpolation", name="MINE") == {"FINISHED"}
    assert "mine" not in keyrig.preset_library.names("interpolation")
    assert not any((user_presets / "interpolation").iterdir())


def test_a_user_ffd_preset_saved_in_divisions_applies_as_resolution_and_saves_as_it(keyrig, scene, user_presets, run) -> None:
    # What the version before control points wrote: divisions, degrees per axis (resolution - 1).
    folder = user_presets / "ffd"
    folder.mkdir(parents=True)
    path = folder / "Old_Bend.toml"
    path.write_text('# KeyRig preset: plain data, read as TOML and never run.\nkeyrig_preset = 1\n'
                    'description = "Mine, from before"\n\n[values]\ndivisions = [1, 2, 3]\nbasis = "BSPLINE"\n')
    settings = scene.keyrig_ffd
    assert bpy.ops.keyrig.preset_apply(family="ffd", name="Old Bend") == {"FINISHED"}
    assert (tuple(settings.resolution), settings.basis) == ((2, 3, 4), "BSPLINE")
    assert keyrig.preset_library.describe("ffd", "Old Bend") == "Mine, from before"
    # The tool takes it too: 2×3×4 control points.
    mesh_object("Blob", cloud())
    result, message = run("ffd_add", preset="Old Bend")
    assert result == {"FINISHED"} and "Added a 2×3×4 B-spline FFD to 'Blob'" in message
    # Saved again, it holds today's key.
    assert bpy.ops.keyrig.preset_add(family="ffd", name="Old Bend", tooltip="Mine, from before") == {"FINISHED"}
    text = path.read_text()
    assert "resolution = [2, 3, 4]" in text and "divisions" not in text
    assert keyrig.preset_library.load("ffd", "Old Bend").values["resolution"] == (2, 3, 4)


def test_scripts_use_presets_through_the_documented_api(keyrig, scene, user_presets) -> None:
    library = keyrig.preset_library
    settings = scene.keyrig_retime
    preset = library.apply("retime", "Film 24 to NTSC 29.97", settings)
    assert (settings.fps_from, settings.fps_to) == (24.0, as_stored(settings, "fps_to", 29.97))
    assert preset.description.startswith("Convert animation made at 24 fps")
    settings.factor = 1.5
    path = library.save("retime", "Slower", settings, "One and a half times as long")
    assert path.parent == library.user_folder("retime") and "Slower" in library.names("retime")
    settings.factor = 1.0
    library.apply("retime", "slower", settings)
    assert settings.factor == 1.5
    assert library.remove("retime", "Slower") == path and not path.exists()
    known = ", ".join(family.id for family in library.families())
    assert {"interpolation", "retime"} <= set(known.split(", "))
    with pytest.raises(ValueError, match=re.escape(f"family: there is no preset family 'nope' (families: {known})")):
        library.names("nope")


def test_the_preset_menus_list_shipped_presets_then_the_users(keyrig, scene, user_presets) -> None:
    scene.keyrig_interpolation.tension = 0.2
    bpy.ops.keyrig.preset_add(family="interpolation", name="A Mine")
    apply_rna = bpy.ops.keyrig.preset_apply.get_rna_type().properties
    for family in FAMILIES:
        menu = getattr(bpy.types, f"KEYRIG_MT_{family}_presets")
        assert menu.family is keyrig.preset_library.family(family)
        layout = RecordingLayout()
        menu.draw(SimpleNamespace(layout=layout, family=menu.family), bpy.context)
        buttons = layout.calls["operator"]
        assert [text for _, text, _, _ in buttons] == keyrig.preset_library.names(family)
        for idname, text, _, button in buttons:
            assert idname == "keyrig.preset_apply" and vars(button) == {"family": family, "name": text}
            assert set(vars(button)) <= set(apply_rna.keys())
    assert keyrig.preset_library.names("interpolation")[-1] == "A Mine"


def _panels(keyrig) -> list[type]:
    return [cls for module in (keyrig.interpolate_ui, keyrig.retime_ui) for cls in module.CLASSES
            if hasattr(cls, "draw_header_preset")]


def test_each_panel_header_has_the_preset_menu_with_add_and_remove(keyrig, scene, user_presets) -> None:
    panels = _panels(keyrig)
    assert sorted(cls.__name__ for cls in panels) == [
        "KEYRIG_PT_dope_sheet_interpolate", "KEYRIG_PT_dope_sheet_retime",
        "KEYRIG_PT_graph_interpolate", "KEYRIG_PT_graph_retime"]
    icons = bpy.types.UILayout.bl_rna.functions["label"].parameters["icon"].enum_items.keys()
    for cls in panels:
        family = "interpolation" if "interpolate" in cls.__name__ else "retime"
        for active, removable in (("Snappy" if family == "interpolation" else "Film 24 to 30", False), ("Own", True)):
            if removable:
                assert bpy.ops.keyrig.preset_add(family=family, name=active) == {"FINISHED"}
            else:
                assert bpy.ops.keyrig.preset_apply(family=family, name=active) == {"FINISHED"}
            layout = HeaderLayout()
            cls.draw_header_preset(SimpleNamespace(layout=layout), bpy.context)
            (menu, add, remove) = layout.calls
            assert menu[:4] == ("menu", f"KEYRIG_MT_{family}_presets", active, "PRESET")
            assert hasattr(bpy.types, menu[1])
            assert (add[1], add[3], vars(add[4])) == ("keyrig.preset_add", "ADD", {"family": family})
            assert (remove[1], remove[3], vars(remove[4])) == ("keyrig.preset_remove", "REMOVE", {"family": family, "name": active})
            # Shipped presets are read-only: − is greyed out for them.
            assert remove[5].enabled is removable
            assert {menu[3], add[3], remove[3]} <= set(icons)
        bpy.ops.keyrig.preset_remove(family=family, name="Own")


def test_tooltips_are_the_preset_descriptions(keyrig, scene) -> None:
    description = keyrig.preset_library.load("interpolation", "Snappy").description
    assert keyrig.preset_library.KEYRIG_OT_preset_apply.description(
        bpy.context, SimpleNamespace(family="interpolation", name="Snappy")) == description
    assert keyrig.interpolate.KEYRIG_OT_interpolate.description(bpy.context, SimpleNamespace(preset="Snappy")) == description
    fps = keyrig.retime.KEYRIG_OT_retime_fps
    assert fps.description(bpy.context, SimpleNamespace(preset="Film 24 to 30")).startswith(
        "Convert animation made at 24 fps (film) to 30 fps")
    # No preset: Blender shows the operator's own description instead of an empty string.
    assert fps.description(bpy.context, SimpleNamespace(preset="")) == ""
    assert bpy.ops.keyrig.retime_fps.get_rna_type().description.startswith("Convert between frame rates")
    assert keyrig.interpolate.KEYRIG_OT_interpolate.description(bpy.context, SimpleNamespace(preset="Nope")).startswith(
        "Cannot use this preset: name: there is no preset 'Nope'")


def test_save_and_remove_say_which_family_and_which_preset(keyrig, scene) -> None:
    library = keyrig.preset_library
    save = library.KEYRIG_OT_preset_add.description(bpy.context, SimpleNamespace(family="retime"))
    assert save == "Save the Retime settings as a user preset"
    remove = library.KEYRIG_OT_preset_remove.description(bpy.context, SimpleNamespace(family="ffd", name="Squash"))
    assert remove == "Remove the user preset 'Squash' (FFD), deleting its file"
    # The button greyed out with no preset shown keeps the operator's own description.
    assert library.KEYRIG_OT_preset_remove.description(
        bpy.context, SimpleNamespace(family="ffd", name="")) == library.KEYRIG_OT_preset_remove.__doc__
