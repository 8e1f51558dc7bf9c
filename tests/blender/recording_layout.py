"""A stand-in for UILayout, which cannot be constructed in background Blender: it records what a
panel's draw() asks for, so tests can check every property and operator against Blender's RNA."""

from __future__ import annotations

from types import ModuleType, SimpleNamespace

import bpy


class _Collection(list):
    """A collection property of recorded operator properties: add() appends a new item."""

    def add(self) -> SimpleNamespace:
        item = SimpleNamespace()
        self.append(item)
        return item


class RecordedButton(SimpleNamespace):
    """The operator properties draw() sets on a button; collection properties collect their items."""

    def __getattr__(self, name: str) -> _Collection:
        collection = _Collection()
        setattr(self, name, collection)
        return collection


class RecordingLayout:
    """Records prop/operator/menu calls; every nested layout records into the same lists."""

    def __init__(self, calls: dict | None = None) -> None:
        self.calls = calls if calls is not None else {"prop": [], "operator": [], "operator_menu_enum": [], "label": []}
        self.use_property_split = self.use_property_decorate = False
        self.enabled = True

    def _nested(self, *args, **kwargs) -> "RecordingLayout":
        return RecordingLayout(self.calls)

    row = column = box = grid_flow = split = _nested

    def template_list(self, list_type: str, list_id: str, data, property_name: str, active_data,
                      active_property: str, **kwargs) -> None:
        self.calls.setdefault("template_list", []).append((list_type, data, property_name, active_data, active_property))

    def separator(self, **kwargs) -> None:
        pass

    def prop(self, data, name: str, **kwargs) -> None:
        self.calls["prop"].append((data, name))

    def prop_search(self, data, name: str, search_data, search_name: str, **kwargs) -> None:
        self.calls["prop"].append((data, name))
        self.calls.setdefault("prop_search", []).append((data, name, search_data, search_name))

    def label(self, text: str = "", icon: str = "NONE") -> None:
        self.calls["label"].append(text)

    def operator(self, idname: str, text: str = "", icon: str = "NONE", emboss: bool = True) -> RecordedButton:
        button = RecordedButton()
        self.calls["operator"].append((idname, text, icon, button))
        return button

    def menu(self, idname: str, text: str = "", icon: str = "NONE") -> None:
        self.calls.setdefault("menu", []).append(idname)
        self.calls.setdefault("menu_text", []).append(text)

    def operator_menu_enum(self, idname: str, prop: str, text: str = "") -> None:
        self.calls["operator_menu_enum"].append((idname, prop, text))


def menu_entry(menu: str, module: ModuleType):
    """The one draw function ``module`` appended to Blender's menu ``menu``."""
    (entry,) = [function for function in getattr(bpy.types, menu)._dyn_ui_initialize()
                if function.__module__ == module.__name__]
    return entry
