"""The trail's operators: ``keyrig.trail_move_key`` moves a key point by a world-space offset (for
scripts, tests and the redo panel), ``keyrig.trail_edit`` is the modal tool that drags key points
in the 3D Viewport with the mouse."""

from __future__ import annotations

import bpy
import numpy as np
from bpy.props import FloatProperty, FloatVectorProperty, StringProperty

from . import trail_keys, trail_overlay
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


def key_under(context: bpy.types.Context, region: bpy.types.Region,
              mouse: tuple[int, int]) -> tuple[str, str, float] | None:
    """(object name, bone, frame) of the shown trail key point nearest the mouse within
    trail_overlay.PICK_RADIUS pixels, or None."""
    from bpy_extras.view3d_utils import location_3d_to_region_2d

    best, nearest = None, trail_overlay.PICK_RADIUS
    for item in trail_overlay.ensure(context):
        rows = np.flatnonzero(np.isin(item.frames, item.key_frames))
        for row in rows.tolist():
            if np.isnan(item.positions[row, 0]):
                continue
            place = location_3d_to_region_2d(region, region.data, item.positions[row])
            if place is None:
                continue
            distance = float(np.hypot(place.x - mouse[0], place.y - mouse[1]))
            if distance <= nearest:
                best, nearest = (item.name, item.bone, float(item.frames[row])), distance
    return best


_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


_HINTS = "X/Y/Z: axis · LMB: confirm · Esc/RMB: cancel"


class KEYRIG_OT_trail_edit(bpy.types.Operator):
    """Drag a key point of a motion trail in the view: the key moves with it in the view plane
    (X, Y or Z keeps it on that axis), or with Alt slides along the trail to another frame; click
    to confirm, Esc or right-click to cancel"""

    bl_idname = "keyrig.trail_edit"
    bl_label = "Edit Trail"
    bl_options = {"REGISTER", "UNDO", "BLOCKING"}

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        area = context.area
        if area is None or area.type != "VIEW_3D":
            cls.poll_message_set("Edit Trail works in a 3D Viewport")
            return False
        if not context.scene.keyrig_trail.show:
            cls.poll_message_set("Show the trails first (Sidebar ▸ KeyRig ▸ Trail)")
            return False
        return True

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        if not any(len(item.key_frames) for item in trail_overlay.ensure(context)):
            self.report({"ERROR"}, "No trail with location keys is shown: select a keyed object or pose bone")
            return {"CANCELLED"}
        # Started from the sidebar or the header, the mouse is measured in the viewport itself.
        self.area = context.area
        self.region = next(region for region in self.area.regions if region.type == "WINDOW")
        self.move = self.slide = None
        self.axis = ""
        self.mouse = self._mouse(event)
        trail_overlay.hover = key_under(context, self.region, self.mouse)
        context.window_manager.modal_handler_add(self)
        self._header("Edit Trail: drag a key point (LMB), or slide it in time (Alt+LMB) · " + _HINTS)
        trail_overlay.redraw()
        return {"RUNNING_MODAL"}

    def _mouse(self, event: bpy.types.Event) -> tuple[int, int]:
        return event.mouse_x - self.region.x, event.mouse_y - self.region.y

    def _header(self, text: str | None) -> None:
        self.area.header_text_set(text)

    def _finish(self) -> None:
        self._header(None)
        trail_overlay.hover = None
        trail_overlay.redraw()

    def _offset(self, mouse: tuple[int, int]) -> np.ndarray:
        from bpy_extras.view3d_utils import region_2d_to_location_3d

        anchor = self.move.start
        start = np.array(region_2d_to_location_3d(self.region, self.region.data, self.mouse, anchor))
        here = np.array(region_2d_to_location_3d(self.region, self.region.data, mouse, anchor))
        offset = here - start
        if self.axis:
            axis = np.array(_AXES[self.axis])
            offset = axis * float(offset @ axis)
        return offset

    def _drag(self, mouse: tuple[int, int]) -> None:
        offset = self._offset(mouse)
        try:
            trail_keys.preview(self.move, offset)
        except Refusal as refusal:
            self._header(f"Edit Trail: {refusal}")
            return
        self.offset = offset
        trail_overlay.forget({self.move.obj.as_pointer()})
        axis = f" along {self.axis}" if self.axis else ""
        self._header(f"Edit Trail: {self.move.label} frame {self.move.frame:g}: offset {_vector_text(offset)}{axis}"
                     f" · {_HINTS}")

    def _slide_to(self, mouse: tuple[int, int]) -> None:
        """The key slid to the trail frame (as the trail was when the slide began) nearest the
        mouse on screen, within its neighbouring keys."""
        from bpy_extras.view3d_utils import location_3d_to_region_2d

        frames, positions = self.path
        inside = (frames > self.slide.low) & (frames < self.slide.high) & ~np.isnan(positions[:, 0])
        best, nearest = self.slide.frame, np.inf
        for frame, position in zip(frames[inside].tolist(), positions[inside]):
            place = location_3d_to_region_2d(self.region, self.region.data, position)
            if place is not None and np.hypot(place.x - mouse[0], place.y - mouse[1]) < nearest:
                best, nearest = frame, float(np.hypot(place.x - mouse[0], place.y - mouse[1]))
        self.to_frame = self.slide.slide(best)
        trail_overlay.forget({self.slide.obj.as_pointer()})
        self._header(f"Edit Trail: slide the key of {self.slide.label} from frame {self.slide.frame:g} to "
                     f"{self.to_frame:g} ({self.to_frame - self.slide.frame:+g}) · LMB: confirm · Esc/RMB: cancel")

    def _start(self, context: bpy.types.Context, hovered: tuple[str, str, float], alt: bool, mouse) -> None:
        if alt:
            self.slide = trail_keys.find_slide(*hovered)
            item = trail_overlay._cache[hovered[:2]]
            self.path = (item.frames.copy(), item.positions.copy())
            self.to_frame = self.slide.frame
            self._slide_to(mouse)
        else:
            self.move = trail_keys.find(context.scene, *hovered)
            trail_keys.prepare(self.move, context)
            self.mouse, self.offset = mouse, np.zeros(3)
            self._drag(mouse)
        trail_overlay.hover = hovered

    def modal(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        mouse = self._mouse(event)
        if event.type in {"ESC", "RIGHTMOUSE"} and event.value == "PRESS":
            for edit in (self.move, self.slide):
                if edit is not None:
                    edit.restore()
            self._finish()
            return {"CANCELLED"}
        if self.move is None and self.slide is None:
            if event.type == "MOUSEMOVE":
                hovered = key_under(context, self.region, mouse)
                if hovered != trail_overlay.hover:
                    trail_overlay.hover = hovered
                    trail_overlay.redraw()
                return {"RUNNING_MODAL"}
            if event.type == "LEFTMOUSE" and event.value == "PRESS":
                hovered = key_under(context, self.region, mouse)
                if hovered is not None:
                    try:
                        self._start(context, hovered, event.alt, mouse)
                    except Refusal as refusal:
                        self.move = self.slide = None
                        self._header(f"Edit Trail: {refusal}")
                return {"RUNNING_MODAL"}
            return {"PASS_THROUGH"}
        if event.type == "LEFTMOUSE" and event.value == "RELEASE":
            return self._confirm(context)
        if self.slide is not None:
            if event.type == "MOUSEMOVE":
                self._slide_to(mouse)
        elif event.type == "MOUSEMOVE":
            self._drag(mouse)
        elif event.type in _AXES and event.value == "PRESS":
            self.axis = "" if self.axis == event.type else event.type
            self._drag(mouse)
        return {"RUNNING_MODAL"}

    def _confirm(self, context: bpy.types.Context) -> set[str]:
        self._finish()
        if self.slide is not None:
            self.report({"INFO"}, f"Slid the keys of {self.slide.label} from frame {self.slide.frame:g} to "
                        f"{self.to_frame:g}")
            return {"FINISHED"}
        move = self.move
        try:
            change, how = trail_keys.solve(move, self.offset, context)
        except Refusal as refusal:
            self.report({"ERROR"}, f"{refusal}; nothing was changed")
            return {"CANCELLED"}
        self.report({"INFO"}, f"Moved the key of {move.label} at frame {move.frame:g} by {_vector_text(self.offset)}"
                    f" in the world: location {_vector_text(change)}" + (f" ({how})" if how else ""))
        return {"FINISHED"}


CLASSES = (KEYRIG_OT_trail_move_key, KEYRIG_OT_trail_edit)
register, unregister = bpy.utils.register_classes_factory(CLASSES)
