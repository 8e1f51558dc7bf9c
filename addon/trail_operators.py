"""``keyrig.trail_move_key``: move a trail's key point by a world-space offset, for scripts, tests
and the redo panel (the non-interactive core of dragging it in the viewport)."""

from __future__ import annotations

import bpy
import numpy as np
from bpy.props import FloatProperty, FloatVectorProperty, StringProperty

from . import trail_keys
from .deform_operators import Refusal


def _vector_text(values: np.ndarray) -> str:
    return "(" + ", ".join(f"{value:.4g}" for value in values.tolist()) + ")"


class KEYRIG_OT_trail_move_key(bpy.types.Operator):
    """Move the key of an object's or a bone's location at a frame so that its world position there
    moves by an offset, through every parent"""

    bl_idname = "keyrig.trail_move_key"
    bl_label = "Move Trail Key"
    bl_options = {"REGISTER", "UNDO"}

    object: StringProperty(name="Object", description="The object whose key moves, by name")
    bone: StringProperty(name="Bone", description="The pose bone whose key moves; empty: the object itself")
    frame: FloatProperty(name="Frame", description="The frame of the key (all three location channels keyed there)")
    offset: FloatVectorProperty(name="Offset", size=3, subtype="TRANSLATION",
                                description="How far the world position at the frame moves, in world space")

    def execute(self, context: bpy.types.Context) -> set[str]:
        offset = np.array(self.offset, dtype=np.float64)
        try:
            if not np.all(np.isfinite(offset)):
                raise Refusal(f"The offset must be finite, got {_vector_text(offset)}")
            move = trail_keys.find(context.scene, self.object, self.bone, self.frame)
            change, how = trail_keys.solve(move, offset, context)
        except Refusal as refusal:
            self.report({"ERROR"}, f"{refusal}; nothing was changed")
            return {"CANCELLED"}
        message = (f"Moved the key of {move.label} at frame {self.frame:g} by {_vector_text(offset)} in the "
                   f"world: location {_vector_text(change)}")
        self.report({"INFO"}, message + (f" ({how})" if how else ""))
        return {"FINISHED"}


CLASSES = (KEYRIG_OT_trail_move_key,)
register, unregister = bpy.utils.register_classes_factory(CLASSES)
