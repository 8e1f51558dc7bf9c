"""The batch CLI (``blender -c keyrig``) through its registered callback, ``pipeline.main``, with
arguments: every file it writes matches the same operator run on that file in this session, key by
key; bad arguments change nothing.  The real ``blender -c`` command is test_pipeline_binary.py."""

from __future__ import annotations

import io
import json
import shutil
import sys
from pathlib import Path

import bpy
import pytest
import shot_folder

FPS_TO_PAL = ["retime-fps", "--from", "24", "--to", "25"]


@pytest.fixture(scope="module")
def folder(keyrig, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Seven shots (nested folders, linked library and texture, NLA, an FFD, compressed and not, the
    last one corrupt) under ``<folder>/shots``, made once and never changed by the tests."""
    root = tmp_path_factory.mktemp("pipeline")
    shot_folder.shots(root, count=7)
    return root


@pytest.fixture
def shots(folder: Path, tmp_path: Path) -> Path:
    """A copy of the folder of shots each test may change."""
    copy = tmp_path / "work"
    shutil.copytree(folder, copy)
    return copy


def tree(root: Path) -> dict[str, bytes]:
    return {str(path.relative_to(root)): path.read_bytes() for path in sorted(root.rglob("*")) if path.is_file()}


def retimed_by_operator(path: Path, **options) -> dict:
    """The animation of ``path`` after the Whole Scene retime, run here as a script runs it."""
    bpy.ops.wm.open_mainfile(filepath=str(path), use_scripts=False)
    assert bpy.ops.keyrig.retime_fps(scope="SCENE", **options) == {"FINISHED"}
    return shot_folder.animation()


def test_the_command_is_registered_while_keyrig_is_enabled(keyrig) -> None:
    assert keyrig.pipeline._handle is not None
    assert keyrig.pipeline.COMMAND == "keyrig"


def test_disabling_removes_the_command_once(keyrig) -> None:
    keyrig.pipeline.unregister()
    try:
        assert keyrig.pipeline._handle is None
        keyrig.pipeline.unregister()  # a second time does nothing
    finally:
        keyrig.pipeline.register()
    assert keyrig.pipeline._handle is not None


def test_help_lists_every_command_and_each_commands_options(keyrig, capsys) -> None:
    assert keyrig.pipeline.main(["--help"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("usage: blender -c keyrig")
    for command in ("retime-fps", "retime-scale", "interpolate", "report"):
        assert command in text
    assert keyrig.pipeline.main(["interpolate", "--help"]) == 0
    text = capsys.readouterr().out
    # The operator's own properties, by their own names and values.
    for option in ("--catmull-rom-end", "REPEAT|REFLECT|ZERO", "--tension", "--broken, --no-broken", "--channels"):
        assert option in text


def test_retime_fps_writes_what_the_operator_writes_file_by_file(keyrig, shots: Path, tmp_path: Path) -> None:
    out, report = tmp_path / "delivered", tmp_path / "report.json"
    inputs = sorted((shots / "shots").rglob("*.blend"))
    code = keyrig.pipeline.main([*FPS_TO_PAL, "--output-dir", str(out), "--jobs", "2", "--json", str(report),
                                 str(shots / "shots" / "**" / "*.blend")])
    assert code == keyrig.pipeline.EXIT_FAILED  # the corrupt shot
    files = {Path(entry["input"]).name: entry for entry in json.loads(report.read_text())["files"]}
    assert len(files) == len(inputs) == 7
    corrupt = files.pop("sh0070.blend")
    assert corrupt["status"] == "failed" and "cannot be read" in corrupt["reason"]
    assert "Failed to read blend file 'sh0070.blend'" in corrupt["reason"] and str(shots) not in corrupt["reason"]
    assert not (out / "seq010" / "sh0070.blend").exists()
    for source in [path for path in inputs if path.name != "sh0070.blend"]:
        entry = files[source.name]
        output = out / source.relative_to(shots / "shots")
        assert entry["status"] == "written" and entry["output"] == str(output)
        assert entry["max_deviation"] is not None and entry["seconds"] > 0
        if source.name in ("sh0020.blend", "sh0060.blend"):
            # The ball plays its action through an NLA strip: the strip moves, its keys stay.
            assert entry["keys_moved"] == 0 and entry["strips_moved"] == 1 and "and 1 NLA strip" in entry["message"]
        else:
            assert entry["keys_moved"] == 60 and entry["strips_moved"] == 0
        # Compression is the input's.
        assert keyrig.core.pipeline.read_header(output)[1] == keyrig.core.pipeline.read_header(source)[1]
        expected = retimed_by_operator(source, fps_from=24, fps_to=25)
        written = shot_folder.animation(output)
        assert shot_folder.same(expected, written) == [], source.name
        assert written["fps"] == (25, 1.0)
        # Relative paths were remapped to the new folder: the library and the texture still load.
        for library in bpy.data.libraries:
            assert library.filepath.startswith("//")
            assert Path(bpy.path.abspath(library.filepath)).resolve() == (shots / "assets" / "props.blend").resolve()
        for image in bpy.data.images:
            if image.filepath:
                assert Path(bpy.path.abspath(image.filepath)).resolve() == (shots / "textures" / "wood.png").resolve()
        if source.name == "sh0030.blend":
            assert bpy.data.objects["Crate"].library is not None
        if source.name == "sh0040.blend":
            assert keyrig.ffd_rig.ffd_modifiers(bpy.data.objects["Blob"])
    # Nothing else was written: no temporary file is left.
    assert sorted(path.name for path in out.rglob("*") if path.is_file()) == sorted(
        path.name for path in inputs if path.name != "sh0070.blend")


def test_farm_tasks_of_one_file_each_write_the_tree_one_run_writes(keyrig, shots: Path, tmp_path: Path) -> None:
    out, tree = tmp_path / "delivered", shots / "shots"
    sources = [tree / "seq010" / "sh0010.blend", tree / "seq020" / "alt" / "sh0050.blend"]
    for source in sources:  # as each task of a render farm's job runs it
        assert keyrig.pipeline.main([*FPS_TO_PAL, "--root", str(tree), "--output-dir", str(out), str(source)]) == 0
    for source in sources:
        expected = retimed_by_operator(source, fps_from=24, fps_to=25)
        assert shot_folder.same(expected, shot_folder.animation(out / source.relative_to(tree))) == []


def test_dry_run_and_report_write_nothing(keyrig, shots: Path, tmp_path: Path, capsys) -> None:
    before = tree(shots)
    pattern = str(shots / "shots" / "**" / "*.blend")
    assert keyrig.pipeline.main([*FPS_TO_PAL, "--dry-run", pattern]) == keyrig.pipeline.EXIT_FAILED
    lines = capsys.readouterr().out.splitlines()
    assert sum(" checked " in line and "keys moved" in line for line in lines) == 6
    report = tmp_path / "report.json"
    assert keyrig.pipeline.main(["report", "--json", str(report), pattern]) == keyrig.pipeline.EXIT_FAILED
    assert tree(shots) == before
    entries = {Path(entry["input"]).name: entry for entry in json.loads(report.read_text())["files"]}
    scene = entries["sh0020.blend"]["scene"]
    assert scene["fps"] == 24 and scene["range"] == [1001, 1100] and scene["nla_strips"] == 1
    assert scene["fcurves"] == 6 and scene["keys"] == 60 and scene["ffds"] == 0
    assert entries["sh0040.blend"]["scene"]["ffds"] == 1
    assert entries["sh0070.blend"]["status"] == "failed"


def test_skipped_channels_are_named_in_the_report_and_the_report_lists_what_keyrig_leaves(
        keyrig, shots: Path, tmp_path: Path) -> None:
    source = shots / "shots" / "seq010" / "sh0010.blend"
    bpy.ops.wm.open_mainfile(filepath=str(source), use_scripts=False)
    locked = next(fcurve for fcurve in shot_folder.fcurves_of(bpy.data.objects["Ball"].animation_data.action)
                  if fcurve.data_path == "location" and fcurve.array_index == 1)
    locked.lock = True
    bpy.ops.wm.save_mainfile()
    label = keyrig.anim_data.curve_label(locked)
    report = tmp_path / "report.json"
    assert keyrig.pipeline.main([*FPS_TO_PAL, "--dry-run", "--json", str(report), str(source)]) == 0
    (entry,) = json.loads(report.read_text())["files"]
    assert entry["skipped_channels"] == [{"channel": label, "reason": "locked"}]
    assert entry["keys_moved"] == 50  # the other five channels' 10 keys each
    assert keyrig.pipeline.main(["report", "--json", str(report), str(source)]) == 0
    (entry,) = json.loads(report.read_text())["files"]
    assert entry["scene"]["refusals"] == ["retiming skipped 1 locked F-curve", "interpolation skipped 1 locked F-curve"]


def test_a_terminal_sees_the_running_count_and_the_time_left(keyrig, shots: Path, monkeypatch, capsys) -> None:
    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    terminal = Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    sources = [str(path) for path in sorted((shots / "shots" / "seq030").glob("*.blend"))]
    assert keyrig.pipeline.main([*FPS_TO_PAL, "--dry-run", *sources]) == 0
    shown = terminal.getvalue()
    # The count is rewritten in place between the lines, and cleared at the end.
    assert "\r\x1b[K1/2 files, about 0:0" in shown and " left" in shown and shown.endswith("\r\x1b[K")
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[:2] for line in lines[:2]] == [["[1/2]", "checked"], ["[2/2]", "checked"]]


def test_files_in_use_newer_or_at_another_rate_are_left_alone(keyrig, shots: Path, tmp_path: Path) -> None:
    folder = shots / "shots" / "seq010"
    first, second = sorted(folder.glob("*.blend"))[:2]
    Path(f"{first}@").write_bytes(b"")  # a Blender is saving it
    header = bytearray(second.read_bytes())
    header[:17] = b"BLENDER17-01v0999"  # saved by Blender 9.99
    second.write_bytes(bytes(header))
    other = shots / "shots" / "seq020" / "sh0020.blend"
    out, report = tmp_path / "out", tmp_path / "report.json"
    code = keyrig.pipeline.main(["retime-fps", "--from", "30", "--to", "25", "--output-dir", str(out),
                                 "--json", str(report), str(first), str(second), str(other)])
    assert code == keyrig.pipeline.EXIT_FAILED
    results = [(entry["status"], entry["reason"]) for entry in json.loads(report.read_text())["files"]]
    assert results[0][0] == "skipped" and "is saving it" in results[0][1]
    assert results[1][0] == "refused" and "Blender 9.99, newer than this Blender" in results[1][1]
    assert results[2][0] == "skipped" and "runs at 24 fps, not --from 30" in results[2][1]
    assert not out.exists() or not any(out.rglob("*.blend"))


def test_in_place_interpolation_of_matching_channels_matches_the_operator(keyrig, shots: Path) -> None:
    source = shots / "shots" / "seq010" / "sh0010.blend"
    reference = shots / "reference.blend"
    shutil.copy(source, reference)
    code = keyrig.pipeline.main(["interpolate", "--mode", "natural", "--natural-end", "NOT_A_KNOT",
                                 "--objects", "Ba?l", "--channels", "location*", "--in-place", str(source)])
    assert code == keyrig.pipeline.EXIT_OK
    bpy.ops.wm.open_mainfile(filepath=str(reference), use_scripts=False)
    untouched = shot_folder.animation()
    with bpy.context.temp_override(selected_objects=[bpy.data.objects["Ball"]]):
        assert bpy.ops.keyrig.interpolate(mode="NATURAL", natural_end="NOT_A_KNOT", scope="OBJECTS",
                                          channels="location*") == {"FINISHED"}
    expected = shot_folder.animation()
    written = shot_folder.animation(source)
    assert shot_folder.same(expected, written) == []
    # Only the location channels changed.
    changed = {name[1] for name in expected if isinstance(name, tuple)
               and not (untouched[name] == expected[name]).all()}
    assert changed == {"location"}


def test_a_preset_gives_the_operators_values(keyrig, shots: Path, tmp_path: Path) -> None:
    source = shots / "shots" / "seq020" / "sh0020.blend"
    out = tmp_path / "out"
    assert keyrig.pipeline.main(["retime-fps", "--preset", "Film 24 to PAL 25", "--snap", "snap",
                                 "--output-dir", str(out), str(source)]) == keyrig.pipeline.EXIT_OK
    expected = retimed_by_operator(source, fps_from=24, fps_to=25, subframes="SNAP")
    assert shot_folder.same(expected, shot_folder.animation(out / source.name)) == []


@pytest.mark.parametrize("arguments, message", [
    (["retime-fps", "--to", "25", "--output-dir", "{out}", "{shots}/nothing/**/*.blend"], "files: nothing matches"),
    (["retime-fps", "--to", "25", "--output-dir", "{out}", "{shots}/notes.txt"], "is not a .blend file"),
    (["retime-fps", "--to", "25", "--output-dir", "{shots}/notes.txt/out", "{shots}/shots/**/*.blend"],
     "is a file, not a folder"),
    (["retime-fps", "--to", "25", "--output-dir", "/proc/keyrig", "{shots}/shots/**/*.blend"], "cannot write in /proc"),
    (["retime-fps", "--to", "25", "--output-dir", "{shots}/shots/seq010/out", "{shots}/shots/**/*.blend"],
     "is inside the input tree"),
    (["retime-fps", "--to", "25", "--in-place", "--output-dir", "{out}", "{shots}/shots/**/*.blend"],
     "--in-place and --output-dir: give one of them"),
    (["retime-fps", "--to", "25", "{shots}/shots/**/*.blend"], "say where to write"),
    (["retime-fps", "--output-dir", "{out}", "{shots}/shots/**/*.blend"], "retime-fps needs --to"),
    (["retime-scale", "--factor", "-2", "--output-dir", "{out}", "{shots}/shots/**/*.blend"], "--factor must be > 0"),
    (["interpolate", "--mode", "LINEAR", "--tension", "0.5", "--output-dir", "{out}", "{shots}/shots/**/*.blend"],
     "--tension: not an option of --mode LINEAR"),
    (["report", "--json", "{shots}/notes.txt/report.json", "{shots}/shots/**/*.blend"],
     "--json: {shots}/notes.txt is a file, not a folder"),
    (["report", "--json", "{shots}/shots/seq010/sh0010.blend", "{shots}/shots/**/*.blend"], "is one of the files"),
    (["retime-fps", "--preset", "Film 24 to Mars", "--output-dir", "{out}", "{shots}/shots/**/*.blend"],
     "there is no Retime preset 'Film 24 to Mars' (presets: 30 to Film 24,"),
])
def test_bad_arguments_are_refused_and_nothing_is_written(keyrig, shots: Path, tmp_path: Path, capsys,
                                                          arguments: list[str], message: str) -> None:
    (shots / "notes.txt").write_text("not a shot")
    before = tree(shots)
    out = tmp_path / "out"
    code = keyrig.pipeline.main([argument.format(shots=shots, out=out) for argument in arguments])
    error = capsys.readouterr().err
    assert code == keyrig.pipeline.EXIT_USAGE
    assert error.startswith("keyrig: error: ") and message.format(shots=shots) in error
    assert error.rstrip().endswith("nothing was done")
    assert tree(shots) == before
    assert not out.exists()


def test_an_unusable_option_value_is_argparses_usage_error(keyrig, shots: Path, capsys) -> None:
    code = keyrig.pipeline.main(["retime-fps", "--to", "fast", "--in-place", str(shots / "shots" / "**" / "*.blend")])
    assert code == keyrig.pipeline.EXIT_USAGE
    assert "argument --to: a frame rate above 0, not 'fast'" in capsys.readouterr().err
