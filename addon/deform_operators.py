"""What the deformer operators (FFD and wires) share: refusals, finding and checking the objects
they work on, the target property, reporting, and the object state they leave behind.

Every operator finds its work first and checks all of it before it changes anything, so a refusal
(``Refusal``, reported with "nothing was changed") leaves the file as it was.
"""

from __future__ import annotations

from collections.abc import Iterable

import bpy
import numpy as np
from bpy.props import BoolProperty, StringProperty

from . import ffd_geometry


class Refusal(Exception):
    """A reason, in the user's words, why an operator does nothing."""


def object_named(name: str) -> bpy.types.Object:
    obj = bpy.data.objects.get(name)
    if obj is None:
        raise Refusal(f"There is no object called '{name}'")
    return obj


def check_editable(obj: bpy.types.Object) -> None:
    if obj.library is not None:
        raise Refusal(f"'{obj.name}' is linked from '{obj.library.filepath}': make it local, or "
                      "add a library override, first")
    if obj.mode == "EDIT":
        raise Refusal(f"'{obj.name}' is in Edit Mode: switch to Object Mode (Tab) first, so its "
                      "edits are in the mesh")


def check_data_editable(obj: bpy.types.Object) -> None:
    check_editable(obj)
    data = obj.data
    if data.library is not None or data.override_library is not None:
        raise Refusal(f"'{obj.name}' uses the {ffd_geometry.kind(obj)} data '{data.name}' from a library, which "
                      "cannot be changed here: make it local first")


class TargetProperties:
    target: StringProperty(
        name="Object", description="The object to work on, by name (for scripts); empty: the "
        "selected objects (a selected cage stands for the object it deforms)",
        options={"SKIP_SAVE"},
    )


def selected(context: bpy.types.Context, target: str) -> list[bpy.types.Object]:
    """The object named `target`, or the selected objects and the active one."""
    if target:
        return [object_named(target)]
    objects = list(getattr(context, "selected_objects", None) or ())
    active = getattr(context, "active_object", None)
    if active is not None and active not in objects:
        objects.append(active)
    return objects


def keep_targets_active(context: bpy.types.Context, targets: list[bpy.types.Object]) -> None:
    """After a deformer's helper object (a cage, a wire's rest) is removed: its targets selected
    and the last one active, so the Properties editor stays on the object worked on instead of
    jumping to the Scene tab."""
    layer = context.view_layer
    shown = [obj for obj in targets if layer.objects.get(obj.name) == obj]
    for obj in shown:
        obj.select_set(True)
    if shown:
        layer.objects.active = shown[-1]


def plural(count: int, word: str) -> str:
    return f"{count} {word}{'' if count == 1 else 's'}"


def own_data(obj: bpy.types.Object) -> str:
    """Give the object its own copy of data other objects share, as Blender's own Apply (single
    user) does, so a bake changes this object once and no other; the report's note, or ""."""
    data = obj.data
    if data.users <= 1:
        return ""
    obj.data = data.copy()
    return f"; '{obj.name}' now has its own copy of the shared {ffd_geometry.kind(obj)} '{data.name}'"


class ShapeKeyOptions:
    """Bake to Shape Key's own option, beside each deformer's ``name`` for the new key."""

    keep_modifier: BoolProperty(
        name="Keep Modifier", default=False,
        description="Keep the deformer (the new key then starts at value 0, so the deformation is "
        "not doubled)",
    )

    def check_name(self) -> None:
        if not self.name.strip():
            raise Refusal("The shape key needs a name")


def write_shape_key(obj: bpy.types.Object, name: str, positions, keep_modifier: bool) -> str:
    """A new shape key `name` on the object's basis holding `positions` (a Basis made first when it
    has none), at value 0 when the deformer stays (so it is not doubled), else 1; the report's
    note about copied data, or ""."""
    note = own_data(obj)
    if obj.data.shape_keys is None:
        obj.shape_key_add(name="Basis", from_mix=False)
    key = obj.shape_key_add(name=name, from_mix=False)
    key.points.foreach_set("co", np.asarray(positions, np.float32).ravel())
    key.value = 0.0 if keep_modifier else 1.0
    obj.data.update()
    return note


class ReportingOperator(TargetProperties):
    """An undoable operator whose ``run`` returns its report or raises a Refusal."""

    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context: bpy.types.Context) -> set[str]:
        return self.run_and_report(context)

    def run_and_report(self, context: bpy.types.Context, notes: Iterable[str] = ()) -> set[str]:
        """``run``, reporting its message (and ``notes``) or its refusal."""
        try:
            message = self.run(context)
        except Refusal as refusal:
            self.report({"ERROR"}, f"{refusal}; nothing was changed")
            return {"CANCELLED"}
        self.report({"INFO"}, message + "".join(f"; {note}" for note in notes))
        return {"FINISHED"}

    def run(self, context: bpy.types.Context) -> str:
        raise NotImplementedError
