"""Motion retiming operators: ``keyrig.retime_scale``, ``keyrig.retime_fps``, ``keyrig.retime_pins``.

Each builds a time map (``core.retime``), maps the keys of the F-curves in scope through it
(handles keep their slopes in value per second), and, for the whole scene, the markers, frame and
preview ranges, NLA strips and the scene's frame rate.  Everything is computed before anything is
written: one refused curve (keys that would collide) cancels the whole operation.  Each takes a
retime preset by name (``preset=``): the shipped ones are the common frame-rate conversions.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import bpy
import numpy as np
from bpy.props import BoolProperty, CollectionProperty, EnumProperty, FloatProperty, StringProperty

from . import anim_data, outcome, preset_library, progress, retime_modifiers, retime_scene
from .core import timing
from .core.interpolation import INTERPOLATION_ELASTIC, INTERPOLATION_SINE, Keys

SCOPES = (
    ("AUTO", "Auto", "Selected keys in an animation editor; the selected objects' animation elsewhere"),
    ("SELECTED_KEYS", "Selected Keys", "Only the selected keys of the animation editor's visible F-curves"),
    ("OBJECTS", "Selected Objects", "Every key of the selected objects' animation"),
    ("SCENE", "Whole Scene", "Every animated object, the markers, frame and preview ranges and NLA strips "
     "(and, for frame-rate conversion, the scene's frame rate)"),
)

SUBFRAMES = (
    ("KEEP", "Keep Sub-frames", "Keys land wherever the map puts them, between frames too"),
    ("SNAP", "Snap to Frames", "Round keys to whole frames; refuse if two keys would land on one frame"),
    ("SNAP_KEEP_COLLIDING", "Snap, Keep Collisions", "Round keys to whole frames, but leave keys that "
     "would land on one frame where they are, and report them"),
)


def scene_rate(scene: bpy.types.Scene) -> float:
    """The scene's frame rate in frames per second (29.97 is fps 30 over fps_base 1.001)."""
    return scene.render.fps / scene.render.fps_base


FPS_PIVOTS = (
    ("START", "Scene Start", "The scene's start frame stays where it is (a shot at 1001 still starts at 1001)"),
    ("FRAME", "Frame", "The frame given in Pivot Frame stays where it is (0 counts seconds from frame 0)"),
)


#: Retime presets hold the Retime panel's settings, pins aside; each operator takes the ones it has.
PRESETS = preset_library.Family("retime", "Retime", settings="keyrig_retime", keys=(
    "scope", "subframes", "exclude", "factor", "pivot", "fps_from", "fps_to", "ease"))


class KEYRIG_PG_retime_pin(bpy.types.PropertyGroup):
    """One retime pin: the frame ``old`` moves to ``new``; its ``name`` is a label ("Contact").

    Scripts pass pins as dicts, and Blender needs every property in each: {"name": "", "old": 13,
    "new": 16}."""

    old: FloatProperty(name="Old", description="Frame before retiming", default=1.0)
    new: FloatProperty(name="New", description="Where that frame lands", default=1.0)


class RetimeProperties:
    """Options every retime operator shares."""

    scope: EnumProperty(name="Scope", items=SCOPES, default="AUTO", description="What to retime")
    subframes: EnumProperty(name="Sub-frames", items=SUBFRAMES, default="KEEP",
                            description="What to do with keys that land between frames")
    exclude: StringProperty(name="Exclude", default="",
                            description="Whole Scene only: names of objects to leave alone, comma-separated")
    measure: BoolProperty(name="Measure Deviation", default=True,
                          description="Report how far the retimed keys stray from the exact retimed motion, "
                          "sampled (turn off to save time on very large scenes)")


@dataclass
class _Work:
    """Everything one run will write, computed and checked before any of it is."""

    whole_curves: bool
    curves: list[tuple[bpy.types.FCurve, Keys, Keys]] = field(default_factory=list)
    kept_subframe: int = 0
    deviation: float = 0.0
    unmeasured: int = 0
    periods: list[tuple[bpy.types.FCurve, np.ndarray]] = field(default_factory=list)
    modifiers: list[retime_modifiers.Write] = field(default_factory=list)
    modified_curves: int = 0
    legacy_noise: int = 0
    affine: bool = True
    scene: retime_scene.ScenePlan | None = None
    unread: tuple[str, ...] = ()
    """The key attributes the curves were read without (never written back)."""
    together: list[bpy.types.FCurve] = field(default_factory=list)
    """Curves retimed together (timing.retime_laid_out): their keys laid end to end in
    ``together_keys`` (before, after) at ``together_offsets``."""
    together_keys: tuple[Keys, Keys] | None = None
    together_offsets: np.ndarray | None = None

    def fcurves(self) -> list[bpy.types.FCurve]:
        """Every F-curve this run retimes."""
        return self.together + [fcurve for fcurve, _, _ in self.curves]

    def keys(self) -> int:
        together = len(self.together_keys[0].co) if self.together_keys else 0
        return together + sum(len(before.co) for _, before, _ in self.curves)


#: The progress cursor moves on every this many curves planned.
_PROGRESS_CURVES = 256


class _RetimeOperator(RetimeProperties, preset_library.PresetOperator):
    bl_options = {"REGISTER", "UNDO"}
    preset_family = PRESETS

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        if context.scene is not None:
            return True
        cls.poll_message_set("Needs a scene")
        return False

    def draw(self, context: bpy.types.Context) -> None:
        """The redo panel: the operator's own options, then where it applies; Exclude only for
        the Whole Scene, the only scope it affects."""
        layout = self.layout
        layout.use_property_split = True
        self.draw_own(layout)
        layout.prop(self, "scope")
        layout.prop(self, "subframes")
        if self.scope == "SCENE":
            layout.prop(self, "exclude")

    def draw_own(self, layout: bpy.types.UILayout) -> None:
        raise NotImplementedError

    def time_map(self, context: bpy.types.Context) -> timing.TimeMap:
        raise NotImplementedError

    def retime_scene_rate(self) -> tuple[int, float] | None:
        """(fps, fps_base) to give the scene in Whole Scene scope, or None to keep its rate."""
        return None

    def _plan(self, curves: anim_data.CurveSet, whole_curves: bool, time_map: timing.TimeMap,
              update=lambda step: None) -> _Work:
        """Map every curve's keys; raises ValueError (naming the F-curve) if any cannot be mapped.
        Pivots and pins are scene frames: a curve tweaked through an NLA strip is retimed on the
        strip's clock.  ``update(n)`` hears that n curves are done, now and then."""
        work = _Work(whole_curves, affine=isinstance(time_map, timing.AffineMap))
        snap = "KEEP" if self.subframes == "KEEP" else "SNAP"
        collisions = "KEEP_SUBFRAME" if self.subframes == "SNAP_KEEP_COLLIDING" else "REFUSE"
        clocks: dict[tuple[float, float], timing.TimeMap] = {}
        measured: list[tuple[Keys, Keys, np.ndarray, list[timing.TimeMap]]] = []
        # What a retime never needs is never read: the selection of whole curves, and the easing
        # unless measuring evaluates Sine segments (read below where there are any).
        work.unread = (("select",) if whole_curves else ()) + ("easing",)
        one_by_one = self._plan_together(work, curves, time_map, snap, measured)
        update(len(work.together))
        for index, fcurve in enumerate(one_by_one):
            if index % _PROGRESS_CURVES == 0:
                update(len(work.together) + index)
            before = anim_data.read_keys(fcurve, work.unread)
            moving = np.ones(len(before.co), dtype=bool) if whole_curves else before.select
            if not moving.any():
                continue
            clock = curves.clocks.get(fcurve.as_pointer())
            if clock is None:
                curve_map = time_map
            else:
                # One map per clock, so that measuring can take the curves of one clock together.
                curve_map = clocks.setdefault(clock, timing.LocalTimeMap(time_map, *clock))
            try:
                mapped = timing.retime_keys(before, curve_map, moving)
                snapped = _snap(mapped, snap, collisions, moving, clock)
                if whole_curves and self.measure:
                    if (before.interpolation == INTERPOLATION_SINE).any():
                        easing = np.empty(len(before.co), dtype=np.int32)
                        fcurve.keyframe_points.foreach_get("easing", easing)
                        before.easing[:] = snapped.keys.easing[:] = easing
                    measured.append((before, snapped.keys, np.array([0, len(before.co)]), [curve_map]))
                if (before.interpolation == INTERPOLATION_ELASTIC).any():
                    # An elastic key's period is in frames: it stretches with its segment.
                    periods = np.empty(len(before.co), dtype=np.float32)
                    fcurve.keyframe_points.foreach_get("period", periods)
                    work.periods.append((fcurve, timing.stretched_lengths(before, snapped.keys, periods)))
                # A whole curve's modifiers keep their timing relative to its keys.
                writes = retime_modifiers.plan(fcurve, before, curve_map) if whole_curves else []
            except ValueError as error:
                raise ValueError(f"{anim_data.curve_label(fcurve)}: {error}") from None
            if collisions == "KEEP_SUBFRAME":
                work.kept_subframe += snapped.kept_subframe
            work.modifiers += writes
            work.modified_curves += bool(writes)
            work.legacy_noise += whole_curves and any(map(retime_modifiers.legacy_noise, fcurve.modifiers))
            work.curves.append((fcurve, before, snapped.keys))
        if measured:
            # Against the exact composition v(f⁻¹(t)), which only holds for whole curves: every
            # curve measured in one call, those retimed together and those one by one.
            befores, afters, offsets, maps = zip(*measured)
            starts = np.cumsum([0] + [len(keys.co) for keys in befores[:-1]])
            laid_out = np.concatenate([[0]] + [start + part[1:] for start, part in zip(starts, offsets)])
            deviations, unmeasured = timing.max_deviations(_end_to_end(befores), _end_to_end(afters), laid_out,
                                                           [time_map for part in maps for time_map in part])
            work.deviation = max(work.deviation, float(deviations.max(initial=0.0)))
            work.unmeasured += int(unmeasured.sum())
        return work

    def _plan_together(self, work: _Work, curves: anim_data.CurveSet, time_map: timing.TimeMap, snap: str,
                       measured: list) -> list[bpy.types.FCurve]:
        """Retime in one pass (timing.retime_laid_out) the whole curves that need nothing of their
        own: no NLA clock, no modifiers, no Elastic keys, sub-frames kept.  Returns the curves left
        to retime one by one, in order: all of them when the pass refuses (one by one, the first
        bad curve is then found and named)."""
        if not work.whole_curves or snap != "KEEP":
            return list(curves.fcurves)
        chosen = [fcurve for fcurve in curves.fcurves
                  if fcurve.as_pointer() not in curves.clocks and not len(fcurve.modifiers)]
        before, offsets = anim_data.read_laid_out(chosen, work.unread)
        curve_of_key = np.repeat(np.arange(len(chosen)), np.diff(offsets))
        elastic = np.zeros(len(chosen), dtype=bool)
        elastic[curve_of_key[before.interpolation == INTERPOLATION_ELASTIC]] = True
        empty = np.diff(offsets) == 0
        if elastic.any() or empty.any():
            keep = ~elastic & ~empty
            rows = keep[curve_of_key]
            before = Keys(**{field.name: getattr(before, field.name)[rows] for field in dataclasses.fields(Keys)})
            chosen = [fcurve for fcurve, kept in zip(chosen, keep.tolist()) if kept]
            offsets = np.concatenate([[0], np.cumsum(np.diff(offsets)[keep])])
            curve_of_key = np.repeat(np.arange(len(chosen)), np.diff(offsets))
        if not chosen:
            return list(curves.fcurves)
        try:
            after = timing.retime_laid_out(before, offsets, time_map)
        except ValueError:
            return list(curves.fcurves)
        if self.measure:
            sine = before.interpolation == INTERPOLATION_SINE
            if sine.any():
                bounds = offsets.tolist()
                for curve in np.unique(curve_of_key[sine]).tolist():
                    chosen[curve].keyframe_points.foreach_get("easing", before.easing[bounds[curve]:bounds[curve + 1]])
                after.easing[:] = before.easing
            measured.append((before, after, offsets, [time_map] * len(chosen)))
        work.together, work.together_keys, work.together_offsets = chosen, (before, after), offsets
        done = {fcurve.as_pointer() for fcurve in chosen}
        return [fcurve for fcurve in curves.fcurves if fcurve.as_pointer() not in done]

    def execute(self, context: bpy.types.Context) -> set[str]:
        if not self.apply_preset():
            return {"CANCELLED"}
        try:
            time_map = self.time_map(context)
        except ValueError as error:
            self.report({"ERROR"}, f"{error}; nothing was changed")
            return {"CANCELLED"}
        whole_scene = self.scope == "SCENE"
        if whole_scene:
            tweaking = retime_scene.tweaking(context.scene, self.exclude)
            if tweaking:
                self.report({"ERROR"}, f"Whole Scene retimes NLA strips, so it needs tweak mode off: {tweaking}; "
                            "nothing was changed")
                return {"CANCELLED"}
        curves, whole_curves, problem = anim_data.gather(context, self.scope, self.exclude, retiming=True)
        if curves is None:
            self.report({"ERROR"}, f"Nothing to retime: {problem}")
            return {"CANCELLED"}
        keys = sum(len(fcurve.keyframe_points) for fcurve in curves.fcurves)
        label = f"KeyRig: retiming {keys:,} keys on {len(curves.fcurves):,} F-curves"
        with progress.shown(context, label, keys, steps=len(curves.fcurves) + 1) as update:
            try:
                work = self._plan(curves, whole_curves, time_map, update)
                if whole_scene:
                    retimed = {fcurve.as_pointer() for fcurve in work.fcurves()}
                    work.scene = retime_scene.plan(context.scene, time_map, self.retime_scene_rate(), self.exclude, retimed)
                    work.curves += work.scene.curves
            except ValueError as error:
                self.report({"ERROR"}, f"{error}; nothing was changed")
                return {"CANCELLED"}
            if not work.fcurves() and not whole_scene:
                skipped = curves.skipped_text()
                self.report({"ERROR"}, "No keys to retime" + (f" ({skipped})" if skipped else ""))
                return {"CANCELLED"}
            update(len(curves.fcurves))
            if work.together:
                anim_data.write_laid_out(work.together, work.together_keys[1], work.together_keys[0],
                                         work.together_offsets, unread=work.unread)
            for fcurve, before, after in work.curves:
                anim_data.write_keys(fcurve, after, before, selection=False, unread=work.unread)
            for fcurve, periods in work.periods:
                fcurve.keyframe_points.foreach_set("period", periods.astype(np.float32))
            retime_modifiers.write(work.modifiers)
            if work.scene is not None:
                retime_scene.write(context.scene, work.scene)
        anim_data.tag_changed({fcurve.id_data for fcurve in work.fcurves()})
        message = self._summary(work, curves.skipped_text())
        self.report({"INFO"}, message)
        outcome.record(outcome.Outcome(self.bl_idname, message, work.deviation if whole_curves and self.measure else None,
                                       curves.skipped_curves))
        return {"FINISHED"}

    def _summary(self, work: _Work, skipped: str) -> str:
        count = len(work.fcurves())
        message = f"Retimed {work.keys()} keys on {count} F-curve{'s' if count != 1 else ''}"
        if work.scene is not None and work.scene.strip_count():
            count = work.scene.strip_count()
            message += f" and {count} NLA strip{'s' if count != 1 else ''}"
        if work.whole_curves and self.measure:
            message += f", max deviation {work.deviation:.3g}"
            if work.unmeasured:
                message += (f" (not measured on {work.unmeasured} segment{'s' if work.unmeasured != 1 else ''} "
                            "eased by Back, Bounce, Elastic and the like)")
        if work.modified_curves:
            curves = work.modified_curves
            message += (f"; retimed the modifiers of {curves} F-curve{'s' if curves != 1 else ''}"
                        + ("" if work.affine else ", linearly between its keys"))
        if work.legacy_noise:
            message += "; Blender's legacy Noise keeps its speed, not its exact pattern"
        if work.kept_subframe:
            message += f"; {work.kept_subframe} colliding keys kept on sub-frames"
        return message + (f"; {skipped}" if skipped else "")


def _end_to_end(parts: tuple[Keys, ...]) -> Keys:
    """Keys of several curves (each already one or more laid end to end) laid end to end."""
    return Keys(**{field.name: np.concatenate([getattr(keys, field.name) for keys in parts])
                   for field in dataclasses.fields(Keys)})


def _snap(keys: Keys, snap: str, collisions: str, moving: np.ndarray, clock) -> timing.SnapResult:
    """Snap to whole scene frames: a strip's keys in tweak mode are snapped where they show.
    Keeping sub-frames keeps retime_keys' fresh keys as they are (snap_keys would copy them to
    count sub-frame keys, which only collisions="KEEP_SUBFRAME" reports, under SNAP)."""
    if snap == "KEEP":
        return timing.SnapResult(keys, 0, 0)
    if clock is None:
        return timing.snap_keys(keys, snap, collisions, moving)
    scale, offset = clock
    if scale <= 0:
        raise ValueError("snapping needs the tweaked NLA strip to play forwards (it is reversed)")
    to_scene = timing.AffineMap(scale, 0.0, offset)
    snapped = timing.snap_keys(timing.retime_keys(keys, to_scene), snap, collisions, moving)
    back = timing.retime_keys(snapped.keys, to_scene.inverted())
    return timing.SnapResult(back, snapped.moved, snapped.kept_subframe)


class KEYRIG_OT_retime_scale(_RetimeOperator, bpy.types.Operator):
    """Scale the timing about a pivot frame: a factor above 1 slows the motion, below 1 speeds it up"""

    bl_idname = "keyrig.retime_scale"
    bl_label = "Retime: Scale"

    factor: FloatProperty(name="Factor", default=1.0, soft_min=0.1, soft_max=10.0, step=10,
                          description="New duration over old: 1.25 makes the motion 25% longer (slower)")
    pivot: FloatProperty(name="Pivot", default=1.0, description="The frame that stays where it is")

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        # The current frame is the pivot unless the button or the preset gives one.
        if not self.apply_preset():
            return {"CANCELLED"}
        if not self.properties.is_property_set("pivot"):
            self.pivot = context.scene.frame_current
        return self.execute(context)

    def draw_own(self, layout: bpy.types.UILayout) -> None:
        layout.prop(self, "factor")
        layout.prop(self, "pivot")

    def time_map(self, context: bpy.types.Context) -> timing.TimeMap:
        return timing.AffineMap(self.factor, self.pivot)


class KEYRIG_OT_retime_fps(_RetimeOperator, bpy.types.Operator):
    """Convert between frame rates keeping the motion in real time (23.976, 29.97 and 59.94 are the
    exact NTSC rates)"""

    bl_idname = "keyrig.retime_fps"
    bl_label = "Retime: Frame Rate"

    fps_from: FloatProperty(name="From", default=24.0, soft_min=1.0, soft_max=240.0,
                            description="The rate the animation was made at (frames per second)")
    fps_to: FloatProperty(name="To", default=30.0, soft_min=1.0, soft_max=240.0,
                          description="The rate to convert to; Whole Scene also sets the scene's frame rate")
    pivot_from: EnumProperty(name="Pivot", items=FPS_PIVOTS, default="START",
                             description="The frame that stays where it is while the time after it stretches")
    pivot: FloatProperty(name="Pivot Frame", default=1.0, description="The frame that stays where it is")

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        # The scene's rate is the rate converted from unless the button or the preset gives one.
        if not self.apply_preset():
            return {"CANCELLED"}
        if not self.properties.is_property_set("fps_from"):
            self.fps_from = scene_rate(context.scene)
        return self.execute(context)

    def draw_own(self, layout: bpy.types.UILayout) -> None:
        layout.prop(self, "fps_from")
        layout.prop(self, "fps_to")
        layout.prop(self, "pivot_from")
        if self.pivot_from == "FRAME":
            layout.prop(self, "pivot")

    def time_map(self, context: bpy.types.Context) -> timing.TimeMap:
        pivot = context.scene.frame_start if self.pivot_from == "START" else self.pivot
        return timing.FrameRateMap(timing.frame_rate(self.fps_from), timing.frame_rate(self.fps_to), pivot)

    def retime_scene_rate(self) -> tuple[int, float]:
        return timing.blender_fps(timing.frame_rate(self.fps_to))


class KEYRIG_OT_retime_pins(_RetimeOperator, bpy.types.Operator):
    """Retime through pins: each pin moves an old frame to a new one, with a smooth, monotone timing
    curve between them"""

    bl_idname = "keyrig.retime_pins"
    bl_label = "Retime: Pins"

    pins: CollectionProperty(type=KEYRIG_PG_retime_pin, name="Pins",
                             description="Old frame to new frame; olds and news must both increase")
    ease: FloatProperty(name="Ease", default=0.0, min=0.0, max=0.95, subtype="FACTOR",
                        description="Slow in and out of every pin (0: the plain monotone timing curve)")

    def draw_own(self, layout: bpy.types.UILayout) -> None:
        # Each pin stays editable here: changing one re-runs the retime from the redo panel.
        column = layout.column(align=True)
        column.use_property_split = False  # one "Old | New" row per pin, full width
        column.label(text="Pins")
        for pin in self.pins:
            row = column.row(align=True)
            row.prop(pin, "old", text="Old")
            row.prop(pin, "new", text="New")
        layout.prop(self, "ease")
        layout.prop(self, "measure")

    def time_map(self, context: bpy.types.Context) -> timing.TimeMap:
        return timing.PinMap([(pin.old, pin.new) for pin in self.pins], ease=self.ease)


CLASSES = (KEYRIG_PG_retime_pin, KEYRIG_OT_retime_scale, KEYRIG_OT_retime_fps, KEYRIG_OT_retime_pins)
register, unregister = bpy.utils.register_classes_factory(CLASSES)
