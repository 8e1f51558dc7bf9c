"""core.pipeline: which files a batch run takes, where each result goes, and how a .blend's
header is read (plain Python, no bpy)."""

from __future__ import annotations

import gzip
import os
from pathlib import Path

import pytest

from core import pipeline


@pytest.fixture
def shots(tmp_path: Path) -> Path:
    for name in ("seq010/sh0010.blend", "seq010/sh0020.blend", "seq020/alt/sh0030.blend", "seq020/notes.txt",
                 "seq020/.sh0040.keyrig-12.tmp.blend", "seq020/sh0010.blend1"):
        path = tmp_path / "shots" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(b"BLENDER-v402")
    return tmp_path / "shots"


def test_globs_span_folders_and_take_each_file_once_in_order(shots: Path) -> None:
    files = pipeline.expand([str(shots / "seq020" / "**" / "*.blend"), str(shots / "**" / "*.blend"),
                             str(shots / "seq010" / "sh0010.blend")])
    # Hidden temporary files and .blend1 backups never match; each file once, first match first.
    assert [path.relative_to(shots).as_posix() for path in files] == [
        "seq020/alt/sh0030.blend", "seq010/sh0010.blend", "seq010/sh0020.blend"]


@pytest.mark.parametrize("pattern, message", [
    ("nothing/**/*.blend", "files: nothing matches"),
    ("seq020/notes.txt", "seq020/notes.txt is not a .blend file"),
    ("seq020/*", "is not a .blend file"),
    ("seq020", "is a folder; give its files"),
    ("seq010/missing.blend", "files: nothing matches"),
])
def test_what_is_not_a_blend_file_is_refused_by_name(shots: Path, pattern: str, message: str) -> None:
    with pytest.raises(ValueError, match="^files: ") as error:
        pipeline.expand([str(shots / pattern)])
    assert message in str(error.value)


def test_no_files_at_all_is_refused() -> None:
    with pytest.raises(ValueError, match="^files: give the .blend files"):
        pipeline.expand([])


def test_an_output_folder_mirrors_the_tree_the_files_share(shots: Path, tmp_path: Path) -> None:
    files = pipeline.expand([str(shots / "**" / "*.blend")])
    jobs = pipeline.plan(files, tmp_path / "out", in_place=False, writes=True)
    assert [(job.source, job.output) for job in jobs] == [
        (file, tmp_path / "out" / file.relative_to(shots)) for file in files]
    assert pipeline.root_of(files) == shots.resolve()
    assert [job.output for job in pipeline.plan(files, None, in_place=True, writes=True)] == files
    assert [job.output for job in pipeline.plan(files, tmp_path / "out", in_place=False, writes=False)] == [None] * 3


def test_a_given_root_places_one_files_output_as_a_run_over_the_tree_would(shots: Path, tmp_path: Path) -> None:
    (file,) = pipeline.expand([str(shots / "seq020" / "alt" / "sh0030.blend")])
    (job,) = pipeline.plan([file], tmp_path / "out", in_place=False, writes=True, root=shots)
    assert job.output == tmp_path / "out" / "seq020" / "alt" / "sh0030.blend"
    with pytest.raises(ValueError, match=r"^--root: .*sh0030.blend is not inside .*seq010"):
        pipeline.plan([file], tmp_path / "out", in_place=False, writes=True, root=shots / "seq010")
    with pytest.raises(ValueError, match="is inside the input tree"):
        pipeline.plan([file], shots / "delivered", in_place=False, writes=True, root=shots)


@pytest.mark.parametrize("output_dir, in_place, message", [
    ("{shots}", False, "--output-dir: {shots} is inside the input tree"),
    ("{shots}/seq010/delivered", False, "is inside the input tree"),
    ("{tmp}/out", True, "--in-place and --output-dir: give one of them, not both"),
    (None, False, "say where to write: --output-dir DIR"),
])
def test_a_missing_or_contradicting_destination_is_refused(shots: Path, tmp_path: Path, output_dir, in_place: bool,
                                                            message: str) -> None:
    files = pipeline.expand([str(shots / "**" / "*.blend")])
    directory = output_dir.format(shots=shots, tmp=tmp_path) if output_dir else None
    with pytest.raises(ValueError) as error:
        pipeline.plan(files, directory, in_place=in_place, writes=True)
    assert message.format(shots=shots) in str(error.value)


def test_an_output_folder_must_be_writable_and_nothing_stays_from_the_check(tmp_path: Path) -> None:
    pipeline.check_writable(tmp_path / "not" / "made" / "yet")
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "file").write_text("")
    with pytest.raises(ValueError, match="^--output-dir: .*file is a file, not a folder"):
        pipeline.check_writable(tmp_path / "file" / "out")
    with pytest.raises(ValueError, match=r"^--output-dir: cannot write in /proc \("):
        pipeline.check_writable("/proc/keyrig")


def test_temporary_names_are_hidden_beside_the_output_and_found_again(tmp_path: Path) -> None:
    output = tmp_path / "seq010" / "sh0010.blend"
    partial = pipeline.temporary_path(output, 4242)
    assert partial.parent == output.parent and partial.name.startswith(".") and partial.suffix == ".blend"
    output.parent.mkdir()
    for path in (partial, Path(f"{partial}@"), output, tmp_path / "seq010" / ".sh0020.keyrig-1.tmp.blend"):
        path.write_bytes(b"")
    assert pipeline.temporary_paths(output) == sorted([partial, Path(f"{partial}@")])
    assert not pipeline.in_use(output)
    Path(f"{output}@").write_bytes(b"")
    assert pipeline.in_use(output)


@pytest.mark.parametrize("header, version", [
    (b"BLENDER-v402REND", (4, 2)),
    (b"BLENDER_V279", (2, 79)),
    (b"BLENDER17-01v0500REND", (5, 0)),
    (b"BLENDER17-01v0999", (9, 99)),
])
def test_the_saving_blenders_version_is_read_from_either_header(header: bytes, version: tuple[int, int]) -> None:
    assert pipeline.saved_version(header[:17]) == version


@pytest.mark.parametrize("header", [b"", b"PK\x03\x04 a zip file", b"BLENDER-vabc", b"BLENDER"])
def test_what_is_not_a_blend_header_is_refused(header: bytes) -> None:
    with pytest.raises(ValueError, match="^header: not a .blend file"):
        pipeline.saved_version(header)


def test_compressed_headers_are_read_through_their_compression(tmp_path: Path) -> None:
    plain, packed = tmp_path / "plain.blend", tmp_path / "gzip.blend"
    plain.write_bytes(b"BLENDER17-01v0502" + os.urandom(64))
    packed.write_bytes(gzip.compress(b"BLENDER-v279" + os.urandom(64)))
    assert pipeline.read_header(plain) == (plain.read_bytes()[:17], False)
    header, compressed = pipeline.read_header(packed)
    assert compressed and pipeline.saved_version(header) == (2, 79)
    zstd = tmp_path / "zstd.blend"
    try:
        import zstandard
    except ImportError:  # a Blender binary's own Python may lack it: the header stays compressed
        zstd.write_bytes(b"\x28\xb5\x2f\xfd" + os.urandom(32))
        header, compressed = pipeline.read_header(zstd)
        assert compressed and pipeline.saved_version(header) is None
    else:
        zstd.write_bytes(zstandard.ZstdCompressor().compress(b"BLENDER17-01v0503" + os.urandom(64)))
        header, compressed = pipeline.read_header(zstd)
        assert compressed and pipeline.saved_version(header) == (5, 3)


@pytest.mark.parametrize("pattern, name, matches", [
    ("location", "location", True),
    ("location", "location[0]", False),
    ("location*", "location[0]", True),
    ('pose.bones["arm*"].*', 'pose.bones["arm.L"].rotation_quaternion', True),
    ('pose.bones["arm*"].*', 'pose.bones["leg.L"].location', False),
    ("location[?]", "location[2]", True),
    ("location[?]", "location2", False),
    ("Ba?l", "Ball", True),
    ("*", "", True),
])
def test_wildcards_are_star_and_question_mark_only(pattern: str, name: str, matches: bool) -> None:
    assert pipeline.wildcard(pattern)(name) is matches


def test_the_running_count_says_the_time_left_at_the_pace_so_far() -> None:
    count = pipeline.Count(20)
    assert count.status() == "0/20 files"
    count.add(True, 10.0)
    count.add(False, 20.0)
    assert count.status() == "2/20 files, 1 failed, about 3:00 left"
    for _ in range(18):
        count.add(True, 60.0)
    assert count.status() == "20/20 files, 1 failed"
    assert pipeline.duration(3725.4) == "1:02:05"
