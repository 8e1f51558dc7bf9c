"""Specification of core.presets: the TOML preset format, names, and a family's two folders.

The schema here is written by hand the way the Blender layer derives one from RNA (an enum, a
float and an int with hard limits, a bool, a string, a float vector), so none of this needs
Blender.  Every refusal is a ValueError naming the file and, where there is one, the key.
"""

from __future__ import annotations

import ast
import errno
import math
import os
import re
import struct
import subprocess
import sys
from pathlib import Path

import pytest

from core import presets

ADDON = Path(__file__).resolve().parents[2] / "addon"

SCHEMA = presets.Schema((
    presets.Field("mode", "ENUM", choices=("CATMULL_ROM", "NATURAL", "LINEAR")),
    presets.Field("tension", "FLOAT", minimum=-1.0, maximum=1.0),
    presets.Field("step_every", "INT", minimum=1, maximum=24),
    presets.Field("broken", "BOOLEAN"),
    presets.Field("exclude", "STRING"),
    presets.Field("label", "STRING", max_bytes=8),
    presets.Field("offset", "FLOAT", length=3, minimum=-3.4028234663852886e38, maximum=3.4028234663852886e38),
))

GOOD = b"""\
keyrig_preset = 1
description = "Cardinal spline, a little tense"

[values]
mode = "CATMULL_ROM"
tension = 0.25
step_every = 3
broken = true
offset = [1, 2.5, -3]
"""


def _bits(value: float) -> bytes:
    return struct.pack("<d", value)


def test_a_preset_reads_as_its_description_and_values() -> None:
    description, values = presets.parse(GOOD, SCHEMA, "Tense.toml")
    assert description == "Cardinal spline, a little tense"
    assert values == {"mode": "CATMULL_ROM", "tension": 0.25, "step_every": 3, "broken": True,
                      "offset": (1.0, 2.5, -3.0)}
    # Integers are accepted where a float is declared, and become floats.
    assert all(type(value) is float for value in values["offset"]) and type(values["step_every"]) is int


def test_a_byte_order_mark_and_an_empty_description_are_accepted() -> None:
    description, values = presets.parse(b"\xef\xbb\xbfkeyrig_preset = 1\n[values]\nmode = 'LINEAR'\n", SCHEMA, "x.toml")
    assert (description, values) == ("", {"mode": "LINEAR"})


TRICKY_FLOATS = [1 / 3, 0.1, -0.0, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, 0.6666666865348816,
                 1e16, 123456789.123456789, -2.5e-7]


@pytest.mark.parametrize("number", TRICKY_FLOATS, ids=repr)
def test_written_floats_read_back_bit_for_bit(number: float) -> None:
    schema = presets.Schema((presets.Field("x", "FLOAT"), presets.Field("v", "FLOAT", length=2)))
    text = presets.dumps("", {"x": number, "v": (number, -number)})
    _, values = presets.parse(text.encode(), schema, "x.toml")
    assert _bits(values["x"]) == _bits(number)
    assert [_bits(item) for item in values["v"]] == [_bits(number), _bits(-number)]


@pytest.mark.parametrize("text", [
    'quote " and backslash \\ and tab \t',
    "newline \n, carriage return \r, form feed \f, backspace \b",
    "control \x01\x1f and delete \x7f",
    "ünïcødé → 24 fps, emoji 🎞",
    "'''\"\"\" triple quotes",
    "",
])
def test_written_strings_read_back_exactly(text: str) -> None:
    written = presets.dumps("One line: " + text.replace("\n", " ").replace("\r", " "), {"exclude": text, "broken": False})
    description, values = presets.parse(written.encode("utf-8"), SCHEMA, "x.toml")
    assert values == {"exclude": text, "broken": False}
    assert description.startswith("One line: ")


def test_the_writer_refuses_what_toml_cannot_hold() -> None:
    with pytest.raises(ValueError, match="value must be finite"):
        presets.dumps("", {"tension": math.nan})
    with pytest.raises(ValueError, match="value must be a bool, number, string or list"):
        presets.dumps("", {"tension": None})


def _preset(values: str, head: str = "keyrig_preset = 1\n") -> bytes:
    return (head + "[values]\n" + values + "\n").encode()


# (file content, what the message must say after "Broken.toml: ").
BAD_FILES = {
    "python code": (b"import os\nos.system('touch /tmp/keyrig-marker')\n", "is not a TOML preset"),
    "a Blender preset": (b"import bpy\nbpy.context.scene.keyrig_interpolation.tension = 1.0\n", "is not a TOML preset"),
    "unknown key": (_preset("mode = 'LINEAR'\ntensoin = 0.5"), "unknown key 'tensoin' (known: mode, tension,"),
    "unknown top-level key": (b"keyrig_preset = 1\nrun = 'rm -rf /'\n[values]\nmode = 'LINEAR'\n",
                              "unknown key 'run' (a preset holds keyrig_preset, description and a [values] table)"),
    "string for a float": (_preset("tension = 'high'"), "tension must be a number, got 'high'"),
    "bool for a float": (_preset("tension = true"), "tension must be a number, got True"),
    "float for an int": (_preset("step_every = 2.5"), "step_every must be an integer, got 2.5"),
    "int for a bool": (_preset("broken = 1"), "broken must be true or false, got 1"),
    "number for an enum": (_preset("mode = 3"), "mode must be a string, got 3"),
    "table for a float": (_preset("tension = { value = 0.5 }"), "tension must be a number, got {'value': 0.5}"),
    "date for a float": (_preset("tension = 1979-05-27"), "tension must be a number, got datetime.date(1979, 5, 27)"),
    "short vector": (_preset("offset = [1.0, 2.0]"), "offset must be a list of 3 values, got [1.0, 2.0]"),
    "bad vector item": (_preset("offset = [1.0, 'x', 2.0]"), "offset[1] must be a number, got 'x'"),
    "above the range": (_preset("tension = 1.5"), "tension must be in [-1, 1], got 1.5"),
    "below the range": (_preset("step_every = 0"), "step_every must be in [1, 24], got 0"),
    "nan": (_preset("tension = nan"), "tension must be in [-1, 1], got nan"),
    "infinity": (_preset("offset = [inf, 0, 0]"), "offset[0] must be in [-3.40282e+38, 3.40282e+38], got inf"),
    "huge integer": (_preset("step_every = 99999999999999999999"), "step_every must be in [1, 24], got 99999999999999999999"),
    "beyond float32": (_preset("offset = [0, 0, 1e39]"), "offset[2] must be in [-3.40282e+38, 3.40282e+38], got 1e+39"),
    "unknown mode": (_preset("mode = 'HYPERSPLINE'"), "mode must be one of CATMULL_ROM, NATURAL, LINEAR, got 'HYPERSPLINE'"),
    "python in an enum": (_preset("mode = \"__import__('os').system('touch x')\""),
                          "mode must be one of CATMULL_ROM, NATURAL, LINEAR, got \"__import__('os')"),
    "NUL in a string": (_preset('exclude = "a\\u0000b"'), "exclude must not hold a NUL character"),
    "string too long": (_preset('label = "ünïcødé"'), "label must be at most 8 bytes long"),
    "non-UTF-8 bytes": (b"keyrig_preset = 1\ndescription = \"caf\xe9\"\n", "is not UTF-8 text (byte 0xe9 at offset 36)"),
    "UTF-16": ("keyrig_preset = 1".encode("utf-16"), "is not UTF-8 text (byte 0xff at offset 0)"),
    "no format version": (b"[values]\nmode = 'LINEAR'\n", "keyrig_preset is missing"),
    "another format version": (_preset("mode = 'LINEAR'", "keyrig_preset = 2\n"), "keyrig_preset must be 1, got 2"),
    "format version true": (_preset("mode = 'LINEAR'", "keyrig_preset = true\n"), "keyrig_preset must be 1, got True"),
    "no values": (b"keyrig_preset = 1\n", "values is missing"),
    "empty values": (_preset(""), "values must set at least one property"),
    "values not a table": (b"keyrig_preset = 1\nvalues = 3\n", "values must be a table of property = value, got 3"),
    "two-line description": (b'keyrig_preset = 1\ndescription = "a\\nb"\n[values]\nmode = "LINEAR"\n',
                             "description must be one line"),
    "description not a string": (b"keyrig_preset = 1\ndescription = 1\n[values]\nmode = 'LINEAR'\n",
                                 "description must be a string, got 1"),
    "duplicate key": (_preset("tension = 0.1\ntension = 0.2"), "is not a TOML preset"),
    "duplicate table": (_preset("mode = 'LINEAR'") + b"[values]\ntension = 0.2\n", "is not a TOML preset"),
    "NUL byte": (_preset("mode = 'LINEAR'\x00"), "is not a TOML preset"),
    "two byte-order marks": (b"\xef\xbb\xbf" + _preset("mode = 'LINEAR'", "\ufeffkeyrig_preset = 1\n"), "is not a TOML preset"),
    "1e400": (_preset("tension = 1e400"), "tension must be in [-1, 1], got inf"),
    "-1e400 in a vector": (_preset("offset = [0, -1e400, 0]"), "offset[1] must be in [-3.40282e+38, 3.40282e+38], got -inf"),
    # Python 3.11+ refuses to read an int of more than sys.get_int_max_str_digits() digits.
    "5000-digit integer": (_preset("step_every = " + "9" * 5000), "is not a TOML preset (a number of more than "),
    "5000-digit format version": (_preset("mode = 'LINEAR'", f"keyrig_preset = {'1' * 5000}\n"),
                                  "is not a TOML preset (a number of more than "),
    # tomllib reads nested arrays and inline tables recursively: 1000 levels exhaust the stack.
    "1000-deep array": (_preset("mode = " + "[" * 1000 + "]" * 1000), "nests arrays or inline tables more than 16 deep (line 3)"),
    "1000-deep inline table": (_preset("tension = " + "{a=" * 1000 + "1" + "}" * 1000),
                               "nests arrays or inline tables more than 16 deep (line 3)"),
    "1000-deep description": (b"keyrig_preset = 1\ndescription = " + b"[" * 1000 + b"]" * 1000, "nests arrays or inline tables"),
    "1000-deep unterminated value": (_preset("mode = 'LINEAR'") + b"z = " + b"[{x=" * 500, "nests arrays or inline tables"),
    "16-deep vector item": (_preset("offset = [" + "[" * 15 + "]" * 15 + ", 0, 0]"), "offset[0] must be a number, got [[[["),
    "17-deep vector item": (_preset("offset = [" + "[" * 16 + "]" * 16 + ", 0, 0]"), "nests arrays or inline tables"),
    # Dotted keys nest tables without brackets, and tomllib takes a minute over a 64 KB one.
    "30000-part key": (_preset("tension" + ".a" * 30000 + " = 1"), "has a key of more than 16 dotted parts (line 3)"),
    "17-part key": (_preset("tension" + ".a" * 16 + " = 1"), "has a key of more than 16 dotted parts (line 3)"),
    "30000-part table header": (_preset("mode = 'LINEAR'") + b"[values.tension" + b".a" * 30000 + b"]\n",
                                "has a key of more than 16 dotted parts (line 4)"),
    "30000-part description": (b"keyrig_preset = 1\ndescription" + b".a" * 30000 + b" = 1\n[values]\nmode = 'LINEAR'\n",
                               "has a key of more than 16 dotted parts (line 2)"),
    "tables 30 deep": (_preset("tension" + ".a" * 15 + " = {" + "a." * 14 + "a = 1}"),
                       "tension must be a number, got {'a': {'a': {'a': {'a': {...}}}}}"),
    "10 MB": (GOOD + b"#" * (10 * 1024 * 1024), f"is {len(GOOD) + 10 * 1024 * 1024} bytes, more than the 65536"),
}


@pytest.mark.parametrize("data, message", BAD_FILES.values(), ids=BAD_FILES.keys())
def test_bad_files_are_refused_naming_the_file_and_the_key(data: bytes, message: str) -> None:
    with pytest.raises(ValueError) as error:
        presets.parse(data, SCHEMA, "Broken.toml")
    assert str(error.value).startswith(f"Broken.toml: {message}"), str(error.value)
    assert len(str(error.value)) < 400


def test_brackets_and_dotted_words_in_strings_and_comments_are_not_nesting() -> None:
    schema = presets.Schema(tuple(presets.Field(name, "STRING") for name in "abcd"))
    deep = "[{" * 20 + " a" + ".a" * 20
    text = "\n".join([
        f"keyrig_preset = 1  # {deep}",
        f'description = "{deep} \\" {deep}"',
        f"[values]  # {deep}",
        f"a = '{deep}'",
        f'b = """{deep}\\"""{deep}""""',
        f"c = '''{deep}\n{deep}''''",
        f'd = "# {deep}"  # {deep}',
    ])
    description, values = presets.parse(text.encode(), schema, "x.toml")
    assert description == f'{deep} " {deep}'
    # math to illustrate: \""" is a quote and two more; a closing """" holds one quote before the three.
    assert values == {"a": deep, "b": f'{deep}"""{deep}"', "c": f"{deep}\n{deep}'", "d": f"# {deep}"}


def test_a_string_of_python_is_only_ever_text() -> None:
    code = "__import__('os').system('touch /tmp/keyrig-marker')"
    _, values = presets.parse(_preset(f'exclude = "{code}"'), SCHEMA, "x.toml")
    assert values == {"exclude": code}


def test_size_is_checked_before_a_byte_is_read(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "Huge.toml"
    with path.open("wb") as handle:
        handle.truncate(10 * 1024 * 1024)

    def never(*args, **kwargs):
        raise AssertionError("the file was opened")

    monkeypatch.setattr(presets, "open", never, raising=False)
    with pytest.raises(ValueError, match=r"Huge\.toml: is 10485760 bytes, more than the 65536 a preset may have"):
        presets.read(path, SCHEMA)


def test_read_refuses_what_is_not_a_regular_file(tmp_path: Path) -> None:
    (tmp_path / "Folder.toml").mkdir()
    with pytest.raises(ValueError, match=r"Folder\.toml: is not a regular file"):
        presets.read(tmp_path / "Folder.toml", SCHEMA)
    with pytest.raises(ValueError, match=r"Missing\.toml: cannot be read"):
        presets.read(tmp_path / "Missing.toml", SCHEMA)


def test_read_refuses_a_symlink_loop_and_an_unreadable_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    loop = tmp_path / "Loop.toml"
    loop.symlink_to(loop)
    with pytest.raises(ValueError, match=rf"Loop\.toml: cannot be read \({os.strerror(errno.ELOOP)}\)"):
        presets.read(loop, SCHEMA)
    library = presets.Library(tmp_path / "shipped", tmp_path)
    assert library.entries() == []
    # Tests run as root, whom chmod does not stop: the refusal open() gives anyone else is simulated.
    (tmp_path / "Locked.toml").write_bytes(GOOD)

    def refused(*args, **kwargs):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))

    monkeypatch.setattr(presets, "open", refused, raising=False)
    with pytest.raises(ValueError, match=rf"Locked\.toml: cannot be read \({os.strerror(errno.EACCES)}\)"):
        presets.read(tmp_path / "Locked.toml", SCHEMA)


@pytest.mark.parametrize("name, canonical", [
    ("Snappy", "Snappy"),
    ("Stepped_on_Twos", "Stepped on Twos"),
    ("  Ease   In-Out  ", "Ease In-Out"),
    ("Film 24 to NTSC 29.97", "Film 24 to NTSC 29.97"),
    ("Ballon+1", "Ballon+1"),
    ("Überschwung 2", "Überschwung 2"),
    ("Console", "Console"),
])
def test_names_are_canonical(name: str, canonical: str) -> None:
    assert presets.preset_name(name) == canonical
    assert presets.file_name(name) == canonical.replace(" ", "_") + ".toml"


@pytest.mark.parametrize("name, message", [
    ("../x", r"name may hold only letters, digits, spaces and - \. \+, got '\.\./x' \(with '/'\)"),
    ("..\\x", r"with '\\\\'"),
    ("/etc/passwd", "with '/'"),
    ("a/b", "with '/'"),
    ("C:x", "with ':'"),
    ("x\x00y", r"with '\\x00'"),
    ("x*", r"with '\*'"),
    ("..", "must not start or end with a dot"),
    (".hidden", "must not start or end with a dot"),
    ("trailing.", "must not start or end with a dot"),
    ("a..b", "or hold '..'"),
    ("", "name must not be empty"),
    ("   ", "name must not be empty"),
    ("___", "name must not be empty"),
    ("CON", "name 'CON' is reserved for a device on Windows"),
    ("nul.txt", "reserved for a device"),
    ("com1", "reserved for a device"),
    ("LPT9 ", "reserved for a device"),
    ("COM0", "name 'COM0' is reserved for a device on Windows"),
    ("lpt0.toml", "reserved for a device"),
    ("COM\u00b9", "name 'COM\u00b9' is reserved for a device on Windows"),
    ("com\u00b2", "reserved for a device"),
    ("Lpt\u00b3.txt", "reserved for a device"),
    ("LPT\u00b9 .tar.gz", "reserved for a device"),
    ("x" * 65, "name must be at most 64 characters, got 65"),
    (None, "name must be a string, got None"),
])
def test_unsafe_names_are_refused(name, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        presets.preset_name(name)


def _library(tmp_path: Path) -> presets.Library:
    shipped, user = tmp_path / "shipped", tmp_path / "user"
    shipped.mkdir()
    for stem, mode in (("Spline", "CATMULL_ROM"), ("Preset_10", "LINEAR"), ("Preset_9", "LINEAR"), ("Linear", "LINEAR")):
        (shipped / f"{stem}.toml").write_bytes(_preset(f"mode = '{mode}'"))
    (shipped / "README.md").write_text("not a preset")
    (shipped / ".hidden.toml").write_bytes(_preset("mode = 'LINEAR'"))
    (shipped / "CON.toml").write_bytes(_preset("mode = 'LINEAR'"))
    (shipped / "LPT\u00b2.toml").write_bytes(_preset("mode = 'LINEAR'"))
    return presets.Library(shipped, user)


def _files(folder: Path) -> dict[str, bytes]:
    return {str(path.relative_to(folder)): path.read_bytes() for path in folder.rglob("*") if path.is_file()}


def test_a_library_lists_shipped_presets_then_the_users_in_natural_order(tmp_path: Path) -> None:
    library = _library(tmp_path)
    assert [entry.name for entry in library.entries()] == ["Linear", "Preset 9", "Preset 10", "Spline"]
    library.user.mkdir()
    (library.user / "Mine.toml").write_bytes(_preset("mode = 'NATURAL'"))
    (library.user / "spline.toml").write_bytes(_preset("mode = 'NATURAL'"))  # hidden: a shipped name
    (library.user / "notes.txt").write_text("ignored")
    (library.user / "Sub.toml").mkdir()
    entries = library.entries()
    assert [(entry.name, entry.shipped) for entry in entries] == [
        ("Linear", True), ("Preset 9", True), ("Preset 10", True), ("Spline", True), ("Mine", False)]
    assert library.find("SPLINE").path == library.shipped / "Spline.toml"
    assert library.load("mine", SCHEMA).values == {"mode": "NATURAL"}


def test_an_unknown_name_lists_the_presets_there_are(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"name: there is no preset 'Nope' \(presets: Linear, Preset 9, Preset 10, Spline\)"):
        _library(tmp_path).find("Nope")


def test_saving_writes_only_into_the_user_folder_and_round_trips(tmp_path: Path) -> None:
    library = _library(tmp_path)
    shipped_before = _files(library.shipped)
    values = {"mode": "NATURAL", "tension": 0.1, "step_every": 7, "broken": True, "exclude": 'Camera, "Rig"',
              "label": "", "offset": (0.5, -1e-9, 1e30)}
    path = library.save("My  Tense_Curve", "Mine, tense", values, SCHEMA)
    assert path == library.user / "My_Tense_Curve.toml"
    assert _files(library.shipped) == shipped_before
    assert sorted(_files(library.user)) == ["My_Tense_Curve.toml"]
    preset = library.load("my tense curve", SCHEMA)
    assert (preset.name, preset.description, preset.values, preset.shipped) == ("My Tense Curve", "Mine, tense", values, False)


def test_saving_again_replaces_the_user_preset_whatever_the_case(tmp_path: Path) -> None:
    library = _library(tmp_path)
    library.save("Mine", "", {"mode": "LINEAR"}, SCHEMA)
    library.save("MINE", "second", {"mode": "NATURAL"}, SCHEMA)
    assert sorted(_files(library.user)) == ["MINE.toml"]
    assert library.load("mine", SCHEMA).values == {"mode": "NATURAL"}


@pytest.mark.parametrize("name", ["Spline", "spline", "SPLINE", " Spline ", "preset_10"])
def test_a_shipped_name_is_refused_and_nothing_is_written(tmp_path: Path, name: str) -> None:
    library = _library(tmp_path)
    shipped_before = _files(library.shipped)
    with pytest.raises(ValueError, match=r"name: '(Spline|Preset 10)' is a shipped preset, which is read-only"):
        library.save(name, "", {"mode": "LINEAR"}, SCHEMA)
    assert _files(library.shipped) == shipped_before and not library.user.exists()


@pytest.mark.parametrize("name", ["../x", "../shipped/Spline", "..", "/tmp/x", "sub/x", "..\\x", ""])
def test_path_traversal_is_refused_and_nothing_is_written(tmp_path: Path, name: str) -> None:
    library = _library(tmp_path)
    before = _files(tmp_path)
    with pytest.raises(ValueError, match="name"):
        library.save(name, "", {"mode": "LINEAR"}, SCHEMA)
    with pytest.raises(ValueError, match="name"):
        library.remove(name)
    assert _files(tmp_path) == before and not library.user.exists()


@pytest.mark.parametrize("fault", ["symlink loop", "file"])
def test_a_broken_user_folder_hides_no_shipped_preset_and_saving_says_why(tmp_path: Path, fault: str) -> None:
    library = _library(tmp_path)
    if fault == "symlink loop":
        library.user.symlink_to(library.user)
    else:
        library.user.write_text("not a folder")
    assert [entry.name for entry in library.entries()] == ["Linear", "Preset 9", "Preset 10", "Spline"]
    assert library.load("spline", SCHEMA).values == {"mode": "CATMULL_ROM"}
    before = _files(tmp_path)
    with pytest.raises(ValueError, match=rf"^{re.escape(str(library.user))}: presets cannot be saved in this folder \("):
        library.save("Mine", "", {"mode": "LINEAR"}, SCHEMA)
    with pytest.raises(ValueError, match="there is no preset 'Mine'"):
        library.remove("Mine")
    assert _files(tmp_path) == before


def test_saving_over_a_folder_of_the_presets_name_is_refused_and_leaves_nothing(tmp_path: Path) -> None:
    library = _library(tmp_path)
    (library.user / "Mine.toml").mkdir(parents=True)
    with pytest.raises(ValueError, match=rf"Mine\.toml: cannot be written \({os.strerror(errno.EISDIR)}\)"):
        library.save("Mine", "", {"mode": "LINEAR"}, SCHEMA)
    assert [path.name for path in library.user.iterdir()] == ["Mine.toml"]


def test_a_preset_that_cannot_be_deleted_is_a_refusal(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    library = _library(tmp_path)
    path = library.save("Mine", "", {"mode": "LINEAR"}, SCHEMA)

    # A folder the user may not write to refuses an unlink (root is not refused: simulated).
    def refused(self, missing_ok=False):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))

    monkeypatch.setattr(Path, "unlink", refused)
    with pytest.raises(ValueError, match=rf"Mine\.toml: cannot be removed \({os.strerror(errno.EACCES)}\)"):
        library.remove("mine")
    monkeypatch.undo()
    assert path.exists()


def test_saving_bad_values_writes_nothing(tmp_path: Path) -> None:
    library = _library(tmp_path)
    with pytest.raises(ValueError, match=r"preset 'Mine': tension must be in \[-1, 1\], got 2"):
        library.save("Mine", "", {"mode": "LINEAR", "tension": 2}, SCHEMA)
    with pytest.raises(ValueError, match="preset 'Mine': description must be one line"):
        library.save("Mine", "two\nlines", {"mode": "LINEAR"}, SCHEMA)
    assert not library.user.exists() or not any(library.user.iterdir())


def test_removing_deletes_user_presets_only(tmp_path: Path) -> None:
    library = _library(tmp_path)
    library.save("Mine", "", {"mode": "LINEAR"}, SCHEMA)
    with pytest.raises(ValueError, match="name: 'Spline' is a shipped preset, which is read-only"):
        library.remove("spline")
    assert (library.shipped / "Spline.toml").exists()
    assert library.remove("MINE") == library.user / "Mine.toml"
    assert not (library.user / "Mine.toml").exists()
    with pytest.raises(ValueError, match="there is no preset 'Mine'"):
        library.remove("Mine")


# FFD presets before control points: divisions, degrees per axis, are resolution - 1.
POINTS = presets.Schema(
    (presets.Field("resolution", "INT", length=3, minimum=1, maximum=65), presets.Field("basis", "STRING")),
    renamed=(presets.Renamed("divisions", "resolution", offset=1),),
)


def test_a_renamed_key_reads_as_the_key_it_became_moved_by_its_offset() -> None:
    _, values = presets.parse(b"keyrig_preset = 1\n[values]\ndivisions = [1, 2, 3]\nbasis = 'LINEAR'\n", POINTS, "Old.toml")
    assert values == {"resolution": (2, 3, 4), "basis": "LINEAR"}
    # Today's key reads as it is, and a saved preset holds only today's key.
    assert presets.validate({"resolution": [2, 3, 4]}, POINTS, "New.toml") == {"resolution": (2, 3, 4)}
    assert "divisions" not in presets.dumps("", values)


@pytest.mark.parametrize("values, message", [
    # The old key's limits are the new field's less the offset, and errors name the key the file holds.
    ({"divisions": [0, 0, 65]}, r"Old\.toml: divisions\[2\] must be in \[0, 64\], got 65"),
    ({"divisions": [-1, 0, 0]}, r"Old\.toml: divisions\[0\] must be in \[0, 64\], got -1"),
    ({"divisions": [1, 1]}, r"Old\.toml: divisions must be a list of 3 values, got \[1, 1\]"),
    ({"divisions": [1, 1, 1], "resolution": [2, 2, 2]},
     r"Old\.toml: sets both divisions and resolution \(an earlier name for it\): keep resolution only"),
])
def test_a_renamed_key_is_checked_in_its_own_terms(values: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        presets.validate(values, POINTS, "Old.toml")


def test_a_renamed_key_must_become_a_field_and_offset_only_numbers() -> None:
    fields = POINTS.fields
    with pytest.raises(ValueError, match="renamed 'divisions' must name a field it became and no field of its own"):
        presets.Schema(fields, renamed=(presets.Renamed("divisions", "points"),))
    with pytest.raises(ValueError, match="renamed 'resolution' must name a field it became and no field of its own"):
        presets.Schema(fields, renamed=(presets.Renamed("resolution", "resolution"),))
    with pytest.raises(ValueError, match="renamed 'kind' can move only the numbers of an INT or FLOAT field"):
        presets.Schema(fields, renamed=(presets.Renamed("kind", "basis", offset=1),))


def test_a_schema_refuses_duplicate_fields_and_unknown_kinds() -> None:
    with pytest.raises(ValueError, match="fields must have distinct names"):
        presets.Schema((presets.Field("a", "INT"), presets.Field("a", "FLOAT")))
    with pytest.raises(ValueError, match="kind must be one of BOOLEAN, INT, FLOAT, STRING, ENUM, got 'POINTER'"):
        presets.Field("a", "POINTER")
    with pytest.raises(ValueError, match="choices must list the items of ENUM 'a'"):
        presets.Field("a", "ENUM")


# The modules that read preset files and apply their values.
PRESET_MODULES = (ADDON / "core" / "presets.py", ADDON / "preset_library.py")
# Anything that turns data into running code: builtins, modules, and functions reached as attributes.
FORBIDDEN_BUILTINS = {"exec", "eval", "compile", "__import__", "breakpoint"}
FORBIDDEN_MODULES = {"importlib", "runpy", "pickle", "marshal", "shelve", "subprocess", "ctypes", "code", "codeop"}
FORBIDDEN_ATTRIBUTES = {"execute_preset", "system", "popen", "exec_module", "run_path", "run_module",
                        "literal_eval", "load_module", "spawnv", "execv", "startfile"}


@pytest.mark.parametrize("path", PRESET_MODULES, ids=lambda path: path.name)
def test_no_code_path_runs_preset_content(path: Path) -> None:
    """No call, attribute or import in the preset modules can run code: a preset is parsed by
    tomllib and its values are only compared and assigned."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    names, attributes, modules = set(), set(), set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            names.add(node.id)
        elif isinstance(node, ast.Attribute):
            attributes.add(node.attr)
        elif isinstance(node, ast.Import):
            modules |= {part for alias in node.names for part in alias.name.split(".")}
        elif isinstance(node, ast.ImportFrom):
            modules |= set((node.module or "").split("."))
            names |= {alias.name for alias in node.names}
    forbidden = FORBIDDEN_BUILTINS | FORBIDDEN_ATTRIBUTES
    assert not names & forbidden, sorted(names & forbidden)
    # re.compile builds a regular expression, not code; every other forbidden name is refused.
    assert not attributes & (forbidden - {"compile"}), sorted(attributes & forbidden)
    assert not modules & FORBIDDEN_MODULES, sorted(modules & FORBIDDEN_MODULES)
    if path.name == "presets.py":
        assert "tomllib" in modules and "loads" in attributes


def test_the_preset_core_needs_only_the_standard_library() -> None:
    code = ("import sys; sys.modules['bpy'] = sys.modules['mathutils'] = sys.modules['numpy'] = None; "
            "sys.path.insert(0, sys.argv[1]); from core import presets; print(presets.FORMAT_VERSION)")
    result = subprocess.run([sys.executable, "-I", "-c", code, str(ADDON)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "1"
