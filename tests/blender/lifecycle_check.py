"""Run in a fresh interpreter by test_lifecycle.py: install, enable/disable twice, reload, exit.

Exits 0 only if every check holds and the interpreter shuts down cleanly; bpy 4.2 segfaults and 4.5
hangs at exit when a Python-defined class is left registered, so a clean exit is itself a check.
Usage: python lifecycle_check.py KEYRIG_ZIP
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import bpy
import addon_utils  # only importable once bpy is (it lives in Blender's scripts/modules)

MODULE = "bl_ext.user_default.keyrig"


def handler_counts() -> dict[str, int]:
    return {
        name: len(handlers)
        for name in dir(bpy.app.handlers)
        if isinstance(handlers := getattr(bpy.app.handlers, name), list)
    }


MENUS = ("GRAPH_MT_key", "DOPESHEET_MT_key", "GRAPH_MT_context_menu", "DOPESHEET_MT_context_menu", "VIEW3D_MT_object")


def keyrig_classes() -> set[str]:
    return {name for name in dir(bpy.types) if name.startswith("KEYRIG_")}


def keyrig_leftovers() -> list[str]:
    """Anything KeyRig adds outside its classes: scene settings, menu entries, shortcuts."""
    leftovers = [name for name in dir(bpy.types.Scene) if name.startswith("keyrig_")]
    for keymap in bpy.context.window_manager.keyconfigs.addon.keymaps:
        leftovers += [f"{keymap.name}: {item.type}" for item in keymap.keymap_items
                      if (item.idname == "wm.call_menu" and item.properties.name.startswith("KEYRIG_"))
                      or item.idname.startswith("keyrig.")
                      or (item.idname == "wm.context_toggle" and "keyrig_" in item.properties.data_path)]
    for menu in MENUS:
        draw_functions = getattr(bpy.types, menu)._dyn_ui_initialize()
        leftovers += [f"{menu}: {function.__name__}" for function in draw_functions
                      if function.__module__.startswith(MODULE)]
    return leftovers


def expected_classes(package) -> set[str]:
    """The Operator, Panel and Menu classes the package's modules register (by name in bpy.types)."""
    return {
        cls.__name__
        for module in package._MODULES
        for cls in module.CLASSES
        if not issubclass(cls, bpy.types.PropertyGroup)
    }


def interpolation_settings() -> dict:
    settings = bpy.context.scene.keyrig_interpolation
    return {name: getattr(settings, name) for name in settings.bl_rna.properties.keys() if name != "rna_type"}


def check(condition: bool, message: str) -> None:
    if not condition:
        raise SystemExit(f"lifecycle check failed: {message}")


def main(zip_path: str) -> None:
    handlers_before = handler_counts()
    path_before = list(sys.path)

    result = bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=False)
    check(result == {"FINISHED"}, f"install returned {result}")
    check(not keyrig_classes(), "classes registered before the extension was enabled")

    for cycle in (1, 2):
        addon_utils.enable(MODULE, default_set=True, handle_error=None)
        package = sys.modules[MODULE]
        expected = expected_classes(package)
        check(keyrig_classes() == expected, f"cycle {cycle}: registered {keyrig_classes()}, expected {expected}")
        check(bool(keyrig_leftovers()), f"cycle {cycle}: no scene settings or menu entries registered")
        check({"interpolation", "retime"} <= {family.id for family in package.preset_library.families()},
              f"cycle {cycle}: preset families {package.preset_library.families()}")
        if cycle == 1:
            # A user preset saved now must outlive both disables and the reload below.
            bpy.context.scene.keyrig_interpolation.tension = 0.375
            bpy.context.scene.keyrig_interpolation.mode = "TCB"
            saved = interpolation_settings()
            check(bpy.ops.keyrig.preset_add(family="interpolation", name="Lifecycle") == {"FINISHED"},
                  "saving a user preset failed")
        addon_utils.disable(MODULE, default_set=True, handle_error=None)
        check(not keyrig_classes(), f"cycle {cycle}: left registered after disable: {keyrig_classes()}")
        check(not keyrig_leftovers(), f"cycle {cycle}: left behind: {keyrig_leftovers()}")
        check(not package.preset_library.families(), f"cycle {cycle}: preset families left registered")
        check(handler_counts() == handlers_before, f"cycle {cycle}: handlers leaked")

    # A reload re-runs the package's code, sub-modules included, and it must still register cleanly.
    panel_before = package.sidebar.KEYRIG_PT_graph_editor
    package = importlib.reload(package)
    check(package.sidebar.KEYRIG_PT_graph_editor is not panel_before, "reload did not reload sub-modules")
    addon_utils.enable(MODULE, default_set=True, handle_error=None)
    check(keyrig_classes() == expected_classes(package), "not everything registered after reload")
    check("Lifecycle" in package.preset_library.names("interpolation"), "the user preset did not survive")
    bpy.ops.wm.read_homefile(use_empty=True)
    check(bpy.ops.keyrig.preset_apply(family="interpolation", name="Lifecycle") == {"FINISHED"}, "applying failed")
    check(interpolation_settings() == saved, f"the user preset read back as {interpolation_settings()}, not {saved}")
    addon_utils.disable(MODULE, default_set=True, handle_error=None)
    check(not keyrig_classes(), "left registered after reload and disable")
    check(not keyrig_leftovers(), f"left behind after reload: {keyrig_leftovers()}")
    check(handler_counts() == handlers_before, "handlers leaked after reload")

    # Every module loaded from the extension's folder lives under bl_ext (relative imports only).
    folder = Path(package.__file__).parent.resolve()
    strays = [
        name
        for name, module in list(sys.modules.items())
        if (file := getattr(module, "__file__", None))
        and Path(file).resolve().is_relative_to(folder)
        and not name.startswith(MODULE)
    ]
    check(not strays, f"modules outside {MODULE}: {strays}")
    check(sys.path == path_before, "sys.path changed")
    print("lifecycle: ok")


if __name__ == "__main__":
    main(sys.argv[1])
