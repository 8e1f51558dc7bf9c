"""Presets as data: the TOML preset format, its validation, and a family's preset folders.

A preset is one UTF-8 TOML file, read with the standard library's ``tomllib`` and never run::

    keyrig_preset = 1                      # the format version
    description = "One line, shown as the preset's tooltip"

    [values]                               # property name = value, as a script passes them
    mode = "CATMULL_ROM"
    tension = 0.5

Its name is its file stem with underscores shown as spaces (``Stepped_on_Twos.toml`` is
"Stepped on Twos"), compared without regard to case.  A ``Schema`` lists the values a preset may
set, with the type, length, hard limits and enum items of each (the Blender layer reads them from
the target's RNA); ``parse`` refuses anything else.  Every error is a ``ValueError`` whose message
starts with the file and names the key: "…/Snappy.toml: tension must be in [-1, 1], got 5.0".
A schema's ``renamed`` keys are the one place where presets an earlier KeyRig wrote are read in
today's terms (FFD presets' ``divisions``, in degrees, are ``resolution``, in control points).

A ``Library`` is one family's presets: the shipped folder (read-only) and the user's folder, the
only one written to.  Standard library only; never bpy.
"""

from __future__ import annotations

import math
import os
import re
import reprlib
import stat
import sys
import tempfile
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path

from . import checks

#: The ``keyrig_preset`` value this module reads and writes.
FORMAT_VERSION = 1
#: Larger files are refused unread: a preset is a few hundred bytes.
MAX_BYTES = 64 * 1024
#: Longest preset name, in characters.
MAX_NAME = 64
#: Longest description, in characters (it is a one-line tooltip).
MAX_DESCRIPTION = 240
#: Deepest nesting of arrays and inline tables in a file, and most parts of a dotted key (a preset
#: needs one level and two parts).  tomllib recurses once per level (a 2 KB file 1000 deep would end
#: in a RecursionError) and takes a minute over a 64 KB key ``x.a.a.a...``.
MAX_NESTING = 16
#: Value kinds, as Blender's RNA names property types.
KINDS = ("BOOLEAN", "INT", "FLOAT", "STRING", "ENUM")
SUFFIX = ".toml"

_TOP_LEVEL = ("keyrig_preset", "description", "values")
_NAME_PUNCTUATION = " -.+"
# Device names Windows refuses as file stems, with or without an extension: COM and LPT with a digit,
# the superscripts ¹ ² ³ included (Windows reads them as digits there).
_RESERVED = {"con", "prn", "aux", "nul"} | {device + digit for device in ("com", "lpt") for digit in "0123456789¹²³"}
_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}
_SHOWN = 60
# What nests: a dotted key of more than MAX_NESTING parts, and brackets anywhere but in strings and
# comments.  Any other word is skipped whole (a long key is looked for where a word starts, and the
# quantifiers are possessive, so the scan stays linear).  An unterminated string runs to the end of
# its line (a multi-line one to the end of the text), as far as tomllib reads before refusing it.
_KEY_PART = r"""(?: [A-Za-z0-9_-]++ | "(?:\\.|[^"\\\n])*+" | '[^'\n]*+' )"""
_NESTING = re.compile(r"""
      (?P<key> PART (?: [ \t]*+ \. [ \t]*+ PART ){LIMIT,} )
    | [A-Za-z0-9_-]+
    | "{3} (?:\\.|[^\\])*? (?:"{3,5}|\Z)    # a multi-line basic string, closed by 3 to 5 quotes
    | '{3} .*? (?:'{3,5}|\Z)                # a multi-line literal string
    | " (?:\\.|[^"\\\n])* "?               # a basic string
    | ' [^'\n]* '?                          # a literal string
    | \# [^\n]*                             # a comment
    | (?P<opening> [\[{] ) | (?P<closing> [\]}] )
""".replace("PART", _KEY_PART).replace("LIMIT", str(MAX_NESTING)), re.DOTALL | re.VERBOSE)
# repr() recurses into nested values and writes every item: reprlib stops a few levels down and
# after a few items, so a message stays short whatever a file or a script hands in.
_REPR = reprlib.Repr()
_REPR.maxlevel = 4
_REPR.maxstring = _REPR.maxlong = _REPR.maxother = MAX_BYTES


@dataclass(frozen=True)
class Field:
    """One value a preset may set, as the target property declares it."""

    #: The property's identifier, the key in ``[values]``.
    name: str
    #: One of ``KINDS``.
    kind: str
    #: Array length; 0 for a single value.
    length: int = 0
    #: Hard limits of INT and FLOAT values (None: unlimited).
    minimum: float | None = None
    maximum: float | None = None
    #: The identifiers an ENUM accepts.
    choices: tuple[str, ...] = ()
    #: Most UTF-8 bytes a STRING holds (0: any number).
    max_bytes: int = 0

    def __post_init__(self) -> None:
        checks.choice(self.kind, "kind", KINDS)
        if self.kind == "ENUM" and not self.choices:
            raise ValueError(f"choices must list the items of ENUM {self.name!r}")
        if self.length < 0:
            raise ValueError(f"length must be >= 0, got {self.length!r}")


@dataclass(frozen=True)
class Renamed:
    """A key that presets saved by an earlier KeyRig hold, read as the key it became.

    The old value is the new one's with ``offset`` taken from each number, so it is checked against
    the new field's limits moved by ``offset`` (errors name the old key, as the file does) and read
    as old + offset.  FFD presets held ``divisions``, degrees per axis, where they now hold
    ``resolution``, control points per axis: ``Renamed("divisions", "resolution", offset=1)``."""

    #: The key as earlier presets wrote it, e.g. "divisions".
    old: str
    #: The field it is read as, e.g. "resolution".
    new: str
    #: What is added to each number of the old value (an INT or FLOAT field's).
    offset: int = 0


@dataclass(frozen=True)
class Schema:
    """The values a preset of one family, applied to one target, may set, and the keys earlier
    presets held in their place (read as today's, so no saved preset is lost)."""

    fields: tuple[Field, ...]
    renamed: tuple[Renamed, ...] = ()

    def __post_init__(self) -> None:
        names = [field.name for field in self.fields]
        if len(set(names)) != len(names):
            raise ValueError(f"fields must have distinct names, got {names}")
        for renamed in self.renamed:
            field = self.get(renamed.new)
            if field is None or renamed.old in names:
                raise ValueError(f"renamed {renamed.old!r} must name a field it became and no field of its own")
            if renamed.offset and field.kind not in {"INT", "FLOAT"}:
                raise ValueError(f"renamed {renamed.old!r} can move only the numbers of an INT or FLOAT field")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(field.name for field in self.fields)

    def get(self, name: str) -> Field | None:
        return next((field for field in self.fields if field.name == name), None)


@dataclass(frozen=True)
class Preset:
    """A preset read and validated: its values are exactly what the schema allows."""

    name: str
    description: str
    values: dict[str, object]
    path: Path
    shipped: bool


@dataclass(frozen=True)
class Entry:
    """A preset file found in a family's folders, not yet read."""

    name: str
    path: Path
    shipped: bool


def preset_name(name: object) -> str:
    """``name`` as a preset name: underscores read as spaces, runs of spaces as one, no spaces at
    either end.  Refused (ValueError naming ``name``): empty names, names longer than MAX_NAME,
    characters other than letters, digits, spaces and ``- . +`` (so no path separators), a leading
    or trailing dot, ``..``, and names Windows reserves for devices (CON, NUL, COM0 to COM9, COM¹,
    LPT², ...)."""
    if not isinstance(name, str):
        raise ValueError(f"name must be a string, got {_shown(name)}")
    canonical = " ".join(name.replace("_", " ").split())
    if not canonical:
        raise ValueError(f"name must not be empty, got {_shown(name)}")
    if len(canonical) > MAX_NAME:
        raise ValueError(f"name must be at most {MAX_NAME} characters, got {len(canonical)}")
    refused = [char for char in canonical if not (char.isalnum() or char in _NAME_PUNCTUATION)]
    if refused:
        raise ValueError(f"name may hold only letters, digits, spaces and - . +, got {_shown(name)} "
                         f"(with {refused[0]!r})")
    if canonical.startswith(".") or canonical.endswith(".") or ".." in canonical:
        raise ValueError(f"name must not start or end with a dot or hold '..', got {_shown(name)}")
    if canonical.split(".")[0].strip().casefold() in _RESERVED:
        raise ValueError(f"name {canonical!r} is reserved for a device on Windows")
    return canonical


def file_name(name: str) -> str:
    """The file a preset called ``name`` is saved as: ``Stepped on Twos`` → ``Stepped_on_Twos.toml``."""
    return preset_name(name).replace(" ", "_") + SUFFIX


def parse(data: bytes, schema: Schema, source: str) -> tuple[str, dict[str, object]]:
    """(description, values) of the preset file ``data``, named ``source`` in every error.

    Refused with a ValueError: more than MAX_BYTES, bytes that are not UTF-8 (a byte-order mark is
    allowed), arrays or inline tables nested more than MAX_NESTING deep or a key of more dotted
    parts, text that is not TOML (a number of more digits than Python converts counts as not TOML),
    a format version other than FORMAT_VERSION, a description that is not one line, top-level keys
    other than ``keyrig_preset``, ``description`` and ``[values]``, and any value ``validate``
    refuses."""
    if len(data) > MAX_BYTES:
        raise ValueError(f"{source}: is {len(data)} bytes, more than the {MAX_BYTES} a preset may have")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise ValueError(f"{source}: is not UTF-8 text (byte 0x{data[error.start]:02x} at offset {error.start})") from None
    _check_nesting(text, source)
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{source}: is not a TOML preset ({error})") from None
    except ValueError:
        # int() refuses more than sys.get_int_max_str_digits() digits (Python 3.11+), and tomllib
        # lets that error, which names neither the file nor the line, through.
        raise ValueError(f"{source}: is not a TOML preset (a number of more than "
                         f"{sys.get_int_max_str_digits()} digits)") from None
    for key in document:
        if key not in _TOP_LEVEL:
            raise ValueError(f"{source}: unknown key {_shown(key)} (a preset holds keyrig_preset, description "
                             "and a [values] table)")
    version = document.get("keyrig_preset")
    if version is None:
        raise ValueError(f"{source}: keyrig_preset is missing (the format version, {FORMAT_VERSION})")
    if isinstance(version, bool) or version != FORMAT_VERSION:
        raise ValueError(f"{source}: keyrig_preset must be {FORMAT_VERSION}, got {_shown(version)}")
    description = _description(document.get("description", ""), source)
    if "values" not in document:
        raise ValueError(f"{source}: values is missing (a [values] table of property = value)")
    return description, validate(document["values"], schema, source)


def validate(values: object, schema: Schema, source: str) -> dict[str, object]:
    """``values`` checked against ``schema``: every key a field of it, every value of the field's
    kind and length, within its hard limits, an enum item it lists; a renamed key is read as the
    key it became.  Returns a new dict (arrays as tuples, FLOAT values as floats); raises
    ValueError naming ``source`` and the key."""
    if not isinstance(values, Mapping):
        raise ValueError(f"{source}: values must be a table of property = value, got {_shown(values)}")
    if not values:
        raise ValueError(f"{source}: values must set at least one property")
    renamed = {each.old: each for each in schema.renamed}
    checked: dict[str, object] = {}
    for key, value in values.items():
        if key in renamed:
            checked[renamed[key].new] = _renamed_value(renamed[key], schema, values, source)
            continue
        field = schema.get(key)
        if field is None:
            raise ValueError(f"{source}: unknown key {_shown(key)} (known: {', '.join(schema.names)})")
        checked[key] = _value(field, value, source)
    return checked


def _renamed_value(renamed: Renamed, schema: Schema, values: Mapping[str, object], source: str) -> object:
    """The value of ``renamed.old`` in ``values`` as its new field's: checked against that field's
    limits less the offset, then moved by it."""
    if renamed.new in values:
        raise ValueError(f"{source}: sets both {renamed.old} and {renamed.new} (an earlier name for it): "
                         f"keep {renamed.new} only")
    field = schema.get(renamed.new)
    old_field = replace(
        field, name=renamed.old,
        minimum=None if field.minimum is None else field.minimum - renamed.offset,
        maximum=None if field.maximum is None else field.maximum - renamed.offset,
    )
    value = _value(old_field, values[renamed.old], source)
    if not renamed.offset:
        return value
    if field.length:
        return tuple(item + renamed.offset for item in value)
    return value + renamed.offset


def dumps(description: str, values: Mapping[str, object]) -> str:
    """The TOML text of a preset, which ``parse`` reads back to exactly ``description`` and
    ``values`` (floats are written with ``repr``, which round-trips every finite float)."""
    lines = [
        "# KeyRig preset: plain data, read as TOML and never run.",
        f"keyrig_preset = {FORMAT_VERSION}",
        f"description = {_toml(description)}",
        "",
        "[values]",
    ]
    lines += [f"{_toml_key(key)} = {_toml(value)}" for key, value in values.items()]
    return "\n".join(lines) + "\n"


def read(path: Path, schema: Schema, shipped: bool = False) -> Preset:
    """The preset in the file ``path``, validated; its size is checked before a byte is read."""
    source = str(path)
    try:
        name = preset_name(path.stem)
    except ValueError as error:
        raise ValueError(f"{source}: {error}") from None
    try:
        info = os.stat(path)
        if not stat.S_ISREG(info.st_mode):
            raise ValueError(f"{source}: is not a regular file")
        if info.st_size > MAX_BYTES:
            raise ValueError(f"{source}: is {info.st_size} bytes, more than the {MAX_BYTES} a preset may have")
        with open(path, "rb") as handle:
            data = handle.read(MAX_BYTES + 1)
    except OSError as error:
        raise ValueError(f"{source}: cannot be read ({error.strerror})") from None
    description, values = parse(data, schema, source)
    return Preset(name, description, values, path, shipped)


class Library:
    """One family's presets: the shipped folder (never written to) and the user's folder.

    A user preset whose name is a shipped preset's is hidden: names are unique in a family."""

    def __init__(self, shipped: Path, user: Path) -> None:
        self.shipped = Path(shipped)
        self.user = Path(user)

    def entries(self) -> list[Entry]:
        """The shipped presets, then the user's, each in natural order ("2" before "10")."""
        shipped = _scan(self.shipped, True)
        taken = {entry.name.casefold() for entry in shipped}
        return shipped + [entry for entry in _scan(self.user, False) if entry.name.casefold() not in taken]

    def find(self, name: str) -> Entry:
        """The preset called ``name`` (any case); ValueError naming ``name`` if there is none."""
        wanted = preset_name(name).casefold()
        entries = self.entries()
        for entry in entries:
            if entry.name.casefold() == wanted:
                return entry
        known = ", ".join(entry.name for entry in entries) or "none"
        raise ValueError(f"name: there is no preset {name!r} (presets: {known})")

    def load(self, name: str, schema: Schema) -> Preset:
        """The preset called ``name``, read and validated against ``schema``."""
        entry = self.find(name)
        return read(entry.path, schema, entry.shipped)

    def save(self, name: str, description: str, values: Mapping[str, object], schema: Schema) -> Path:
        """Write ``values`` as the user preset ``name`` (replacing a user preset of that name) and
        return its path.  A shipped preset's name is refused: shipped presets are read-only."""
        canonical = preset_name(name)
        existing = None
        for entry in self.entries():
            if entry.name.casefold() == canonical.casefold():
                if entry.shipped:
                    raise ValueError(f"name: {entry.name!r} is a shipped preset, which is read-only; "
                                     "choose another name")
                existing = entry
        source = f"preset {canonical!r}"
        text = dumps(_description(description, source), validate(values, schema, source))
        try:
            self.user.mkdir(parents=True, exist_ok=True)
            path = self._user_path(self.user / file_name(canonical))
            handle, temporary = tempfile.mkstemp(dir=self.user, prefix=".saving-", suffix=".tmp")
        except OSError as error:
            raise ValueError(f"{self.user}: presets cannot be saved in this folder ({error.strerror})") from None
        try:
            with os.fdopen(handle, "wb") as stream:
                stream.write(text.encode("utf-8"))
            os.replace(temporary, path)
        except OSError as error:
            os.unlink(temporary)
            raise ValueError(f"{path}: cannot be written ({error.strerror})") from None
        except BaseException:
            os.unlink(temporary)
            raise
        # The same name in other letter case was another file, unless the file system ignores case.
        if existing is not None and existing.path.exists() and not existing.path.samefile(path):
            existing.path.unlink()
        return path

    def remove(self, name: str) -> Path:
        """Delete the user preset ``name`` and return the path it had; shipped presets are refused."""
        entry = self.find(name)
        if entry.shipped:
            raise ValueError(f"name: {entry.name!r} is a shipped preset, which is read-only")
        path = self._user_path(entry.path)
        try:
            path.unlink()
        except OSError as error:
            raise ValueError(f"{path}: cannot be removed ({error.strerror})") from None
        return path

    def _user_path(self, path: Path) -> Path:
        # Names cannot hold separators, but a path is checked once more before anything is written.
        if path.parent.resolve() != self.user.resolve():
            raise ValueError(f"name: {path.name!r} is outside the user presets folder")
        return path


def _scan(directory: Path, shipped: bool) -> list[Entry]:
    """The preset files in ``directory``; other files are ignored.  None if it cannot be listed
    (missing, not a folder, a symlink loop, unreadable): the other folder's presets stay usable,
    and saving into it says what is wrong."""
    try:
        paths = sorted(directory.iterdir())
    except OSError:
        return []
    entries: dict[str, Entry] = {}
    for path in paths:
        if path.suffix != SUFFIX or not path.is_file():
            continue
        try:
            name = preset_name(path.stem)
        except ValueError:
            continue
        entries.setdefault(name.casefold(), Entry(name, path, shipped))
    return sorted(entries.values(), key=lambda entry: _natural_key(entry.name))


def _check_nesting(text: str, source: str) -> None:
    """Refuse ``text``, before tomllib reads it, if its arrays and inline tables nest more than
    MAX_NESTING deep or a key has more than MAX_NESTING dotted parts (the line is named)."""
    depth = 0
    for match in _NESTING.finditer(text):
        if match["key"]:
            line = text.count("\n", 0, match.start()) + 1
            raise ValueError(f"{source}: has a key of more than {MAX_NESTING} dotted parts (line {line})")
        if match["opening"]:
            depth += 1
            if depth > MAX_NESTING:
                line = text.count("\n", 0, match.start()) + 1
                raise ValueError(f"{source}: nests arrays or inline tables more than {MAX_NESTING} deep (line {line})")
        elif match["closing"]:
            depth = max(depth - 1, 0)


def _natural_key(name: str) -> tuple:
    return tuple((0, int(part), "") if part.isdigit() else (1, 0, part.casefold())
                 for part in re.split(r"(\d+)", name) if part)


def _description(value: object, source: str) -> str:
    if not isinstance(value, str):
        raise ValueError(f"{source}: description must be a string, got {_shown(value)}")
    if "\n" in value or "\r" in value or len(value) > MAX_DESCRIPTION:
        raise ValueError(f"{source}: description must be one line of at most {MAX_DESCRIPTION} characters")
    return value


def _value(field: Field, value: object, source: str) -> object:
    if not field.length:
        return _scalar(field, value, field.name, source)
    if not isinstance(value, (list, tuple)) or len(value) != field.length:
        raise ValueError(f"{source}: {field.name} must be a list of {field.length} values, got {_shown(value)}")
    return tuple(_scalar(field, item, f"{field.name}[{index}]", source) for index, item in enumerate(value))


def _scalar(field: Field, value: object, key: str, source: str) -> object:
    kind = field.kind
    if kind == "BOOLEAN":
        if not isinstance(value, bool):
            raise ValueError(f"{source}: {key} must be true or false, got {_shown(value)}")
        return value
    if kind in {"STRING", "ENUM"}:
        if not isinstance(value, str):
            raise ValueError(f"{source}: {key} must be a string, got {_shown(value)}")
        if kind == "ENUM":
            if value not in field.choices:
                raise ValueError(f"{source}: {key} must be one of {', '.join(field.choices)}, got {_shown(value)}")
        elif "\0" in value:
            raise ValueError(f"{source}: {key} must not hold a NUL character, got {_shown(value)}")
        elif field.max_bytes and len(value.encode("utf-8", "surrogatepass")) > field.max_bytes:
            raise ValueError(f"{source}: {key} must be at most {field.max_bytes} bytes long, got {_shown(value)}")
        return value
    if kind == "INT" and (isinstance(value, bool) or not isinstance(value, int)):
        raise ValueError(f"{source}: {key} must be an integer, got {_shown(value)}")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{source}: {key} must be a number, got {_shown(value)}")
    number = checks.real(value, key)
    low = -math.inf if field.minimum is None else field.minimum
    high = math.inf if field.maximum is None else field.maximum
    if not (math.isfinite(number) and low <= number <= high):
        interval = "finite" if math.isinf(low) and math.isinf(high) else f"in [{low:g}, {high:g}]"
        raise ValueError(f"{source}: {key} must be {interval}, got {_shown(value)}")
    return value if kind == "INT" else number


def _toml(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"value must be finite, got {value!r}")
        return repr(value)
    if isinstance(value, str):
        return '"' + "".join(_ESCAPES.get(char, f"\\u{ord(char):04X}" if ord(char) < 0x20 or char == "\x7f" else char)
                             for char in value) + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(item) for item in value) + "]"
    raise ValueError(f"value must be a bool, number, string or list, got {_shown(value)}")


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _toml(key)


def _shown(value: object) -> str:
    """``repr(value)``, shortened (a few levels and items deep, at most _SHOWN characters): an error
    message must stay readable whatever a file holds."""
    text = _REPR.repr(value)
    return text if len(text) <= _SHOWN else text[: _SHOWN - 3] + "..."
