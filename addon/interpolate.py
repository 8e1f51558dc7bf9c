"""``keyrig.interpolate``: write an interpolator's curve as native Blender keys.

The operator gathers F-curves (selected keys in an animation editor, or the selected objects'
animation), reads them in bulk, lets ``core.interpolation`` plan every new key, and only when every
curve planned without error writes them all back.  The panel's settings and the operator share one
set of property definitions (``InterpolationProperties``), and so one preset family.
"""

from __future__ import annotations

import bpy
import numpy as np
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from . import anim_data, curve_modes, location_paths, outcome, preset_library, progress, rotation_keys
from .core import interpolation
from .core.interpolation import batch

MODES = (
    ("CATMULL_ROM", "Spline", "Catmull-Rom / cardinal spline: smooth through every key, "
     "each tangent from its neighbours (local, C1)", "IPO_BEZIER"),
    ("NATURAL", "Smooth C2", "Natural cubic spline: the smoothest curve through every key, "
     "continuous curvature (global, C2)", "SMOOTHCURVE"),
    ("BSPLINE", "B-Spline", "Cubic B-spline: smoothest of all (C2) but approximating: every key "
     "keeps its frame and the values between the ends move onto the curve", "CURVE_BEZCURVE"),
    ("LINEAR", "Linear", "Straight lines between keys (Blender's Linear)", "IPO_LINEAR"),
    ("STEPPED", "Stepped", "Hold each key's value until the next (Blender's Constant), "
     "optionally holding the next key's value, or on twos and threes", "IPO_CONSTANT"),
    ("EASE", "Ease", "Ease in, out or both: flat cubic tangents or Blender's Sine easing", "IPO_EASE_IN_OUT"),
    ("TANGENT", "Tangents", "Explicit in and out tangents, or a tangent type: "
     "flat, linear, spline, clamped, plateau", "HANDLE_FREE"),
    ("MONOTONE", "No Overshoot", "Smooth through every key, never overshooting between keys "
     "(monotone cubic)", "HANDLE_AUTOCLAMPED"),
    ("TCB", "TCB", "Kochanek-Bartels spline with tension, continuity and bias", "HANDLE_ALIGNED"),
)

_MODE_TOOLTIPS = {identifier: description for identifier, _, description, _ in MODES}

SCOPES = anim_data.KEY_SCOPES


class InterpolationProperties:
    """The interpolator's options, declared once for the operator and the panel's settings."""

    mode: EnumProperty(name="Mode", items=[(*item, index) for index, item in enumerate(MODES)],
                       default="CATMULL_ROM", description="The curve family written as keys")
    tension: FloatProperty(
        name="Tension", default=0.0, min=-1.0, max=1.0, step=10,
        description="Scales the tangents by 1 - tension: 0 is Catmull-Rom, 1 gives flat tangents, "
        "negative overshoots more (Spline and TCB)",
    )
    catmull_rom_end: EnumProperty(
        name="Ends", default="REPEAT", description="Tangent at the first and last key",
        items=(
            ("REPEAT", "Repeat End Key", "A virtual key repeats the end key's value (half the end chord's slope)"),
            ("REFLECT", "Reflect", "A virtual key mirrors the neighbour through the end key (the end chord's slope)"),
            ("ZERO", "Flat", "Zero slope at the end keys"),
        ),
    )
    path: EnumProperty(
        name="Path", default="CHANNELS",
        description="Location keys: each channel in time, or the 3D path through the keys as one curve",
        items=(
            ("CHANNELS", "Channels", "Each channel its own spline in time (every other channel is always this)"),
            ("UNIFORM", "Uniform Path", "The 3D path through the location keys, knots evenly spaced "
             "(may loop or cusp where keys are unevenly spaced)"),
            ("CENTRIPETAL", "Centripetal Path", "The 3D path through the location keys, knots by the square "
             "root of the distance: never a cusp or a loop within a segment"),
            ("CHORDAL", "Chordal Path", "The 3D path through the location keys, knots by the distance"),
        ),
    )
    path_timing: EnumProperty(
        name="Timing", default="KEEP_FRAMES", description="How a 3D path's keys sit in time",
        items=(
            ("KEEP_FRAMES", "Keep Frames", "Keys stay on their frames; the path turns smoothly at each key (G1) but "
             "the speed may change there, so the handles are Free"),
            ("ROVE", "Rove", "The keys between the first and last move in time, in proportion along the path, "
             "so the speed never jumps at a key (C1), like roving keyframes"),
        ),
    )
    natural_end: EnumProperty(
        name="Ends", default="ZERO_SLOPE", description="The two extra conditions that close the global solve",
        items=(
            ("ZERO_SLOPE", "Flat", "Zero slope at the end keys (the notes' choice)"),
            ("NATURAL", "Natural", "Zero curvature at the end keys"),
            ("NOT_A_KNOT", "Not-a-Knot", "The first two and last two segments are one cubic each"),
            ("PERIODIC", "Periodic", "For cycling curves: C2 across the loop (first and last key must match)"),
        ),
    )
    bspline_knots: EnumProperty(
        name="Knots", default="KEY_FRAMES", description="Where the B-spline's pieces join",
        items=(
            ("KEY_FRAMES", "Key Frames", "At the keys' frames: every key keeps its frame, only values "
             "move (Schoenberg's spline: never overshoots, straight keys stay straight)"),
            ("UNIFORM", "Uniform (Moves Frames)", "The keys as the points of a uniform B-spline: "
             "keys between the ends move in frame as well as value, and 2 keys are added per run"),
        ),
    )
    step: EnumProperty(
        name="Hold", default="CURRENT", description="Which value a stepped segment holds",
        items=(
            ("CURRENT", "Current Key", "Hold each key's value until the next key (Blender's Constant)"),
            ("NEXT", "Next Key", "Jump to the next key's value right after each key (adds a hold key per segment)"),
            ("EVERY", "On Twos / Threes", "Keep the keys and play the curve on every Nth frame "
             "with a Stepped F-Modifier (non-destructive)"),
        ),
    )
    step_every: IntProperty(
        name="Every", default=2, min=1, soft_max=4, max=24,
        description="Frames each sample is held: 2 is on twos, 3 on threes (1 removes the stepping)",
    )
    ease: EnumProperty(
        name="Ease", default="IN_OUT", description="Which end of each segment is slow",
        items=(
            ("IN", "Ease In", "Slow at the start of each segment"),
            ("OUT", "Ease Out", "Slow at the end of each segment"),
            ("IN_OUT", "Ease In and Out", "Slow at both ends of each segment"),
        ),
    )
    ease_shape: EnumProperty(
        name="Shape", default="CUBIC", description="The shape of the ease",
        items=(
            ("CUBIC", "Cubic", "Flat Bézier tangents on the eased side"),
            ("SINE", "Sine", "A portion of a sinusoid (Blender's Sine easing)"),
        ),
    )
    strength: FloatProperty(
        name="Strength", default=2 / 3, min=0.0, max=1.0, subtype="FACTOR",
        description="Cubic ease only: flat handle length, a fraction of half the segment "
        "(0.667 is the classic smoothstep, 1 the strongest without overlap)",
    )
    tangent_type: EnumProperty(
        name="Tangent", default="CUSTOM", description="How the tangents are chosen",
        items=(
            ("CUSTOM", "Custom", "The in and out tangents and weights below"),
            ("FLAT", "Flat", "Zero slope on both sides"),
            ("LINEAR", "Linear", "Each side points at the neighbouring key"),
            ("SPLINE", "Spline", "Catmull-Rom: parallel to the line between the neighbours"),
            ("CLAMPED", "Clamped", "Spline, but flat where a neighbour holds the same value or the key is a peak"),
            ("PLATEAU", "Plateau", "Spline, flat at peaks and at the ends, never overshooting the keys"),
        ),
    )
    tangent_unit: EnumProperty(
        name="Unit", default="SLOPE", description="How custom tangents are given",
        items=(
            ("SLOPE", "Slope", "Value change per frame"),
            ("ANGLE", "Angle", "Degrees from horizontal, in value-per-frame units"),
        ),
    )
    tangent_in: FloatProperty(name="In", default=0.0, soft_min=-10.0, soft_max=10.0,
                              description="Incoming tangent: slope, or angle in degrees")
    tangent_out: FloatProperty(name="Out", default=0.0, soft_min=-10.0, soft_max=10.0,
                               description="Outgoing tangent (used only when the tangents are broken)")
    weight_in: FloatProperty(name="In Weight", default=1 / 3, min=0.01, max=1.0, subtype="FACTOR",
                             description="Incoming handle length, a fraction of the previous segment (0.333: plain Hermite)")
    weight_out: FloatProperty(name="Out Weight", default=1 / 3, min=0.01, max=1.0, subtype="FACTOR",
                              description="Outgoing handle length, a fraction of the next segment (0.333: plain Hermite)")
    broken: BoolProperty(name="Broken", default=False,
                         description="Let the out tangent differ from the in tangent (FREE handles)")
    continuity: FloatProperty(name="Continuity", default=0.0, min=-1.0, max=1.0, step=10,
                              description="Kochanek-Bartels continuity: non-zero breaks the tangent into a corner")
    bias: FloatProperty(name="Bias", default=0.0, min=-1.0, max=1.0, step=10,
                        description="Kochanek-Bartels bias: positive overshoots after the key, negative before")


#: The options each mode reads (the redo panel shows these; the batch CLI takes only these with --mode).
MODE_OPTIONS = {
    "CATMULL_ROM": ("tension", "catmull_rom_end", "path", "path_timing"),
    "NATURAL": ("natural_end",),
    "BSPLINE": ("bspline_knots",),
    "LINEAR": (),
    "STEPPED": ("step", "step_every"),
    "EASE": ("ease", "ease_shape", "strength"),
    "TANGENT": ("tangent_type", "tangent_unit", "tangent_in", "tangent_out", "weight_in", "weight_out", "broken"),
    "MONOTONE": (),
    "TCB": ("tension", "continuity", "bias"),
}
OPTION_NAMES = tuple(InterpolationProperties.__annotations__)
# The options the core's plan() takes: the mode is passed on its own, stepping on twos or threes
# is a Stepped F-Modifier the operator adds, not a key change, and a 3D path is location_paths'.
_CORE_OPTIONS = tuple(name for name in OPTION_NAMES if name not in {"mode", "step_every", "path", "path_timing"})

#: Interpolation presets set the mode and its options, in the Interpolate panel and the operator.
PRESETS = preset_library.Family("interpolation", "Interpolation", settings="keyrig_interpolation", keys=OPTION_NAMES)


def draw_options(layout: bpy.types.UILayout, properties: InterpolationProperties, mode: str) -> None:
    """Lay out the options that matter for ``mode`` (redo panel and sidebar alike), greying out
    those the other options make irrelevant."""
    layout.use_property_split = True
    layout.use_property_decorate = False
    for name in MODE_OPTIONS[mode]:
        row = layout.row()
        row.prop(properties, name)
        if name == "strength":
            row.enabled = properties.ease_shape == "CUBIC"
        elif name == "step_every":
            row.enabled = properties.step == "EVERY"
        elif name == "path_timing":
            row.enabled = properties.path != "CHANNELS"
        elif name in {"tangent_unit", "tangent_in", "weight_in", "broken"}:
            row.enabled = properties.tangent_type == "CUSTOM"
        elif name in {"tangent_out", "weight_out"}:
            row.enabled = properties.tangent_type == "CUSTOM" and properties.broken


#: Modes whose curve approximates the keys, moving their values.
_MOVES_KEY_VALUES = {"BSPLINE"}


def mode_label(mode: str) -> str:
    """A mode's name as the user sees it: "Spline" for CATMULL_ROM, and so on."""
    return next(item[1] for item in MODES if item[0] == mode)


def _unit_quaternions(singles: list) -> float | None:
    """Put the quaternion keys an approximating mode changed back on unit length: each such key's
    four values divided by their norm, its handles moving with it (the slopes stay).  ``singles``
    are the planned ``(fcurve, result, keys_before)``; returns the largest |1 - |q|| corrected, or
    None when no quaternion key changed."""
    groups: dict[tuple[int, str], dict[int, tuple]] = {}
    for fcurve, result, before in singles:
        if result is not None and anim_data.is_channel_of(fcurve, rotation_keys.QUATERNION):
            group = groups.setdefault((fcurve.id_data.as_pointer(), fcurve.data_path), {})
            group[fcurve.array_index] = (result, before)
    correction = None
    for channels in groups.values():
        if sorted(channels) != [0, 1, 2, 3] or len({len(result.keys.co) for result, _ in channels.values()}) != 1:
            continue
        planned = [channels[index][0].keys for index in range(4)]
        values = np.column_stack([keys.co[:, 1] for keys in planned])
        moved = np.zeros(len(values), dtype=bool)
        for keys, (_, before) in zip(planned, (channels[index] for index in range(4))):
            if len(before.co) != len(keys.co):
                moved[:] = True
            else:
                moved |= keys.co[:, 1] != before.co[:, 1]
        norms = np.linalg.norm(values, axis=1)
        fixable = moved & (norms > 0)
        if not fixable.any():
            continue
        for column, keys in enumerate(planned):
            shift = np.where(fixable, values[:, column] / np.where(fixable, norms, 1.0) - values[:, column], 0.0)
            for name in ("co", "handle_left", "handle_right"):
                shifted = np.array(getattr(keys, name), dtype=np.float64)  # never an array the keys before share
                shifted[:, 1] += shift
                setattr(keys, name, shifted)
        correction = max(correction or 0.0, float(np.abs(1.0 - norms[fixable]).max()))
    return correction


def _set_stepped_modifier(fcurve: bpy.types.FCurve, every: int, first_frame: float) -> None:
    """Play ``fcurve`` on ``every``s (twos, threes...) with one Stepped F-Modifier aligned to its
    first key; ``every`` = 1 removes the stepping."""
    for modifier in [modifier for modifier in fcurve.modifiers if modifier.type == "STEPPED"]:
        fcurve.modifiers.remove(modifier)
    if every > 1:
        modifier = fcurve.modifiers.new("STEPPED")
        modifier.frame_step = every
        modifier.frame_offset = first_frame


class KEYRIG_OT_interpolate(InterpolationProperties, preset_library.PresetOperator, bpy.types.Operator):
    """Write the chosen interpolator's curve as native Blender keys"""

    bl_idname = "keyrig.interpolate"
    bl_label = "Interpolate Keys"
    bl_options = {"REGISTER", "UNDO"}
    preset_family = PRESETS

    scope: EnumProperty(name="Scope", items=SCOPES, default="AUTO", description="Which keys to change")
    quaternion_continuity: BoolProperty(
        name="Quaternion Continuity", default=True,
        description="First flip the sign of whole quaternion keys that would turn the long way from the key before "
        "(Quaternion Continuity): every key's rotation stays as it is",
    )
    euler_continuity: BoolProperty(
        name="Euler Continuity", default=True,
        description="First take out whole turns and flipped solutions between Euler keys (Euler Continuity): "
        "every key's rotation stays as it is",
    )
    channels: StringProperty(
        name="Channels", default="",
        description="Selected Objects only: just the F-curves whose data path or channel matches, "
        'e.g. location, location[2] or pose.bones["arm*"].* (* and ? are wildcards; empty: every F-curve)',
    )

    @classmethod
    def description(cls, context: bpy.types.Context, properties) -> str:
        # Each button describes its own curve family, or its preset.
        if properties.preset or not properties.is_property_set("mode"):
            return super().description(context, properties)
        return f"{_MODE_TOOLTIPS[properties.mode]}. Writes native Blender keys"

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        return anim_data.key_tool_poll(cls, context)

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        layout.use_property_split = True
        layout.prop(self, "mode")
        layout.prop(self, "scope")
        if self.scope == "OBJECTS":
            layout.prop(self, "channels")
        draw_options(layout, self, self.mode)
        column = layout.column(heading="Rotations First", align=True)
        column.prop(self, "quaternion_continuity")
        column.prop(self, "euler_continuity")

    def _options(self) -> interpolation.Options:
        """The core's options from this operator's properties (raises ValueError on bad values)."""
        values = {name: getattr(self, name) for name in _CORE_OPTIONS}
        if values["step"] == "EVERY":
            # Stepping on twos never reaches the core (see execute); any other mode ignores it.
            values["step"] = "CURRENT"
        return interpolation.Options(**values)

    def execute(self, context: bpy.types.Context) -> set[str]:
        if not self.apply_preset():
            return {"CANCELLED"}
        if self.channels and self.scope != "OBJECTS":
            self.report({"ERROR"}, "Channels works with the Selected Objects scope only; nothing was changed")
            return {"CANCELLED"}
        curves, whole_curves, problem = anim_data.gather(context, self.scope, channels=self.channels)
        if curves is None:
            self.report({"ERROR"}, f"Nothing to interpolate: {problem}")
            return {"CANCELLED"}
        # Rotation keys take the short way first (written now, put back if the interpolation is
        # refused); location groups may take their 3D path (planned now, written once the rest is).
        edits, notes, paths = [], [], None
        try:
            for prop, wanted in ((rotation_keys.QUATERNION, self.quaternion_continuity),
                                 (rotation_keys.EULER, self.euler_continuity)):
                if wanted:
                    edits += rotation_keys.fix(curves, whole_curves, prop)[0]
            if self.mode == "CATMULL_ROM" and self.path != "CHANNELS":
                paths = location_paths.plan(curves, whole_curves, self.path, self.path_timing, self.catmull_rom_end,
                                            self.tension)
        except ValueError as error:
            self.report({"ERROR"}, f"{error}; nothing was changed")
            return {"CANCELLED"}
        if paths is not None:
            notes.append(paths.summary(self.path, self.path_timing))
            along = {fcurve.as_pointer() for fcurve in paths.fcurves}
            curves.fcurves = [fcurve for fcurve in curves.fcurves if fcurve.as_pointer() not in along]
        rotations = rotation_keys.summary(edits)
        if rotations:
            notes.append(f"{rotations} first")
        anim_data.write_edits(edits)
        result = self._interpolate(context, curves, whole_curves, [note for note in notes if note],
                                   paths_alone=bool(paths and paths.groups))
        if result == {"CANCELLED"}:
            anim_data.write_edits(edits, undo=True)
        elif paths is not None:
            location_paths.write(paths)
            curve_modes.remember(paths.fcurves, "PATH", None)
        return result

    def _interpolate(self, context: bpy.types.Context, curves: anim_data.CurveSet, whole_curves: bool,
                     notes: list[str], paths_alone: bool) -> set[str]:
        """Plan every curve, then write them all.  ``notes`` say what was done first (rotation keys,
        3D paths) for the report; with ``paths_alone``, 3D paths were written, and no other curve
        to interpolate is no refusal."""
        # On twos/threes keeps the keys: only the Stepped F-Modifier changes.
        stepping = self.mode == "STEPPED" and self.step == "EVERY"
        try:
            options = None if stepping else self._options()
        except ValueError as error:
            self.report({"ERROR"}, f"{error}; nothing was changed")
            return {"CANCELLED"}
        # Plan every curve before writing any: one bad curve cancels the whole operation.
        eligible = []
        moves_values = self.mode in _MOVES_KEY_VALUES
        # Component by component, an approximating curve takes quaternion keys off unit length: it
        # takes whole quaternion groups only, and their keys are normalised after planning.
        quaternion_groups = anim_data.channel_groups(curves.fcurves, rotation_keys.QUATERNION) if moves_values else []
        whole_quaternions = {fcurve.as_pointer() for group in quaternion_groups if not group.missing()
                             for fcurve in group.fcurves}
        for fcurve in curves.fcurves:
            if any(modifier.type != "STEPPED" for modifier in fcurve.modifiers):
                curves.skip("with modifiers (their keys are not what plays back)", fcurve)
                continue
            if (moves_values and anim_data.is_channel_of(fcurve, rotation_keys.QUATERNION)
                    and fcurve.as_pointer() not in whole_quaternions):
                curves.skip("with quaternion keys outside a whole rotation_quaternion group "
                            "(B-spline would take them off unit length)", fcurve)
                continue
            eligible.append(fcurve)
        co, offsets = anim_data.read_co(eligible)
        lengths = np.diff(offsets)
        if whole_curves:
            selected = lengths
        else:
            curve_of_key = np.repeat(np.arange(len(eligible)), lengths)
            select = anim_data.read_selection(eligible, offsets)
            selected = np.bincount(curve_of_key[select], minlength=len(eligible))
        # Whole curves count each one; with selected keys, only the curves with a key selected.
        chosen = np.ones(len(eligible), dtype=bool) if whole_curves else selected > 0
        planned = []
        for index, (count, wanted) in enumerate(zip(lengths.tolist(), chosen.tolist())):
            if wanted and count < 2:
                curves.skip("with fewer than 2 keys", eligible[index])
            elif wanted:
                planned.append(index)
        summary = curves.skipped_text()
        if not planned and paths_alone:
            label = mode_label(self.mode)
            message = f"{label}: " + "; ".join(notes + ([summary] if summary else []))
            self.report({"INFO"}, message)
            outcome.record(outcome.Outcome(self.bl_idname, message, skipped=curves.skipped_curves))
            return {"FINISHED"}
        if not planned:
            self.report({"ERROR"}, "No keys to interpolate" + (f" ({summary})" if summary else ""))
            return {"CANCELLED"}
        # A cubic mode's curve whose every key is selected plans from its keys' frames and values.
        batchable = not stepping and self.mode in batch.WHOLE_MODES
        whole = (selected == lengths) & (lengths >= 2) & batchable
        # Planning and writing a whole shot takes seconds: say so (the cursor counts the steps).
        label = f"KeyRig: interpolating {len(co):,} keys on {len(planned):,} F-curves"
        with progress.shown(context, label, len(co), steps=2) as update:
            try:
                batched, whole_plan, singles = self._plan(eligible, planned, whole, co, offsets, options,
                                                          whole_curves, stepping)
            except ValueError as error:
                self.report({"ERROR"}, f"{error}; nothing was changed")
                return {"CANCELLED"}
            if not stepping and not batched and not any(result.changed_keys or result.added_keys
                                                        for _, result, _ in singles):
                self.report({"WARNING"}, "Nothing to interpolate: a segment changes only when both its keys are "
                            "selected, and no selected key has a selected neighbour")
                return {"CANCELLED"}
            if moves_values:
                correction = _unit_quaternions(singles)
                if correction is not None:
                    notes = [*notes, f"quaternion keys normalised (largest correction {correction:.3g})"]
            update(1)
            if batched:
                anim_data.write_whole(batched, whole_plan)
            # Stepping holds its Stepped F-Modifier; any other STEPPED removes it.
            every = (self.step_every if stepping else 1) if self.mode == "STEPPED" else None
            for fcurve, result, before in singles:
                if result is not None:
                    anim_data.write_keys(fcurve, result.keys, before, selection=not whole_curves)
                if every is not None:
                    _set_stepped_modifier(fcurve, every, float(before.co[before.select][0, 0]))
            # Curves planned whole remember their mode, for tools that move a key to plan again.
            curve_modes.remember(list(batched) + [fcurve for fcurve, result, before in singles if result is not None
                                                  and (whole_curves or bool(before.select.all()))], self.mode, options)
        anim_data.tag_changed(curves.actions)
        results = [result for _, result, _ in singles if result is not None]
        changed = len(whole_plan.co) if batched else 0
        changed += sum(result.changed_keys for result in results)
        added = sum(result.added_keys for result in results)
        message = self._summary(len(batched) + len(singles), changed, added, summary, per_channel=paths_alone)
        message += "".join(f"; {note}" for note in notes)
        self.report({"INFO"}, message)
        outcome.record(outcome.Outcome(self.bl_idname, message, skipped=curves.skipped_curves))
        return {"FINISHED"}

    def _plan(self, eligible: list, planned: list[int], whole: np.ndarray, co: np.ndarray, offsets: np.ndarray,
              options: interpolation.Options | None, whole_curves: bool, stepping: bool) -> tuple:
        """``(batched, whole_plan, singles)`` for the ``planned`` curves of ``eligible``: those
        ``whole`` marks (all of them planned) planned together from their keys' frames and values (plan_whole), their
        plan, and ``(fcurve, result, keys)`` for each other curve, planned from all its keys
        (plan_many; result None when ``stepping``).  A ValueError names the F-curve: the first bad
        one in ``eligible`` order, as plan() one by one would meet it."""
        batched = np.flatnonzero(whole).tolist()
        whole_plan = None
        if batched:
            lengths = np.diff(offsets)
            rows = np.repeat(whole, lengths)
            try:
                whole_plan = batch.plan_whole(
                    self.mode, co[rows], np.concatenate([[0], np.cumsum(lengths[whole])]), options)
            except ValueError:
                # Refused: every curve goes one by one, so the first bad one is found and named.
                batched = []
        singles = [eligible[index] for index in planned if not whole[index] or not batched]
        targets = []
        for fcurve in singles:
            keys = anim_data.read_keys(fcurve)
            if whole_curves:
                keys.select[:] = True
            targets.append((fcurve, keys))
        results = [None] * len(targets) if stepping else self._plan_singles(targets, options)
        singles = [(fcurve, result, keys) for (fcurve, keys), result in zip(targets, results)]
        return [eligible[index] for index in batched], whole_plan, singles

    def _plan_singles(self, targets: list, options: interpolation.Options) -> list[interpolation.Result]:
        """Every curve's new keys, solved in batches (plan_many); a ValueError names the F-curve."""
        try:
            return interpolation.plan_many(self.mode, [keys for _, keys in targets], options)
        except ValueError:
            # plan_many raises what plan() raises for the first bad curve: find that curve by name.
            for fcurve, keys in targets:
                try:
                    interpolation.plan(self.mode, keys, options)
                except ValueError as error:
                    raise ValueError(f"{anim_data.curve_label(fcurve)}: {error}") from None
            raise

    def _summary(self, count: int, changed: int, added: int, skipped: str, per_channel: bool = False) -> str:
        """E.g. "Spline: 12 keys on 3 F-curves; skipped 1 locked F-curve" ("3 other F-curves, per
        channel" when location groups took their 3D path)."""
        label = mode_label(self.mode)
        curves = f"{'other ' if per_channel else ''}F-curve{'s' if count != 1 else ''}" + (
            ", per channel" if per_channel else "")
        if self.mode == "STEPPED" and self.step == "EVERY":
            message = f"{label}: on {self.step_every}s on {count} {curves}"
        else:
            message = f"{label}: {changed} keys on {count} {curves}"
            if added:
                message += f", {added} keys added"
        return message + (f"; {skipped}" if skipped else "")


def _draw_menu(self, context: bpy.types.Context) -> None:
    self.layout.separator()
    self.layout.operator_menu_enum(KEYRIG_OT_interpolate.bl_idname, "mode", text="KeyRig Interpolation")


MENUS = ("GRAPH_MT_key", "DOPESHEET_MT_key", "GRAPH_MT_context_menu", "DOPESHEET_MT_context_menu")
CLASSES = (KEYRIG_OT_interpolate,)


def register() -> None:
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    for menu in MENUS:
        getattr(bpy.types, menu).append(_draw_menu)


def unregister() -> None:
    for menu in reversed(MENUS):
        getattr(bpy.types, menu).remove(_draw_menu)
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
