"""An F-curve's modifiers retimed with its keys: every setting Blender measures in frames, planned
as (owner, property, value) writes and checked against RNA's limits before anything is written.
The maths is core.modifier_time's; which setting is a frame, a length or a phase is here.
"""

from __future__ import annotations

import bpy
import numpy as np

from .core import modifier_time, timing
from .core.interpolation import Keys

#: (owner, property name, new value): one planned write; an owner that is a collection (an
#: Envelope's control points) takes one value per item.
Write = tuple[bpy.types.bpy_struct | bpy.types.bpy_prop_collection, str, object]

#: Per modifier type: settings that are frames (through f) and lengths in frames (scaled by the
#: curve's stretch); the restricted range and its blends are every modifier's.
_FRAMES = {"LIMITS": ("min_x", "max_x"), "STEPPED": ("frame_offset",)}
_LENGTHS = {"STEPPED": ("frame_step",), "NOISE": ("scale",)}


def plan(fcurve: bpy.types.FCurve, keys: Keys, time_map: timing.TimeMap) -> list[Write]:
    """The writes that retime ``fcurve``'s modifiers as its keys (``keys``, before the retime) are
    retimed by ``time_map``; ValueError naming the modifier and setting if Blender cannot hold one."""
    if not len(fcurve.modifiers) or not len(keys.co):
        return []
    slope, offset = modifier_time.affine_fit(time_map, keys.co[:, 0])

    def frame(value: float) -> float:
        return float(time_map(float(value)))

    writes: list[Write] = []
    for modifier in fcurve.modifiers:
        label = f'{fcurve.data_path}[{fcurve.array_index}]\'s {modifier.type.title()} modifier'
        settings: list[tuple[str, object]] = []
        if modifier.use_restricted_range:
            start, end = frame(modifier.frame_start), frame(modifier.frame_end)
            ends = [("frame_end", end), ("frame_start", start)]
            settings += ends if start > modifier.frame_end else ends[::-1]
            settings += [("blend_in", frame(modifier.frame_start + modifier.blend_in) - start),
                         ("blend_out", end - frame(modifier.frame_end - modifier.blend_out))]
        elif modifier.type == "STEPPED":
            settings += [(name, frame(getattr(modifier, name))) for name in ("frame_start", "frame_end")]
        settings += [(name, frame(getattr(modifier, name))) for name in _FRAMES.get(modifier.type, ())]
        settings += [(name, slope * getattr(modifier, name)) for name in _LENGTHS.get(modifier.type, ())]
        if modifier.type == "NOISE":
            settings.append(("offset", slope * modifier.offset + offset))
            if legacy_noise(modifier):
                # The legacy noise divides its phase by the scale too: keep that ratio.
                settings.append(("phase", slope * modifier.phase))
        elif modifier.type == "FNGENERATOR":
            settings += [("phase_multiplier", modifier.phase_multiplier / slope),
                         ("phase_offset", modifier.phase_offset - modifier.phase_multiplier * offset / slope)]
        elif modifier.type == "GENERATOR":
            moved = (modifier_time.factors_in_new_time if modifier.mode == "POLYNOMIAL_FACTORISED"
                     else modifier_time.polynomial_in_new_time)(list(modifier.coefficients), slope, offset)
            settings.append(("coefficients", [float(value) for value in moved]))
        writes += [_checked(modifier, name, value, label) for name, value in settings]
        if modifier.type == "ENVELOPE" and len(modifier.control_points):
            points = modifier.control_points
            _, _, frames = _checked(points[0], "frame", [frame(point.frame) for point in points], label)
            writes.append((points, "frame", frames))
    return writes


def legacy_noise(modifier: bpy.types.FModifier) -> bool:
    """True for a Noise modifier that uses Blender's legacy noise (the only one before 4.5):
    noise((t − offset)/scale, phase/scale, 0.1/scale), whose last term no setting can keep, so a
    retime keeps its speed but not its exact pattern."""
    return modifier.type == "NOISE" and getattr(modifier, "use_legacy_noise", True)


def _checked(owner: bpy.types.bpy_struct, name: str, value: object, label: str) -> Write:
    definition = owner.bl_rna.properties[name]
    values = np.atleast_1d(np.asarray(value, dtype=float))
    if not (np.all(np.isfinite(values)) and np.all(values >= definition.hard_min)
            and np.all(values <= definition.hard_max)):
        shown = ", ".join(f"{number:.6g}" for number in values)
        raise ValueError(f"{label}: its {definition.name.lower()} would be {shown}, outside what Blender "
                         f"allows ({definition.hard_min:.6g} to {definition.hard_max:.6g})")
    return owner, name, value


def write(writes: list[Write]) -> None:
    """Carry out planned writes, in order.  A collection's items are written with foreach_set:
    setting an Envelope control point's property one by one runs Blender's update for the
    modifier on the point (rna_FModifier_update reads it as an FModifier, past its end), which
    crashes Blender now and then, depending on what lies beyond it in memory."""
    for owner, name, value in writes:
        if isinstance(owner, bpy.types.bpy_prop_collection):
            owner.foreach_set(name, np.asarray(value, dtype=np.float32))
        else:
            setattr(owner, name, value)
