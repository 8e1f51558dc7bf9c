"""What a case's outcome must satisfy, checked inside the case's process (it needs bpy).

``plan`` reads, before the operator runs, which F-curves it may change and how (a retime maps
the keys of the objects in scope through its time map, in scene time; an interpolator keeps key
frames; locked, linked, muted, driver and discrete curves stay as they are); ``state`` reads the
live values those checks compare (key frames in scene time, markers, ranges, NLA strips, mesh
positions, original and evaluated); ``findings`` lists every broken promise in one line each:

- no traceback, from the operator or printed on stderr;
- a refusal carries a message and leaves the snapshot byte for byte unchanged, and an operator's
  plain request on a scene with only benign features (``cases.must_finish``) is not refused;
- a finished run writes no new NaN or infinity, loses no key and no vertex (but a cage it removes);
- the result is right where that is cheap to know (retime maps, kept frames, FFD identities).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import bpy
import numpy as np

import snapshot
from cases import Case, must_finish

RETIMES = {"retime_scale", "retime_fps", "retime_pins"}
FFD_OPERATORS = {"ffd_add", "ffd_reset", "ffd_set_resolution", "ffd_apply", "ffd_bake_shape_key", "ffd_remove"}
WIRE_OPERATORS = {"wire_add", "wire_reset", "wire_apply", "wire_bake_shape_key", "wire_remove"}
# The deformers' operators, checked alike: each by its verb (add, reset, apply, remove).
DEFORMERS = FFD_OPERATORS | WIRE_OPERATORS
# The bool/int/enum channels scenes.py keys (what a key tool must not tween).
DISCRETE_PATHS = {"hide_render", '["count"]', "rotation_mode"}
NTSC = {23.976: 24000 / 1001, 29.97: 30000 / 1001, 59.94: 60000 / 1001}
MAX_FRAME = 1048574


@dataclass
class Plan:
    """What the case's operator may do, read before it runs."""

    operator: str
    options: dict
    mapped: dict[str, str] = field(default_factory=dict)  # F-curve label -> object whose time it is in
    kept: set[str] = field(default_factory=set)  # interpolated: frames (and values) stay
    frozen: set[str] = field(default_factory=set)  # must not change at all
    strips: list[tuple[str, int, int]] = field(default_factory=list)  # (object, track, strip) retimed
    cages: set[str] = field(default_factory=set)  # cage or rest meshes a deformer operator may remove


def _effective(case: Case) -> tuple[str, dict]:
    options = dict(case.options)
    if case.operator == "preset_use":
        return options.pop("operator"), options
    return case.operator, options


def _labels() -> dict[str, tuple[bpy.types.Action, str, bpy.types.FCurve]]:
    return {f"action[{action.name}].{label}": (action, label, fcurve)
            for action in bpy.data.actions for label, fcurve in snapshot.action_fcurves(action)}


def _plays(obj: bpy.types.Object, action: bpy.types.Action, label: str) -> bool:
    animation = obj.animation_data
    if animation is None or animation.action != action:
        return False
    if not snapshot.LAYERED_ACTIONS:
        return True
    slot = animation.action_slot
    return slot is not None and f"/{slot.identifier}/" in label


def _in_scope(scope: str, exclude: str) -> set[str]:
    if scope in {"AUTO", "OBJECTS"}:
        return {obj.name for obj in bpy.context.selected_objects}
    if scope == "SCENE":
        excluded = {name.strip() for name in exclude.split(",") if name.strip()}
        return {obj.name for obj in bpy.context.scene.objects if obj.name not in excluded}
    return set()  # SELECTED_KEYS: there is no animation editor here


def plan(case: Case) -> Plan:
    operator, options = _effective(case)
    result = Plan(operator, options)
    for obj in bpy.data.objects:
        if obj.animation_data is not None:
            drivers = range(len(obj.animation_data.drivers))
            result.frozen.update(f"object[{obj.name}].driver{index}" for index in drivers)
    preset_given = case.operator == "preset_use"
    if operator in RETIMES | {"interpolate"} and not preset_given:
        scope = options.get("scope", "AUTO")
        scoped = _in_scope(scope, options.get("exclude", ""))
        for label, (action, _, fcurve) in _labels().items():
            players = [obj for obj in bpy.data.objects if _plays(obj, action, label)]
            inside = [obj for obj in players if obj.name in scoped]
            untouchable = (action.library is not None or not action.is_editable or fcurve.lock
                           or (fcurve.group is not None and fcurve.group.lock))
            if operator == "interpolate":
                untouchable = (untouchable or fcurve.mute or fcurve.data_path in DISCRETE_PATHS
                               or any(modifier.type != "STEPPED" for modifier in fcurve.modifiers))
            if untouchable or (players and not inside):
                result.frozen.add(label)
            elif inside and len(inside) == len(players):
                if operator == "interpolate":
                    result.kept.add(label)
                else:
                    result.mapped[label] = inside[0].name
        if scope == "SCENE" and operator in RETIMES:
            for obj in bpy.context.scene.objects:
                if obj.name in scoped and obj.animation_data is not None:
                    for track_index, track in enumerate(obj.animation_data.nla_tracks):
                        result.strips += [(obj.name, track_index, index) for index in range(len(track.strips))]
    if operator in DEFORMERS:
        for obj in bpy.data.objects:
            for modifier in obj.modifiers:
                if modifier.type == "NODES":
                    inputs = snapshot.modifier_inputs(modifier).values()
                    result.cages.update(f"mesh[{value.data.name}].sizes" for value in inputs
                                        if isinstance(value, bpy.types.Object) and value.data)
    return result


def _scene_frames(obj_name: str, frames: np.ndarray) -> np.ndarray:
    """Action frames of ``obj_name``'s action as scene frames (through the tweaked strip)."""
    animation = bpy.data.objects[obj_name].animation_data
    if animation is None or not animation.use_tweak_mode:
        return frames
    return np.array([animation.nla_tweak_strip_time_to_scene(float(frame)) for frame in frames])


def _positions(mesh: bpy.types.Mesh) -> np.ndarray:
    points = np.empty(3 * len(mesh.vertices), dtype=np.float32)
    mesh.vertices.foreach_get("co", points)
    return points.reshape(-1, 3).astype(np.float64)


def state(work: Plan) -> dict:
    """The live values the checks compare, read now."""
    labels = _labels()
    keys = {}
    for label, owner in work.mapped.items():
        if label in labels and owner in bpy.data.objects:
            points = labels[label][2].keyframe_points
            co = np.empty(2 * len(points), dtype=np.float32)
            points.foreach_get("co", co)
            keys[label] = _scene_frames(owner, co[0::2].astype(np.float64))
    for label in work.kept:
        if label in labels:
            points = labels[label][2].keyframe_points
            co = np.empty(2 * len(points), dtype=np.float32)
            points.foreach_get("co", co)
            keys[label] = co.reshape(-1, 2).astype(np.float64)
    scene = bpy.context.scene
    strips = {}
    for obj_name, track, index in work.strips:
        animation = bpy.data.objects[obj_name].animation_data
        tracks = animation.nla_tracks if animation is not None else ()
        if track < len(tracks) and index < len(tracks[track].strips):
            strip = tracks[track].strips[index]
            strips[f"{obj_name}/{track}/{strip.name}"] = (strip.frame_start, strip.frame_end)
    meshes = {}
    if work.operator in DEFORMERS:
        depsgraph = bpy.context.evaluated_depsgraph_get()
        for obj in bpy.data.objects:
            if obj.type == "MESH" and obj.mode == "OBJECT":
                evaluated = obj.evaluated_get(depsgraph).to_mesh()
                meshes[obj.name] = {"original": _positions(obj.data), "evaluated": _positions(evaluated),
                                    "ffds": sum(modifier.type == "NODES" for modifier in obj.modifiers),
                                    "others": sum(modifier.type != "NODES" for modifier in obj.modifiers),
                                    "shape_keys": obj.data.shape_keys is not None, "mesh": obj.data.name,
                                    "flat": 0.0 in tuple(obj.matrix_world.to_scale())}
                obj.evaluated_get(depsgraph).to_mesh_clear()
    return {"keys": keys, "markers": [marker.frame for marker in scene.timeline_markers],
            "range": (scene.frame_start, scene.frame_end),
            "preview": (scene.frame_preview_start, scene.frame_preview_end) if scene.use_preview_range else None,
            "rate": scene.render.fps / scene.render.fps_base, "strips": strips, "meshes": meshes}


def _f32(value: float) -> float:
    return float(np.float32(value))


def _rate(fps: float) -> float:
    for nominal, exact in NTSC.items():
        if abs(_f32(fps) - nominal) < 1e-3:
            return exact
    return _f32(fps)


def _close(actual, expected, frames: bool = True) -> bool:
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    if actual.shape != expected.shape:
        return False
    # Float32 storage: a few units in the last place of the frame, and never less than 1e-4 frame.
    tolerance = 4 * np.abs(expected) * np.finfo(np.float32).eps + 1e-4 if frames else 1e-4
    return bool(np.all((actual == expected) | (np.abs(actual - expected) <= tolerance)
                       | (np.isnan(actual) & np.isnan(expected))))


def _near_each(actual: np.ndarray, expected: np.ndarray) -> np.ndarray:
    """Per element, as _close judges a whole array (same shapes)."""
    return np.abs(actual - expected) <= 4 * np.abs(expected) * np.finfo(np.float32).eps + 1e-4


def _rounded(actual: np.ndarray, expected: np.ndarray) -> np.ndarray:
    """Per element: a whole frame no more than half a frame from ``expected``."""
    if actual.shape != expected.shape:
        return np.zeros(expected.shape, dtype=bool)
    return (actual == np.round(actual)) & (np.abs(actual - expected) <= 0.5 + 1e-4)


def _first_diff(actual, expected) -> str:
    actual, expected = np.atleast_1d(np.asarray(actual, float)), np.atleast_1d(np.asarray(expected, float))
    if actual.shape != expected.shape:
        return f"shape {actual.shape} != {expected.shape}"
    index = int(np.argmax(np.abs(actual - expected) > 1e-4))
    return f"index {index}: {actual.flat[index]:.7g}, expected {expected.flat[index]:.7g}"


def _rotation_kept(label: str, values: np.ndarray, before: np.ndarray) -> np.ndarray:
    """``values`` with what the interpolators' rotation fixes may do undone where they did it: an
    Euler channel unwound by whole turns (a triple flipped needs all three channels keyed, which
    no fault scene does), a quaternion channel's keys negated.  Each key's rotation is the same."""
    if "rotation_euler[" in label:
        turns = np.round((values - before) / (2 * np.pi))
        return values - turns * 2 * np.pi
    if "rotation_quaternion[" in label:
        return np.where(np.isclose(values, -before, atol=1e-6), before, values)
    return values


def _retime_findings(work: Plan, before: dict, after: dict) -> list[str]:
    options, operator = work.options, work.operator
    found = []
    snap = options.get("subframes", "KEEP")
    invalid = ""
    if operator == "retime_scale":
        factor, pivot = _f32(options.get("factor", 1.0)), _f32(options.get("pivot", 1.0))
        if not (math.isfinite(factor) and factor > 0 and math.isfinite(pivot)):
            invalid = f"factor {factor:g}, pivot {pivot:g}"

        def expected_map(frames):
            return pivot + factor * (np.asarray(frames, float) - pivot)
    elif operator == "retime_fps":
        fps_from, fps_to = options.get("fps_from", 24.0), options.get("fps_to", 30.0)
        ratio = _rate(fps_to) / _rate(fps_from) if _f32(fps_from) > 0 else math.nan
        if not (math.isfinite(ratio) and ratio > 0 and _f32(fps_to) > 0):
            invalid = f"fps {fps_from:g} to {fps_to:g}"
        # Where the conversion pivots is the operator's choice; one pivot for everything is not.
        offsets = [after["keys"][label] - ratio * frames for label, frames in before["keys"].items()
                   if label in after["keys"] and len(frames) == len(after["keys"][label]) and len(frames)]
        finite = np.concatenate(offsets)[np.isfinite(np.concatenate(offsets))] if offsets else np.array([])
        offset = float(np.median(finite)) if len(finite) else 0.0

        def expected_map(frames):
            return ratio * np.asarray(frames, float) + offset
    else:
        pins = sorted((_f32(pin["old"]), _f32(pin["new"])) for pin in options.get("pins", []))
        olds, news = [old for old, _ in pins], [new for _, new in pins]
        if not pins or not all(math.isfinite(value) for value in olds + news) or any(
                b <= a for a, b in zip(olds, olds[1:])) or any(b <= a for a, b in zip(news, news[1:])):
            invalid = f"pins {[(pin['old'], pin['new']) for pin in options.get('pins', [])]}"
        elif [(pin["old"], pin["new"]) for pin in options["pins"]] != [(pin["old"], pin["new"]) for pin in sorted(
                options["pins"], key=lambda pin: pin["old"])]:
            invalid = "pins out of order"
        expected_map = None
    if invalid:
        return [f"finished with invalid input ({invalid}) instead of refusing"]
    for label, frames in before["keys"].items():
        now = after["keys"].get(label)
        if now is None:
            found.append(f"{label}: the F-curve disappeared")
        elif expected_map is not None:
            wanted = np.sort(expected_map(frames))
            got = np.sort(now)
            if snap == "KEEP" or got.shape != wanted.shape:
                ok = _close(got, wanted)
            else:
                # Snapped: a whole frame within half a frame of f(t); or, keeping collisions, f(t).
                kept = _near_each(got, wanted) if snap == "SNAP_KEEP_COLLIDING" else np.zeros(len(got), bool)
                ok = bool(np.all(_rounded(got, wanted) | kept))
            if not ok:
                found.append(f"{label}: keys not retimed to f(t) ({_first_diff(got, wanted)})")
        else:
            ordered, moved = np.argsort(frames, kind="stable"), np.argsort(now, kind="stable")
            if len(now) != len(frames) or not np.array_equal(ordered, moved):
                found.append(f"{label}: the pin map changed the order of the keys")
            for old, new in pins:
                hits = np.flatnonzero(np.abs(frames - old) < 1e-6)
                if len(hits) and not _close(now[hits], np.full(len(hits), new)):
                    found.append(f"{label}: a key on pin {old:g} went to {now[hits][0]:g}, not {new:g}")
    if expected_map is None or work.options.get("scope") != "SCENE":
        return found
    for name, old, new in (("markers", before["markers"], after["markers"]),
                           ("frame range", before["range"], after["range"]),
                           ("preview range", before["preview"], after["preview"])):
        if old is None:
            continue
        wanted = expected_map(np.array(old, float))
        if not np.all(_rounded(np.array(new, float), wanted)):
            found.append(f"{name}: {list(new)} after, f gives {wanted.tolist()}")
    for strip, (start, end) in before["strips"].items():
        now = after["strips"].get(strip)
        wanted = expected_map(np.array([start, end]))
        if now is None or not _close(np.array(now), wanted):
            found.append(f"NLA strip {strip}: {now} after, f gives {tuple(wanted.tolist())}")
    if operator == "retime_fps" and abs(after["rate"] - _rate(work.options.get("fps_to", 30.0))) > 1e-6 * after["rate"]:
        found.append(f"scene rate {after['rate']:.6g}, not {_rate(work.options.get('fps_to', 30.0)):.6g}")
    return found


def _interpolate_findings(work: Plan, before: dict, after: dict) -> list[str]:
    found = []
    mode, step = work.options.get("mode"), work.options.get("step")
    for label, keys in before["keys"].items():
        now = after["keys"].get(label)
        if now is not None and len(now) == len(keys):
            now = np.column_stack([now[:, 0], _rotation_kept(label, now[:, 1], keys[:, 1]), now[:, 2:]])
        if now is None:
            found.append(f"{label}: the F-curve disappeared")
        elif mode == "BSPLINE":
            # The B-spline moves inner keys onto its curve, in value (in frame too when uniform);
            # the ends stay.
            if len(keys) and not _close(now[[0, -1]], keys[[0, -1]], frames=False):
                found.append(f"{label}: the B-spline moved an end key ({_first_diff(now[[0, -1]], keys[[0, -1]])})")
            elif work.options.get("bspline_knots", "KEY_FRAMES") == "KEY_FRAMES" and not (
                    len(now) == len(keys) and _close(now[:, 0], keys[:, 0])):
                found.append(f"{label}: the B-spline with knots at the keys moved a key's frame")
        elif mode == "STEPPED" and step == "NEXT":
            missing = [frame for frame in keys[:, 0] if not np.any(np.abs(now[:, 0] - frame) <= 1e-4)]
            if missing:
                found.append(f"{label}: key frames {missing[:3]} gone")
        elif not _close(now[:, 0], keys[:, 0]) or not _close(now[:, 1], keys[:, 1], frames=False):
            found.append(f"{label}: keys moved ({_first_diff(now, keys)}); an interpolator keeps frames and values")
    return found


def _deformer_findings(work: Plan, before: dict, after: dict) -> list[str]:
    found = []
    kind, verb = work.operator.split("_", 1)
    for name, old in before["meshes"].items():
        new = after["meshes"].get(name)
        if new is None or new["mesh"] in {cage.removeprefix("mesh[").removesuffix("].sizes") for cage in work.cages}:
            continue
        size = max(float(np.ptp(old["original"], axis=0).max()) if len(old["original"]) else 1.0, 1e-9)
        tolerance = 1e-5 * size

        def near(a, b):
            return a.shape == b.shape and bool(np.all(
                (a == b) | (np.abs(a - b) <= tolerance) | (np.isnan(a) & np.isnan(b))))
        # Another modifier or shape keys change what is shown; at a zero scale Blender cannot map
        # the cage into the object's space (the panel says so), so no FFD shows a mesh at rest.
        plain = not new["others"] and not new["shape_keys"] and not new["flat"]
        # A new wire of another scale than 1 scales points about it from the start.
        grows = work.options.get("scale", 1.0) != 1.0
        if verb == "add" and not grows and new["ffds"] > old["ffds"] and not near(new["evaluated"], old["evaluated"]):
            found.append(f"'{name}': a new {kind} moved the mesh ({_first_diff(new['evaluated'], old['evaluated'])})")
        # Resetting one wire of several leaves the others deforming.
        if verb == "reset" and not work.options.get("wire") and new["ffds"] and plain and not near(new["evaluated"], new["original"]):
            found.append(f"'{name}': after Reset the mesh is not at rest")
        if verb in {"apply", "remove"} and old["ffds"] == 1 and not new["ffds"] and plain:
            wanted = old["evaluated"] if verb == "apply" else old["original"]
            if not near(new["original"], wanted):
                found.append(f"'{name}': {work.operator} left the mesh at {_first_diff(new['original'], wanted)}")
        if not np.isfinite(old["evaluated"]).all() or np.isfinite(new["evaluated"]).all():
            continue
        found.append(f"'{name}': evaluates to non-finite positions")
    return found


def findings(case: Case, work: Plan, outcome: dict, before: dict, after: dict, state_before: dict,
             state_after: dict) -> list[str]:
    found = []
    if outcome["kind"] == "traceback":
        found.append("traceback: " + outcome["raised"].strip().splitlines()[-1])
    if "Traceback" in outcome["stderr"]:
        found.append("traceback on stderr: " + outcome["stderr"].strip().splitlines()[-1])
    result = set(outcome["result"] or ())
    if not result <= {"FINISHED", "CANCELLED"} or len(result) != 1:
        found.append(f"result {sorted(result)}")
    changed = snapshot.changes(before, after)
    if "FINISHED" not in result and must_finish(case):
        found.append(f"refused a valid request: {(outcome['reports'] or ['no message'])[-1]}")
    if "FINISHED" not in result:
        if changed:
            found.append(f"refused but changed {len(changed)} data paths: {', '.join(changed[:4])}")
        if not outcome["reports"] and outcome["kind"] != "traceback":
            found.append("refused without a message")
        if work.operator in DEFORMERS:
            found += [line for line in _deformer_findings(work, state_before, state_after) if "non-finite" in line]
        return found
    new_bad = snapshot.non_finite(after)
    old_bad = snapshot.non_finite(before)
    worse = [key for key, count in new_bad.items() if count > old_bad.get(key, 0)]
    if worse:
        found.append(f"wrote NaN or infinity into {', '.join(worse[:4])}")
    old_counts, new_counts = snapshot.key_counts(before), snapshot.key_counts(after)
    lost = [key for key, count in old_counts.items() if key not in work.cages and new_counts.get(key, 0) < count]
    if lost:
        losses = (f"{key} {old_counts[key]} -> {new_counts.get(key)}" for key in lost[:4])
        found.append(f"lost keys or vertices: {', '.join(losses)}")
    frozen = [key for key in changed if any(key == label or key.startswith(label + ".") for label in work.frozen)]
    if frozen:
        found.append(f"changed data it must leave alone: {', '.join(frozen[:4])}")
    if work.operator in RETIMES and case.operator != "preset_use":
        found += _retime_findings(work, state_before, state_after)
    elif work.operator == "interpolate" and case.operator != "preset_use":
        found += _interpolate_findings(work, state_before, state_after)
    elif work.operator in DEFORMERS:
        found += _deformer_findings(work, state_before, state_after)
    return found
