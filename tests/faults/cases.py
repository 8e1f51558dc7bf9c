"""The fault-injection cases: (base scene, hostile features, operator, options), each with a
stable id.

Pure Python (no bpy), so the pytest process lists the cases and each case process rebuilds its
scene from the same description. The bounded set (``make test``) holds every feature once and
every hostile option value once; the full set (``KEYRIG_FAULTS=full``, ``make test-all``) adds
every feature with every operator of its family and seeded random combinations of several
features and hostile options, the same list on every run.
"""

from __future__ import annotations

import json
import math
import random
from dataclasses import asdict, dataclass, field

NAN, INF = math.nan, math.inf

# Features in the order they are built (later ones may need earlier ones: Edit Mode comes last).
ANIM_FEATURES = (
    "saved_by_blender_4_2", "shot_at_1001", "keys_0", "keys_1", "keys_2", "keys_100k", "nan_value", "inf_value",
    "nan_handle",
    "nan_frame", "huge_frames", "huge_values", "subframes", "duplicate_frames", "unsorted_keys",
    "all_interpolations", "all_handle_types", "keyframe_types", "locked_curve", "muted_curve",
    "hidden_curve", "locked_group", "muted_group", "driver", "fmodifier_cycles", "fmodifier_noise",
    "fmodifier_stepped", "discrete_channels", "custom_property", "quaternion_channels", "shared_action",
    "action_slots", "nla_strips", "nla_only", "nla_tweak", "unassigned_slot", "linked_action", "shared_mesh",
    "linked_object", "override", "empty_object", "camera_object", "markers", "preview_range",
    "frame_end_max", "reloaded_file", "edit_mode",
)
MESH_FEATURES = (
    "saved_by_blender_4_2", "nan_vertex", "huge_mesh_coordinates", "zero_scale", "shape_keys", "vertex_group",
    "shared_mesh",
    "empty_object", "camera_object", "empty_mesh", "single_vertex", "flat_mesh", "linked_object", "override",
    "reloaded_file", "edit_mode",
)
RIG_FEATURES = (
    "saved_by_blender_4_2", "second_ffd", "shape_keys", "vertex_group", "shared_mesh", "zero_scale", "cage_renamed",
    "cage_extra_vertex", "cage_lost_vertices", "cage_nan", "cage_flattened", "cage_shape_keys",
    "cage_selected", "cage_not_mesh", "cage_deleted", "modifier_renamed", "node_group_renamed",
    "node_group_broken", "node_group_foreign", "node_group_deleted", "nan_vertex", "rigged_mesh_cleared",
    "empty_object", "reloaded_file", "edit_mode", "cage_edit_mode",
)
WIRE_ADD_FEATURES = (
    "nan_vertex", "shape_keys", "vertex_group", "shared_mesh", "empty_object", "camera_object", "linked_object",
    "wire_bevel", "wire_single_point", "wire_nan_point", "wire_cyclic", "reloaded_file", "edit_mode",
    "wire_curve_edit_mode",
)
WIRED_FEATURES = (
    "nan_vertex", "shape_keys", "vertex_group", "shared_mesh", "empty_object", "wire_second", "wire_curve_deleted",
    "wire_rest_deleted", "wire_point_added", "wire_bevel", "wire_nan_point", "modifier_renamed", "node_group_deleted",
    "reloaded_file", "edit_mode", "wire_curve_edit_mode",
)
PRESET_FEATURES = ("preset_deep", "preset_nan", "preset_huge", "preset_odd_files", "preset_wrong_family")

# At most one feature of each group in a combination (they break the same thing differently).
EXCLUSIVE = (
    {"keys_0", "keys_1", "keys_2", "nan_value", "inf_value", "nan_frame", "huge_frames", "huge_values",
     "subframes", "duplicate_frames", "unsorted_keys", "all_interpolations", "shot_at_1001"},
    {"nla_strips", "nla_only", "nla_tweak", "linked_action", "unassigned_slot", "action_slots", "shared_action"},
    {"linked_object", "override"},
    {"edit_mode", "cage_edit_mode", "cage_selected", "wire_curve_edit_mode"},
    {"wire_curve_deleted", "wire_rest_deleted", "wire_point_added", "wire_bevel", "wire_nan_point",
     "wire_single_point", "wire_curve_edit_mode"},
    {"cage_deleted", "cage_not_mesh", "cage_renamed", "cage_extra_vertex", "cage_lost_vertices", "cage_nan",
     "cage_flattened", "cage_shape_keys", "cage_edit_mode", "cage_selected"},
    {"node_group_renamed", "node_group_broken", "node_group_foreign", "node_group_deleted"},
    {"rigged_mesh_cleared", "nan_vertex", "second_ffd"},
    set(PRESET_FEATURES),
)
# Features that leave the base scene's plain request valid: with nothing but these, the plain
# option set (each operator's first) must finish, so a refusal there is a finding too.
BENIGN = {
    "anim": {"saved_by_blender_4_2", "shot_at_1001", "keys_0", "keys_1", "keys_2", "keys_100k", "huge_values",
             "subframes", "all_interpolations", "all_handle_types", "keyframe_types", "locked_curve",
             "muted_curve", "hidden_curve", "muted_group", "driver", "fmodifier_cycles", "fmodifier_noise",
             "fmodifier_stepped", "discrete_channels", "custom_property", "quaternion_channels", "shared_action",
             "action_slots", "nla_strips", "nla_tweak", "shared_mesh", "empty_object", "camera_object", "markers",
             "preview_range", "reloaded_file", "edit_mode"},
    "mesh": {"saved_by_blender_4_2", "shape_keys", "vertex_group", "shared_mesh", "empty_object", "camera_object",
             "single_vertex", "flat_mesh", "reloaded_file"},
    "rigged": {"saved_by_blender_4_2", "second_ffd", "vertex_group", "shared_mesh", "cage_renamed",
               "modifier_renamed", "node_group_renamed", "cage_selected", "empty_object", "reloaded_file"},
    "wire_ready": {"shape_keys", "vertex_group", "shared_mesh", "wire_cyclic", "reloaded_file", "wire_curve_edit_mode"},
    "wired": {"vertex_group", "shared_mesh", "wire_second", "modifier_renamed", "reloaded_file"},
}
# Requests that may be refused however benign the scene: there is nothing of theirs to work on.
MAY_REFUSE = {"preset_apply", "preset_add", "preset_remove", "preset_use", "retime_pin_remove"}
# Features that need the 4.4+ slotted actions.
LAYERED_ONLY = {"action_slots", "unassigned_slot"}

_PINS = [(1.0, 1.0), (8.0, 12.0), (20.0, 22.0)]


def pins(*pairs: tuple[float, float]) -> list[dict]:
    return [{"name": f"pin {index}", "old": old, "new": new} for index, (old, new) in enumerate(pairs)]


# Each operator: its base scene, its feature pool, and option sets (the first is the plain one).
OPERATORS: dict[str, tuple[str, tuple[str, ...], list[dict]]] = {
    "interpolate": ("anim", ANIM_FEATURES, [
        {"mode": "CATMULL_ROM", "scope": "OBJECTS"},
        {"mode": "NATURAL", "natural_end": "PERIODIC", "scope": "OBJECTS"},
        {"mode": "BSPLINE", "scope": "OBJECTS"},
        {"mode": "STEPPED", "step": "NEXT", "scope": "OBJECTS"},
        {"mode": "STEPPED", "step": "EVERY", "step_every": 3, "scope": "OBJECTS"},
        {"mode": "TANGENT", "tangent_type": "PLATEAU", "scope": "OBJECTS"},
        {"mode": "TCB", "tension": 1.0, "continuity": -1.0, "bias": 1.0, "scope": "OBJECTS"},
        {"mode": "CATMULL_ROM", "tension": NAN, "scope": "OBJECTS"},
        {"mode": "TCB", "continuity": INF, "bias": -INF, "scope": "OBJECTS"},
        {"mode": "EASE", "strength": NAN, "scope": "OBJECTS"},
        {"mode": "TANGENT", "tangent_type": "CUSTOM", "tangent_in": 1e38, "tangent_out": -1e38, "scope": "OBJECTS"},
        {"mode": "TANGENT", "tangent_type": "CUSTOM", "tangent_unit": "ANGLE", "tangent_in": 90.0,
         "tangent_out": NAN, "broken": True, "scope": "OBJECTS"},
        {"mode": "CATMULL_ROM", "scope": "SELECTED_KEYS"},
    ]),
    "retime_scale": ("anim", ANIM_FEATURES, [
        {"factor": 2.0, "pivot": 1.0, "scope": "OBJECTS"},
        {"factor": 0.5, "pivot": 1001.0, "scope": "SCENE"},
        {"factor": 0.3, "pivot": 0.0, "subframes": "SNAP", "scope": "SCENE"},
        {"factor": 0.0, "scope": "OBJECTS"},
        {"factor": -1.0, "scope": "SCENE"},
        {"factor": 1e9, "pivot": 1.0, "scope": "SCENE"},
        {"factor": 1e-9, "pivot": 1.0, "scope": "OBJECTS"},
        {"factor": NAN, "scope": "OBJECTS"},
        {"factor": INF, "scope": "SCENE"},
        {"factor": 2.0, "pivot": 1e7, "scope": "SCENE"},
        {"factor": 2.0, "pivot": -1e7, "scope": "OBJECTS"},
        {"factor": 2.0, "pivot": NAN, "scope": "OBJECTS"},
        {"factor": 2.0, "pivot": 1.0, "scope": "SCENE", "exclude": "Ball, Nobody,,"},
        {"factor": 2.0, "pivot": 1.0, "scope": "SELECTED_KEYS"},
    ]),
    "retime_fps": ("anim", ANIM_FEATURES, [
        {"fps_from": 24.0, "fps_to": 30.0, "scope": "OBJECTS"},
        {"fps_from": 24.0, "fps_to": 29.97, "scope": "SCENE"},
        {"fps_from": 25.0, "fps_to": 24.0, "scope": "SCENE", "subframes": "SNAP"},
        {"fps_from": 0.001, "fps_to": 24.0, "scope": "SCENE"},
        {"fps_from": 24.0, "fps_to": 0.001, "scope": "OBJECTS"},
        {"fps_from": 24.0, "fps_to": 0.0, "scope": "OBJECTS"},
        {"fps_from": 24.0, "fps_to": 1e9, "scope": "SCENE"},
        {"fps_from": NAN, "fps_to": 24.0, "scope": "OBJECTS"},
        {"fps_from": 24.0, "fps_to": -30.0, "scope": "SCENE"},
    ]),
    "retime_pins": ("anim", ANIM_FEATURES, [
        {"pins": pins(*_PINS), "scope": "OBJECTS"},
        {"pins": pins(*_PINS), "ease": 0.95, "scope": "SCENE"},
        {"pins": pins((1.0, 1.0), (10.0, 8.0), (20.0, 6.0)), "scope": "OBJECTS"},
        {"pins": pins((20.0, 22.0), (1.0, 1.0)), "scope": "OBJECTS"},
        {"pins": pins((1.0, 1.0), (1.0, 5.0)), "scope": "SCENE"},
        {"pins": pins((5.0, 9.0)), "scope": "OBJECTS"},
        {"pins": [], "scope": "OBJECTS"},
        {"pins": pins((1.0, 1.0), (NAN, 4.0)), "scope": "OBJECTS"},
        {"pins": pins((-1e7, -1e7), (1e7, 1e7 + 5)), "scope": "SCENE"},
        {"pins": pins((1.0, 1.0), (2.0, 1e7)), "scope": "OBJECTS"},
    ]),
    "ffd_add": ("mesh", MESH_FEATURES, [
        {"resolution": (3, 3, 3)},
        {"resolution": (1, 1, 1)},
        {"resolution": (13, 2, 2), "basis": "BSPLINE"},
        {"resolution": (65, 65, 65)},
        {"resolution": (3, 3, 3), "padding": 1e9},
        {"resolution": (3, 3, 3), "padding": 1e-9},
        {"resolution": (3, 3, 3), "padding": NAN},
        {"resolution": (3, 3, 3), "vertex_group": "Missing"},
        {"resolution": (3, 3, 3), "target": "Nobody"},
        {"resolution": (3, 3, 3), "strength": NAN},
    ]),
    "ffd_reset": ("rigged", RIG_FEATURES, [{}, {"target": "Blob"}]),
    "ffd_set_resolution": ("rigged", RIG_FEATURES, [
        {"resolution": (4, 4, 4)},
        {"resolution": (2, 2, 2)},
        {"resolution": (1, 13, 1)},
        {"resolution": (14, 14, 14)},
        {"resolution": (65, 65, 65)},
    ]),
    "ffd_apply": ("rigged", RIG_FEATURES, [{}, {"target": "Blob"}]),
    "ffd_bake_shape_key": ("rigged", RIG_FEATURES, [
        {"name": "Bent"},
        {"name": "Bent", "keep_modifier": True},
        {"name": "   "},
        {"name": "Basis"},
        {"name": "x" * 300},
    ]),
    "ffd_remove": ("rigged", RIG_FEATURES, [{}, {"keep_cage": True}]),
    "wire_add": ("wire_ready", WIRE_ADD_FEATURES, [
        {"radius": 0.6},
        {"radius": 0.6, "scale": 2.0, "rotation": 0.5, "locality": 3.0},
        {"radius": 0.0},
        {"radius": NAN},
        {"radius": 1e30},
        {"radius": 0.6, "scale": NAN},
        {"radius": 0.6, "locality": INF},
        {"radius": 0.6, "curve": "Nobody"},
        {"radius": 0.6, "curve": "Blob"},
        {"radius": 0.6, "vertex_group": "Missing"},
        {"radius": 0.6, "target": "Nobody"},
    ]),
    "wire_reset": ("wired", WIRED_FEATURES, [{}, {"wire": 1}, {"wire": 5}, {"target": "Blob", "modifier": "Nothing"}]),
    "wire_apply": ("wired", WIRED_FEATURES, [{}, {"wire": 1}]),
    "wire_bake_shape_key": ("wired", WIRED_FEATURES, [
        {"name": "Raised"},
        {"name": "Raised", "keep_modifier": True},
        {"name": "  "},
    ]),
    "wire_remove": ("wired", WIRED_FEATURES, [{}, {"wire": 1}, {"wire": 8}]),
    "preset_apply": ("anim", PRESET_FEATURES, [
        {"family": "interpolation", "name": "Hostile"},
        {"family": "retime", "name": "Hostile"},
        {"family": "ffd", "name": "Hostile"},
        {"family": "retime", "name": "Nul"},
        {"family": "ffd", "name": "Folder"},
        {"family": "retime", "name": "Empty"},
        {"family": "interpolation", "name": "x" * 5000},
    ]),
    "preset_add": ("anim", PRESET_FEATURES, [
        {"family": "interpolation", "name": "Hostile", "tooltip": "overwrites a broken one"},
        {"family": "ffd", "name": "Folder", "tooltip": ""},
        {"family": "retime", "name": "New", "tooltip": "\x00\n\"'[values]\nfactor = 3"},
        {"family": "retime", "name": "y" * 300, "tooltip": "long"},
    ]),
    "preset_remove": ("anim", PRESET_FEATURES, [
        {"family": "interpolation", "name": "Hostile"},
        {"family": "ffd", "name": "Folder"},
        {"family": "retime", "name": "Never Saved"},
    ]),
    "preset_use": ("anim", PRESET_FEATURES, [
        {"operator": "interpolate", "preset": "Hostile", "scope": "OBJECTS"},
        {"operator": "retime_scale", "preset": "Hostile", "scope": "OBJECTS"},
        {"operator": "retime_fps", "preset": "Hostile", "scope": "SCENE"},
        {"operator": "retime_pins", "preset": "Hostile", "pins": pins(*_PINS), "scope": "OBJECTS"},
        {"operator": "ffd_add", "preset": "Hostile", "target": "Ball"},
        {"operator": "interpolate", "preset": "Twice", "scope": "OBJECTS"},
    ]),
    "retime_pin_add": ("anim", ("frame_end_max", "reloaded_file", "edit_mode"), [{}]),
    "retime_pin_remove": ("anim", ("frame_end_max", "reloaded_file", "edit_mode"), [{}]),
}

# Each case costs a fresh Blender, 0.8 to 1.2 s of one core (nearly all of it `import bpy`), two at
# a time: these sizes keep the bounded set under a minute and the full set near two minutes per
# Blender on two cores.
BOUNDED_SIZE = 70
FULL_SIZE = 300
SEED = 11  # the number: change it and every random combination changes


@dataclass(frozen=True)
class Case:
    """One run: build ``base``, then each of ``features`` in order, then call ``operator`` with
    ``options`` (``preset_use`` calls ``options["operator"]`` with the rest)."""

    id: str
    base: str
    features: tuple[str, ...]
    operator: str
    options: dict = field(hash=False)

    def to_json(self) -> str:
        return json.dumps(asdict(self), allow_nan=True)

    @classmethod
    def from_json(cls, text: str) -> "Case":
        data = json.loads(text)
        return cls(data["id"], data["base"], tuple(data["features"]), data["operator"], data["options"])


def must_finish(case: Case) -> bool:
    """True if the case is its operator's plain request on a scene with only benign features."""
    base, _, option_sets = OPERATORS[case.operator]
    return (case.operator not in MAY_REFUSE and case.options == option_sets[0]
            and set(case.features) <= BENIGN.get(base, set()))


def _label(value) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, str):
        return repr(value[:12] + ("..." if len(value) > 12 else ""))
    if isinstance(value, list):
        return "[" + ";".join(f"{pin['old']:g}>{pin['new']:g}" for pin in value) + "]"
    return str(value).replace(" ", "")


def make(operator: str, features, options: dict) -> Case:
    base, pool, _ = OPERATORS[operator]
    order = {name: index for index, name in enumerate(pool)}
    ordered = tuple(sorted(features, key=order.__getitem__))
    text = ",".join(f"{key}={_label(value)}" for key, value in options.items())
    return Case(f"{operator}[{'+'.join(ordered) or 'plain'}]({text})", base, ordered, operator, options)


def _compatible(features) -> bool:
    return all(len(group.intersection(features)) <= 1 for group in EXCLUSIVE)


def singles(layered: bool) -> list[Case]:
    """Every option set of every operator on its plain scene, and every feature once, with the
    operators of its family taking turns (each one's plain options)."""
    cases = []
    for operator, (_, _, option_sets) in OPERATORS.items():
        cases += [make(operator, (), options) for options in option_sets]
    turn = 0
    for family in (("interpolate", "retime_scale", "retime_fps", "retime_pins"),
                   ("ffd_add",), ("ffd_reset", "ffd_set_resolution", "ffd_apply", "ffd_bake_shape_key", "ffd_remove"),
                   ("wire_add",), ("wire_reset", "wire_apply", "wire_bake_shape_key", "wire_remove"),
                   ("preset_use",)):
        # Turns taken over the whole pool, so a feature meets the same operator on every Blender.
        for feature in OPERATORS[family[0]][1]:
            operator = family[turn % len(family)]
            turn += 1
            options = OPERATORS[operator][2][turn % len(OPERATORS[operator][2])] if operator == "preset_use" \
                else OPERATORS[operator][2][0]
            if layered or feature not in LAYERED_ONLY:
                cases.append(make(operator, (feature,), options))
    return _unique(cases)


def bounded(layered: bool) -> list[Case]:
    """BOUNDED_SIZE of the singles, drawn by the seeded generator: one for each operator, the rest
    from all of them alike (so the operators with more features and options get more cases).
    Before Blender 4.4 the cases that need slots are left out."""
    generator = random.Random(SEED)
    everything = singles(True)  # drawn alike on every Blender; slot cases then left out where there are none
    chosen = [generator.choice([case for case in everything if case.operator == operator]) for operator in OPERATORS]
    rest = [case for case in everything if case not in chosen]
    chosen += generator.sample(rest, BOUNDED_SIZE - len(chosen))
    return [case for case in chosen if layered or not LAYERED_ONLY.intersection(case.features)]


def full(layered: bool) -> list[Case]:
    """Every single, then seeded random combinations of two or three features with any option
    set, up to FULL_SIZE cases."""
    cases = singles(layered)
    generator = random.Random(SEED)
    operators = sorted(OPERATORS)
    seen = {case.id for case in cases}
    attempts = 0
    while len(cases) < FULL_SIZE and attempts < 100 * FULL_SIZE:
        attempts += 1
        operator = generator.choice(operators)
        # Drawn from the whole pool on every Blender, so a case has the same id everywhere; the
        # few that need slots are then left out where there are none.
        pool = OPERATORS[operator][1]
        features = generator.sample(pool, min(len(pool), generator.choice((2, 2, 3))))
        case = make(operator, features, generator.choice(OPERATORS[operator][2]))
        if case.id in seen or not _compatible(features):
            continue
        seen.add(case.id)
        if layered or not LAYERED_ONLY.intersection(features):
            cases.append(case)
    return cases


def _unique(cases: list[Case]) -> list[Case]:
    seen: dict[str, Case] = {}
    for case in cases:
        seen.setdefault(case.id, case)
    return list(seen.values())
