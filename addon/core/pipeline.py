"""Batch runs over shot files (``blender -c keyrig ...``): which files, where each one goes, how a
file is recognised, and the running count.  Plain Python: the Blender side is ``addon/pipeline.py``.

A run takes files and globs (``shots/**/*.blend``), mirrors their folder tree under an output folder
(or writes each file over itself, when asked to explicitly), and writes every output under a
temporary name first, renamed into place only once Blender has saved it.
"""

from __future__ import annotations

import glob
import gzip
import os
import re
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

#: What a .blend file starts with: uncompressed, zstd-compressed (Blender 3.0+) or gzip (before).
_BLEND_MAGIC = b"BLENDER"
_ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"
_GZIP_MAGIC = b"\x1f\x8b"
_COMPRESSED_MAGIC = (_ZSTD_MAGIC, _GZIP_MAGIC)
#: Enough of a .blend for its version: 12 bytes before Blender 5.0, 17 since.
_HEADER_BYTES = 17


@dataclass(frozen=True)
class Job:
    """One input file and where its result goes (``output`` is None when nothing is written)."""

    source: Path
    output: Path | None


def expand(patterns: Sequence[str]) -> list[Path]:
    """The .blend files that ``patterns`` name (paths, or globs where ``**`` spans folders), each
    once, in the order given (a glob's matches sorted, its folders left out).  ValueError naming
    ``files`` when a pattern matches nothing or a file that is not a .blend, or names a folder."""
    if not patterns:
        raise ValueError("files: give the .blend files to process (paths or globs such as 'shots/**/*.blend')")
    found: dict[Path, None] = {}
    for pattern in patterns:
        if glob.has_magic(pattern):  # a glob's folders are the way to its files, not files
            matches = [match for match in sorted(glob.glob(pattern, recursive=True)) if not os.path.isdir(match)]
        else:
            matches = [pattern] if os.path.lexists(pattern) else []
        if not matches:
            raise ValueError(f"files: nothing matches {pattern!r}")
        for match in matches:
            path = Path(match)
            if path.is_dir():
                raise ValueError(f"files: {match} is a folder; give its files, e.g. '{match}/**/*.blend'")
            if path.suffix.lower() != ".blend":
                raise ValueError(f"files: {match} is not a .blend file")
            found.setdefault(path.resolve(), None)
    return list(found)


def wildcard(pattern: str) -> Callable[[str], bool]:
    """``matches(name)``: True when ``pattern`` matches the whole of ``name``, ``*`` standing for
    anything and ``?`` for one character.  Nothing else is special: brackets and quotes, which
    Blender's data paths are full of (``pose.bones["arm"].location``), match themselves."""
    expression = re.compile(".*".join(".".join(map(re.escape, part.split("?"))) for part in pattern.split("*")),
                            re.DOTALL)
    return lambda name: expression.fullmatch(name) is not None


def root_of(files: Sequence[Path]) -> Path:
    """The deepest folder holding every one of ``files`` (absolute): the tree an output folder mirrors."""
    return Path(os.path.commonpath([str(Path(file).resolve().parent) for file in files]))


def plan(files: Sequence[Path], output_dir: str | Path | None, in_place: bool, writes: bool,
         root: str | Path | None = None) -> list[Job]:
    """Where each file's result goes: ``output_dir`` mirroring the tree under ``root`` (by default
    the deepest folder holding every file, ``root_of``), or the file itself with ``in_place``;
    nowhere unless ``writes``.  ValueError naming the option when the choice is missing or
    contradicts itself, a file is not under ``root``, or the output folder lies inside the input
    tree (a later run over that tree would take the outputs for inputs)."""
    tree = input_root(files, root)
    if in_place and output_dir is not None:
        raise ValueError("--in-place and --output-dir: give one of them, not both")
    if not writes:
        return [Job(Path(file), None) for file in files]
    if in_place:
        return [Job(Path(file), Path(file)) for file in files]
    if output_dir is None:
        raise ValueError("say where to write: --output-dir DIR (the input tree mirrored there), or --in-place "
                         "to write each file over itself (or --dry-run to write nothing)")
    target = Path(output_dir).resolve()
    if target == tree or tree in target.parents:
        raise ValueError(f"--output-dir: {output_dir} is inside the input tree {tree}; a later run over that tree "
                         "would take the outputs for inputs (choose a folder outside it)")
    return [Job(Path(file), target / Path(file).resolve().relative_to(tree)) for file in files]


def input_root(files: Sequence[Path], root: str | Path | None = None) -> Path:
    """The folder whose tree an output folder mirrors: ``root`` (ValueError naming ``--root`` if
    a file is not under it), or by default ``root_of(files)``.  A farm task given one file passes
    the shots' folder here, so that its output lands where a run over the whole folder puts it."""
    if root is None:
        return root_of(files)
    tree = Path(root).resolve()
    outside = [str(file) for file in files if tree not in Path(file).resolve().parents]
    if outside:
        raise ValueError(f"--root: {outside[0]} is not inside {root}")
    return tree


def check_writable(directory: str | Path, option: str = "--output-dir") -> None:
    """ValueError naming ``option`` unless files can be created in ``directory`` (or, when it does
    not exist yet, in the folder it would be made in).  Writes nothing that stays."""
    existing = Path(directory).resolve()
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise ValueError(f"{option}: {existing} is a file, not a folder")
    try:
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as error:
        raise ValueError(f"{option}: cannot write in {existing} ({error.strerror or error})") from None


def temporary_path(output: Path, token: str | int) -> Path:
    """The name ``output`` is saved under before it is renamed into place: hidden (a glob such as
    ``*.blend`` never matches it) and next to it, so the rename stays on one file system."""
    return output.with_name(f".{output.stem}.keyrig-{token}.tmp.blend")


def temporary_paths(output: Path) -> list[Path]:
    """Every temporary file a run writing ``output`` may have left (Blender's own ``@`` one too)."""
    return sorted(output.parent.glob(f".{glob.escape(output.stem)}.keyrig-*.tmp.blend*"))


def in_use(path: Path) -> bool:
    """True while a Blender is saving ``path``: it writes ``<path>@`` first and renames it."""
    return Path(f"{path}@").exists()


def saved_version(header: bytes) -> tuple[int, int] | None:
    """The (major, minor) version of the Blender that saved a .blend, from its first 17 bytes
    (``read_header``), or None when they are still compressed.  ValueError
    naming ``header`` when the bytes are not a .blend's at all.

    Blender before 5.0 writes ``BLENDER`` + pointer size + endianness + ``vvv`` (``BLENDER-v402``);
    5.0 and later ``BLENDER`` + header size + ``-`` + format + ``v`` + ``vvvv`` (``BLENDER17-01v0500``).
    """
    if header.startswith(_COMPRESSED_MAGIC):
        return None
    if not header.startswith(_BLEND_MAGIC) or len(header) < 12:
        raise ValueError("header: not a .blend file (it does not start as Blender's files do)")
    size = header[7:9]
    if size.isdigit():
        end = int(size)
        digits = header[end - 4:end] if len(header) >= end else b""
    else:
        digits = header[9:12]
    if not digits.isdigit():
        raise ValueError(f"header: not a .blend file (unreadable version {digits!r})")
    number = int(digits)
    return number // 100, number % 100


def read_header(path: Path) -> tuple[bytes, bool]:
    """``(header, compressed)``: a file's first 17 bytes, enough for ``saved_version``, and whether
    the file is compressed.  A compressed file's header is read through its compression where this
    Python can: gzip always, zstd with the ``zstandard`` module (the bpy module ships it; a Blender
    binary's Python may not have it, and then the compressed bytes are returned)."""
    with open(path, "rb") as file:
        header = file.read(_HEADER_BYTES)
        if header.startswith(_GZIP_MAGIC):
            file.seek(0)
            return gzip.GzipFile(fileobj=file).read(_HEADER_BYTES), True
        if header.startswith(_ZSTD_MAGIC):
            try:
                import zstandard
            except ImportError:
                return header, True
            file.seek(0)
            return zstandard.ZstdDecompressor().stream_reader(file).read(_HEADER_BYTES), True
    return header, False


def duration(seconds: float) -> str:
    """``seconds`` as a terminal shows time left: ``0:42``, ``12:05``, ``1:02:05``."""
    seconds = max(0, round(seconds))
    hours, rest = divmod(seconds, 3600)
    minutes, seconds = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{seconds:02d}" if hours else f"{minutes}:{seconds:02d}"


@dataclass
class Count:
    """The running count of a run over ``total`` files."""

    total: int
    done: int = 0
    failed: int = 0
    elapsed: float = 0.0

    def add(self, succeeded: bool, elapsed: float) -> None:
        self.done += 1
        self.failed += not succeeded
        self.elapsed = elapsed

    def status(self) -> str:
        """E.g. ``12/20 files, 1 failed, about 0:14 left``: the time left at the pace so far (wall
        time per file done, so files processed side by side count as such)."""
        text = f"{self.done}/{self.total} files"
        if self.failed:
            text += f", {self.failed} failed"
        if 0 < self.done < self.total:
            text += f", about {duration(self.elapsed / self.done * (self.total - self.done))} left"
        return text
