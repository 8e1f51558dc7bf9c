"""Broken and malicious presets in Blender: each is refused with a message naming the file and the
key, nothing changes (panel settings, keys), nothing in them ever runs, and names cannot escape
the user presets folder or take a shipped preset's place."""

from __future__ import annotations

import re
from pathlib import Path
from types import SimpleNamespace

import bpy
import pytest

from preset_helpers import shipped_names, user_presets, values_of  # noqa: F401
from recording_layout import RecordingLayout
from test_ffd_modifier import cloud, mesh_object
from test_interpolate import key_ball, snapshot

HEADER = 'keyrig_preset = 1\ndescription = "Broken on purpose"\n\n[values]\n'
TEN_MB = 10 * 1024 * 1024

# The cases (file bytes, what the message says after the file's path).
BROKEN = {
    "python code": (b"import os\nos.system('echo hacked')\n", "is not a TOML preset"),
    "unknown key": ((HEADER + 'mode = "CATMULL_ROM"\ntensoin = 0.5\n').encode(), "unknown key 'tensoin'"),
    "wrong type": ((HEADER + 'mode = "CATMULL_ROM"\ntension = "snappy"\n').encode(), "tension must be a number, got 'snappy'"),
    "out of range": ((HEADER + 'mode = "CATMULL_ROM"\ntension = 2.0\n').encode(), "tension must be in [-1, 1], got 2.0"),
    "int out of range": ((HEADER + 'mode = "STEPPED"\nstep_every = 25\n').encode(), "step_every must be in [1, 24], got 25"),
    "unknown mode": ((HEADER + 'mode = "HYPERSPLINE"\n').encode(), "mode must be one of CATMULL_ROM, NATURAL, BSPLINE"),
    "unknown end": ((HEADER + 'mode = "NATURAL"\nnatural_end = "LOOP"\n').encode(), "natural_end must be one of ZERO_SLOPE"),
    "non-UTF-8 bytes": (HEADER.encode() + b'mode = "LIN\xc0EAR"\n', "is not UTF-8 text (byte 0xc0 at offset"),
    "10 MB": ((HEADER + 'mode = "LINEAR"\n').encode() + b"#" * TEN_MB,
              f"is {len(HEADER) + 16 + TEN_MB} bytes, more than the 65536 a preset may have"),
    "1000-deep array": ((HEADER + "mode = " + "[" * 1000 + "]" * 1000 + "\n").encode(),
                        "nests arrays or inline tables more than 16 deep (line 5)"),
    "30000-part key": ((HEADER + 'mode = "LINEAR"\ntension' + ".a" * 30000 + " = 1\n").encode(),
                       "has a key of more than 16 dotted parts (line 6)"),
    "5000-digit integer": ((HEADER + 'mode = "STEPPED"\nstep_every = ' + "9" * 5000 + "\n").encode(),
                           "is not a TOML preset (a number of more than"),
}


def _toml_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _write(user_presets: Path, family: str, stem: str, data: bytes) -> Path:
    folder = user_presets / family
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{stem}.toml"
    path.write_bytes(data)
    return path


@pytest.mark.parametrize("data, message", BROKEN.values(), ids=BROKEN.keys())
def test_a_broken_preset_is_refused_by_name_and_changes_nothing(keyrig, scene, user_presets, data, message) -> None:
    path = _write(user_presets, "interpolation", "Broken", data)
    settings = scene.keyrig_interpolation
    settings.tension, settings.mode = -0.3, "TCB"
    before = values_of(settings)
    expected = re.escape(f"{path}: {message}")
    with pytest.raises(RuntimeError, match=expected):
        bpy.ops.keyrig.preset_apply(family="interpolation", name="Broken")
    assert values_of(settings) == before
    ball = key_ball(keyrig)
    keys = snapshot(keyrig, ball)
    with pytest.raises(RuntimeError, match=expected + ".*nothing was changed"):
        bpy.ops.keyrig.interpolate(preset="Broken", scope="OBJECTS")
    assert snapshot(keyrig, ball) == keys
    # The menu still lists it; its tooltip says what is wrong.
    assert "Broken" in keyrig.preset_library.names("interpolation")
    assert keyrig.preset_library.describe("interpolation", "Broken").startswith(f"Cannot use this preset: {path}: {message}")


# A 1000-deep value for each family (issue #11): tomllib reads nesting recursively.
DEEP = {
    "interpolation": ("mode = " + "[" * 1000 + "]" * 1000, ("interpolate",)),
    "retime": ("fps_from = " + "{a=" * 1000 + "1" + "}" * 1000, ("retime_scale", "retime_fps", "retime_pins")),
    "ffd": ("resolution = " + "[" * 1000 + "]" * 1000, ("ffd_add",)),
}


@pytest.mark.parametrize("family", DEEP)
def test_a_deeply_nested_preset_is_reported_by_every_tool_and_tooltip(keyrig, scene, user_presets, run, family) -> None:
    text, tools = DEEP[family]
    path = _write(user_presets, family, "Deep", (HEADER + text + "\n").encode())
    message = f"{path}: nests arrays or inline tables more than 16 deep (line 5)"
    target = mesh_object("Blob", cloud()) if family == "ffd" else key_ball(keyrig)
    keys = snapshot(keyrig, target) if family != "ffd" else None
    settings = getattr(scene, keyrig.preset_library.family(family).settings)
    before = values_of(settings)
    for tool in tools:
        options = {} if family == "ffd" else {"scope": "OBJECTS"}
        assert run(tool, preset="Deep", **options) == ({"CANCELLED"}, f"{message}; nothing was changed"), tool
    assert run("preset_apply", family=family, name="Deep") == ({"CANCELLED"}, f"{message}; nothing was changed")
    assert values_of(settings) == before
    assert {obj.name for obj in bpy.data.objects} == {target.name} and not target.modifiers
    if keys is not None:
        assert snapshot(keyrig, target) == keys
    # The menu, and every tooltip that names the preset, say what is wrong instead of raising.
    menu = getattr(bpy.types, f"KEYRIG_MT_{family}_presets")
    menu.draw(SimpleNamespace(layout=RecordingLayout(), family=menu.family), bpy.context)
    tooltip = f"Cannot use this preset: {message}"
    assert keyrig.preset_library.KEYRIG_OT_preset_apply.description(
        bpy.context, SimpleNamespace(family=family, name="Deep")) == tooltip
    for tool in tools:
        assert getattr(bpy.types, f"KEYRIG_OT_{tool}").description(bpy.context, SimpleNamespace(preset="Deep")) == tooltip


def test_a_user_folder_that_is_a_symlink_loop_leaves_the_shipped_presets_working(keyrig, scene, user_presets, run) -> None:
    folder = user_presets / "interpolation"
    user_presets.mkdir(parents=True, exist_ok=True)
    folder.symlink_to(folder)
    result, message = run("preset_add", family="interpolation", name="Mine")
    assert result == {"CANCELLED"} and message.startswith(f"{folder}: presets cannot be saved in this folder (")
    assert message.endswith("; no preset was saved")
    assert run("preset_apply", family="interpolation", name="Snappy")[0] == {"FINISHED"}
    key_ball(keyrig)
    assert run("interpolate", preset="Snappy", scope="OBJECTS")[0] == {"FINISHED"}
    menu = bpy.types.KEYRIG_MT_interpolation_presets
    menu.draw(SimpleNamespace(layout=RecordingLayout(), family=menu.family), bpy.context)
    assert sorted(keyrig.preset_library.names("interpolation")) == shipped_names("interpolation")


def test_values_an_operator_refuses_are_refused_before_any_is_set(keyrig, scene, user_presets) -> None:
    # The first key is fine, the last is not: nothing at all is set.
    _write(user_presets, "retime", "Half_Bad", (HEADER + 'fps_from = 25.0\nsubframes = "ROUND"\n').encode())
    settings = scene.keyrig_retime
    before = values_of(settings)
    with pytest.raises(RuntimeError, match=r"Half_Bad\.toml: subframes must be one of KEEP, SNAP, SNAP_KEEP_COLLIDING"):
        bpy.ops.keyrig.preset_apply(family="retime", name="Half Bad")
    assert values_of(settings) == before
    with pytest.raises(RuntimeError, match=r"Half_Bad\.toml: subframes must be one of"):
        bpy.ops.keyrig.retime_fps(preset="Half Bad", scope="OBJECTS")


@pytest.fixture
def marker(tmp_path: Path) -> Path:
    """A file that appears only if preset content were ever run."""
    path = tmp_path / "preset-content-ran"
    yield path
    assert not path.exists(), "preset content was executed"


def test_python_in_a_preset_file_never_runs(keyrig, scene, user_presets, marker) -> None:
    code = f"import pathlib\npathlib.Path({str(marker)!r}).touch()\n"
    # A Python script named .toml, and one of Blender's own (Python) presets named .toml.
    _write(user_presets, "interpolation", "Evil", code.encode())
    _write(user_presets, "interpolation", "Blender_Style",
           f"import bpy\nbpy.context.scene.keyrig_interpolation.tension = 1.0\n{code}".encode())
    # A Blender (Python) preset as Blender names it is not a KeyRig preset at all.
    (user_presets / "interpolation" / "Evil_py.py").write_text(code)
    key_ball(keyrig)
    settings = scene.keyrig_interpolation
    before = values_of(settings)
    for name in ("Evil", "Blender Style"):
        with pytest.raises(RuntimeError, match="is not a TOML preset"):
            bpy.ops.keyrig.preset_apply(family="interpolation", name=name)
        with pytest.raises(RuntimeError, match="is not a TOML preset"):
            bpy.ops.keyrig.interpolate(preset=name, scope="OBJECTS")
    assert "Evil py" not in keyrig.preset_library.names("interpolation")
    with pytest.raises(RuntimeError, match="there is no preset 'Evil_py'"):
        bpy.ops.keyrig.preset_apply(family="interpolation", name="Evil_py")
    # Drawing the menu and every tooltip reads each file too.
    menu = bpy.types.KEYRIG_MT_interpolation_presets
    menu.draw(SimpleNamespace(layout=RecordingLayout(), family=menu.family), bpy.context)
    for name in keyrig.preset_library.names("interpolation"):
        keyrig.preset_library.describe("interpolation", name)
    assert values_of(settings) == before


def test_python_in_a_preset_value_is_refused_or_kept_as_plain_text(keyrig, scene, user_presets, marker) -> None:
    code = f"__import__('pathlib').Path({str(marker)!r}).touch()"
    _write(user_presets, "interpolation", "Evil_Mode", (HEADER + f"mode = {_toml_string(code)}\n").encode())
    with pytest.raises(RuntimeError, match="mode must be one of"):
        bpy.ops.keyrig.preset_apply(family="interpolation", name="Evil Mode")
    # A text property takes any text, and keeps it as text.
    _write(user_presets, "retime", "Evil_Text", (HEADER + f"exclude = {_toml_string(code)}\n").encode())
    assert bpy.ops.keyrig.preset_apply(family="retime", name="Evil Text") == {"FINISHED"}
    assert scene.keyrig_retime.exclude == code


@pytest.mark.parametrize("name", ["Snappy", "snappy", "SNAPPY", " Snappy ", "Stepped_on_Twos", "stepped on twos"])
def test_a_user_preset_may_not_take_a_shipped_presets_name(keyrig, scene, user_presets, name) -> None:
    shipped = keyrig.preset_library.SHIPPED / "interpolation"
    files_before = sorted(path.name for path in shipped.iterdir())
    with pytest.raises(RuntimeError, match=r"is a shipped preset, which is read-only; choose another name"):
        bpy.ops.keyrig.preset_add(family="interpolation", name=name)
    assert not (user_presets / "interpolation").exists() or not any((user_presets / "interpolation").iterdir())
    assert sorted(path.name for path in shipped.iterdir()) == files_before
    with pytest.raises(RuntimeError, match=r"is a shipped preset, which is read-only"):
        bpy.ops.keyrig.preset_remove(family="interpolation", name=name)
    assert sorted(path.name for path in shipped.iterdir()) == files_before


TRAVERSALS = ["../x", "../../x", "..", "../interpolation/Snappy", "..\\x", "/tmp/x", "sub/x", "C:\\x", "", "   ",
              "CON", "nul", ".x", "COM\u00b9", "lpt\u00b3.txt", "COM0"]


@pytest.mark.parametrize("name", TRAVERSALS)
def test_a_preset_name_cannot_leave_the_user_presets_folder(keyrig, scene, user_presets, name) -> None:
    key_ball(keyrig)
    extension_user = user_presets.parent
    files_before = sorted(str(path) for path in extension_user.rglob("*"))
    for operator in (bpy.ops.keyrig.preset_add, bpy.ops.keyrig.preset_remove, bpy.ops.keyrig.preset_apply):
        with pytest.raises(RuntimeError, match="Error: name"):
            operator(family="interpolation", name=name)
    if name:  # preset="" means no preset
        with pytest.raises(RuntimeError, match="Error: name"):
            bpy.ops.keyrig.interpolate(preset=name, scope="OBJECTS")
    assert sorted(str(path) for path in extension_user.rglob("*")) == files_before
    assert not (user_presets / "x.toml").exists() and not Path("/tmp/x.toml").exists()


@pytest.mark.parametrize("family", ["../interpolation", "", "nope", "interpolation/..", "os.system"])
def test_an_unknown_family_is_refused(keyrig, scene, family) -> None:
    known = ", ".join(each.id for each in keyrig.preset_library.families())
    with pytest.raises(RuntimeError, match=re.escape(f"family: there is no preset family {family!r} (families: {known})")):
        bpy.ops.keyrig.preset_apply(family=family, name="Snappy")


def test_presets_never_write_into_the_extension_folder(keyrig, scene, user_presets) -> None:
    package = Path(keyrig.__file__).parent

    def listing() -> dict[str, int]:
        return {str(path.relative_to(package)): path.stat().st_mtime_ns for path in package.rglob("*")
                if "__pycache__" not in path.parts}

    before = listing()
    assert bpy.ops.keyrig.preset_add(family="interpolation", name="Mine") == {"FINISHED"}
    assert bpy.ops.keyrig.preset_apply(family="interpolation", name="Mine") == {"FINISHED"}
    assert bpy.ops.keyrig.preset_remove(family="interpolation", name="Mine") == {"FINISHED"}
    assert listing() == before
    assert not user_presets.resolve().is_relative_to(package.resolve())
