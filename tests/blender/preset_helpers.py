"""Shared by the preset tests: the repository's shipped presets, settings read back as plain
values, a user-preset folder emptied after each test, and a header layout recorder."""

from __future__ import annotations

import shutil
from pathlib import Path
from types import SimpleNamespace

import bpy
import numpy as np
import pytest

from conftest import ROOT
from core import presets

# The families the generic preset tests cover (RNA validation, applying to the panel settings, menus).
FAMILIES = ("interpolation", "retime", "ffd")


def shipped_names(family: str) -> list[str]:
    """The names of the presets this checkout ships for ``family`` (read at collection time)."""
    return sorted(presets.preset_name(path.stem) for path in (ROOT / "presets" / family).glob("*.toml"))


def values_of(data) -> dict:
    """Every property of an RNA struct (a PropertyGroup, operator properties) as plain Python:
    arrays as tuples, collections as lists of their items' values."""
    result = {}
    for prop in data.bl_rna.properties:
        if prop.identifier == "rna_type":
            continue
        value = getattr(data, prop.identifier)
        if prop.type == "COLLECTION":
            value = [values_of(item) for item in value]
        elif prop.type in {"BOOLEAN", "INT", "FLOAT"} and prop.is_array:
            value = tuple(value)
        result[prop.identifier] = value
    return result


def as_stored(data, key: str, value):
    """``value`` as Blender stores it in ``data.key``: FloatProperty holds float32."""
    probe = data.bl_rna.properties[key]
    if probe.type != "FLOAT":
        return tuple(value) if isinstance(value, (list, tuple)) else value
    stored = [float(np.float32(item)) for item in (value if probe.is_array else [value])]
    return tuple(stored) if probe.is_array else stored[0]


def user_root(keyrig) -> Path:
    return Path(bpy.utils.extension_path_user(keyrig.__name__, path="presets"))


@pytest.fixture
def user_presets(keyrig):
    """The user presets folder, emptied after the test so no preset leaks into the next one."""
    root = user_root(keyrig)
    yield root
    shutil.rmtree(root, ignore_errors=True)


class HeaderLayout:
    """Records what a panel's draw_header_preset asks for, with the layout each call was made on
    (so a test can read the ``enabled`` it was drawn with)."""

    def __init__(self, calls: list | None = None) -> None:
        self.calls = calls if calls is not None else []
        self.enabled = True

    def row(self, **kwargs) -> "HeaderLayout":
        return HeaderLayout(self.calls)

    def menu(self, idname: str, text: str = "", icon: str = "NONE") -> None:
        self.calls.append(("menu", idname, text, icon, None, self))

    def operator(self, idname: str, text: str = "", icon: str = "NONE") -> SimpleNamespace:
        button = SimpleNamespace()
        self.calls.append(("operator", idname, text, icon, button, self))
        return button
