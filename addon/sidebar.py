"""The "KeyRig" tab in the sidebar (N panel) of the Graph Editor, Dope Sheet and 3D Viewport.

Each editor gets its own root panel; the tools of later capabilities add child panels to these.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import bpy

CATEGORY = "KeyRig"
# Where the manifest lives once the extension is built: beside this file, at the package root.
_MANIFEST = Path(__file__).with_name("blender_manifest.toml")


def _read_version() -> str:
    """KeyRig's version, read from the manifest, the one place it is written down."""
    with _MANIFEST.open("rb") as handle:
        return tomllib.load(handle)["version"]


VERSION = _read_version()


class _KeyRigPanel:
    bl_region_type = "UI"
    bl_category = CATEGORY
    bl_label = "KeyRig"

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        layout.label(text=f"KeyRig {VERSION}", icon="IPO_BEZIER")


class KEYRIG_PT_graph_editor(_KeyRigPanel, bpy.types.Panel):
    bl_space_type = "GRAPH_EDITOR"


class KEYRIG_PT_dope_sheet(_KeyRigPanel, bpy.types.Panel):
    bl_space_type = "DOPESHEET_EDITOR"


class KEYRIG_PT_view_3d(_KeyRigPanel, bpy.types.Panel):
    bl_space_type = "VIEW_3D"


CLASSES = (KEYRIG_PT_graph_editor, KEYRIG_PT_dope_sheet, KEYRIG_PT_view_3d)
register, unregister = bpy.utils.register_classes_factory(CLASSES)


def panel_module_registrar(classes: tuple[type, ...], settings: str, settings_type: type, label: str):
    """register()/unregister() for a panel module: its classes in order, and the scene settings
    ``Scene.<settings>`` its panels edit (library-overridable, as artists' per-shot settings are)."""
    register_classes, unregister_classes = bpy.utils.register_classes_factory(classes)

    def register_module() -> None:
        register_classes()
        setattr(bpy.types.Scene, settings, bpy.props.PointerProperty(
            type=settings_type, name=label, override={"LIBRARY_OVERRIDABLE"}))

    def unregister_module() -> None:
        delattr(bpy.types.Scene, settings)
        unregister_classes()

    return register_module, unregister_module
