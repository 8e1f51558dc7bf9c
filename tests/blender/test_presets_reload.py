"""A saved user preset survives disabling, reloading (importlib.reload, as Blender's Reload
Scripts does) and enabling the add-on, and then reads back exactly."""

from __future__ import annotations

import importlib

import bpy
import addon_utils  # only importable once bpy is (it lives in Blender's scripts/modules)

from conftest import MODULE
from preset_helpers import user_presets, values_of  # noqa: F401
from test_presets_blender import ODD_INTERPOLATION


def _raise(error: Exception) -> None:
    raise error


def test_a_saved_user_preset_survives_reloading_the_add_on(keyrig, scene, user_presets) -> None:
    settings = scene.keyrig_interpolation
    for key, value in ODD_INTERPOLATION.items():
        setattr(settings, key, value)
    saved = values_of(settings)
    assert bpy.ops.keyrig.preset_add(family="interpolation", name="Survivor", tooltip="Still here") == {"FINISHED"}

    addon_utils.disable(MODULE, default_set=True, handle_error=_raise)
    assert not hasattr(bpy.types, "KEYRIG_MT_interpolation_presets")
    menu_before = keyrig.interpolate_ui.CLASSES[1]
    package = importlib.reload(keyrig)
    addon_utils.enable(MODULE, default_set=True, handle_error=_raise)
    assert package.interpolate_ui.CLASSES[1] is not menu_before, "the reload did not reload the modules"

    library = package.preset_library
    assert library.names("interpolation")[-1] == "Survivor"
    assert library.describe("interpolation", "Survivor") == "Still here"
    bpy.ops.wm.read_homefile(use_empty=True)
    settings = bpy.context.scene.keyrig_interpolation
    assert values_of(settings) != saved
    assert bpy.ops.keyrig.preset_apply(family="interpolation", name="Survivor") == {"FINISHED"}
    assert values_of(settings) == saved
