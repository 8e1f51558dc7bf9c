"""Tier (b): the built zip, Blender's validator, and the extension installed as a user installs it."""

from __future__ import annotations

import subprocess
import tomllib
import zipfile
from pathlib import Path
from types import SimpleNamespace

import bpy
import pytest

import build_extension
from conftest import MODULE, ROOT, USER_RESOURCES

EDITORS = {"GRAPH_EDITOR", "DOPESHEET_EDITOR", "VIEW_3D"}


def _tracked(*folders: str) -> set[str]:
    listing = subprocess.run(
        ["git", "ls-files", *folders], cwd=ROOT, check=True, capture_output=True, text=True
    )
    return set(listing.stdout.split())


def test_zip_holds_exactly_the_manifest_the_package_and_the_presets(extension_zip: Path) -> None:
    names = set(zipfile.ZipFile(extension_zip).namelist())
    files = {name for name in names if not name.endswith("/")}
    expected = {"blender_manifest.toml"}
    expected |= {name.removeprefix("addon/") for name in _tracked("addon")}
    expected |= _tracked("presets")
    assert files == expected
    assert {"__init__.py", "sidebar.py", "core/__init__.py", "core/basis.py"} <= files
    for name in names:
        parts = Path(name).parts
        assert not any(part.startswith(".") or part == "__pycache__" for part in parts), name
        assert parts[0] not in {"tests", "benchmarks", "tools", "demo", "dist"}, name
        assert not name.endswith(".pyc"), name


def test_zip_passes_blenders_validator(extension_zip: Path) -> None:
    build_extension.validate(extension_zip)


def test_manifest_is_what_the_extension_platform_expects() -> None:
    manifest = build_extension.manifest()
    assert manifest["id"] == "keyrig"
    assert manifest["blender_version_min"] == "4.2.0"
    assert manifest["license"] == ["SPDX:GPL-3.0-or-later"]
    assert manifest["tags"] == ["Animation", "Rigging"]
    assert "permissions" not in manifest


def test_validator_rejects_a_broken_manifest(tmp_path: Path) -> None:
    # Proves the validation step can fail: a tagline ending in punctuation is refused by Blender.
    manifest = build_extension.stage(tmp_path) / "blender_manifest.toml"
    lines = manifest.read_text().splitlines()
    lines = ['tagline = "Ends with punctuation."' if line.startswith("tagline") else line for line in lines]
    manifest.write_text("\n".join(lines))
    with pytest.raises(SystemExit, match="validate failed"):
        build_extension.validate(tmp_path)


def test_installed_as_an_extension_in_the_user_repository(keyrig) -> None:
    assert keyrig.__name__ == MODULE
    assert MODULE in bpy.context.preferences.addons
    assert Path(keyrig.__file__).resolve().is_relative_to(USER_RESOURCES.resolve())


def test_sidebar_tab_is_registered_in_each_editor(keyrig) -> None:
    classes = keyrig.sidebar.CLASSES
    assert {cls.bl_space_type for cls in classes} == EDITORS
    for cls in classes:
        assert cls.is_registered, cls.__name__
        assert getattr(bpy.types, cls.__name__) is cls
        assert (cls.bl_region_type, cls.bl_category) == ("UI", "KeyRig")


class _RecordingLayout:
    """Stands in for UILayout, which cannot be constructed headless; records what draw() asks for."""

    def __init__(self) -> None:
        self.labels: list[tuple[str, str]] = []

    def label(self, *, text: str = "", icon: str = "NONE") -> None:
        self.labels.append((text, icon))


def test_panel_shows_the_manifest_version(keyrig) -> None:
    with (ROOT / "blender_manifest.toml").open("rb") as handle:
        version = tomllib.load(handle)["version"]
    icons = bpy.types.UILayout.bl_rna.functions["label"].parameters["icon"].enum_items.keys()
    for cls in keyrig.sidebar.CLASSES:
        layout = _RecordingLayout()
        cls.draw(SimpleNamespace(layout=layout), bpy.context)
        assert layout.labels and layout.labels[0][0] == f"KeyRig {version}"
        assert all(icon in icons for _, icon in layout.labels)
