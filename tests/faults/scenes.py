"""Hostile scenes for the fault-injection cases: a base scene per operator family, then features
composed on top of it, each a function of a fresh file that breaks one thing.

Every scene is built with plain bpy, never with KeyRig's own data code (the rigged base aside,
which needs ``keyrig.ffd_add`` to make its FFD). Features are looked up by the names ``cases.py``
gives; cases.py leaves out the ones a Blender cannot have (slots before 4.4).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import bpy
import numpy as np

from snapshot import LAYERED_ACTIONS, action_fcurves, modifier_inputs, set_modifier_input

FRAMES = np.array([1.0, 4.0, 5.5, 11.0, 12.0, 20.0])
VALUES = np.array([0.0, 2.0, 1.5, -1.0, 0.5, 0.0])
MESH_NAME = "Blob"
BALL_NAME = "Ball"


def _select_only(*objects: bpy.types.Object) -> None:
    bpy.context.view_layer.update()  # objects linked just now are not in view_layer.objects before
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj in objects)
    if objects:
        bpy.context.view_layer.objects.active = objects[0]


def _link(obj: bpy.types.Object) -> bpy.types.Object:
    bpy.context.scene.collection.objects.link(obj)
    return obj


def cloud(count: int = 40, seed: int = 7) -> np.ndarray:
    """Random points in a 2 x 3 x 1 box around the origin."""
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (count, 3)) * (1.0, 1.5, 0.5)


def mesh_object(name: str, points: np.ndarray) -> bpy.types.Object:
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(points))
    mesh.vertices.foreach_set("co", np.asarray(points, dtype=np.float32).ravel())
    if len(points) >= 3:
        mesh.edges.add(len(points) - 1)
        chain = np.column_stack((np.arange(len(points) - 1), np.arange(1, len(points))))
        mesh.edges.foreach_set("vertices", chain.ravel())
    mesh.update()
    return _link(bpy.data.objects.new(name, mesh))


def fcurves(obj: bpy.types.Object) -> dict[tuple[str, int], bpy.types.FCurve]:
    """The F-curves of the action ``obj`` plays, by (data path, index)."""
    action = obj.animation_data.action
    slot = obj.animation_data.action_slot.identifier if LAYERED_ACTIONS else None
    return {(fcurve.data_path, fcurve.array_index): fcurve for label, fcurve in action_fcurves(action)
            if slot is None or f"/{slot}/" in label}


def set_keys(fcurve: bpy.types.FCurve, frames, values, update: bool = True) -> None:
    """Make ``fcurve``'s keys exactly (frames, values), handles a third of the way to each neighbour."""
    points = fcurve.keyframe_points
    while len(points) > len(frames):
        points.remove(points[-1], fast=True)
    if len(points) < len(frames):
        points.add(len(frames) - len(points))
    frames = np.asarray(frames, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        step = np.diff(frames, prepend=frames[0] - 3, append=frames[-1] + 3) / 3 if len(frames) else frames
    co = np.column_stack((frames, values))
    left = np.column_stack((frames - step[:-1], values)) if len(frames) else co
    right = np.column_stack((frames + step[1:], values)) if len(frames) else co
    points.foreach_set("co", co.astype(np.float32).ravel())
    points.foreach_set("handle_left", left.astype(np.float32).ravel())
    points.foreach_set("handle_right", right.astype(np.float32).ravel())
    points.foreach_set("interpolation", np.full(len(frames), 2, dtype=np.int32))  # BEZIER
    points.foreach_set("handle_left_type", np.full(len(frames), 4, dtype=np.int32))  # AUTO_CLAMPED
    points.foreach_set("handle_right_type", np.full(len(frames), 4, dtype=np.int32))
    points.foreach_set("select_control_point", np.ones(len(frames), dtype=bool))
    if update:
        fcurve.update()


def keyed_object(name: str, data=None) -> bpy.types.Object:
    """An object keyed on location x, z and rotation z at FRAMES, as a user keys it."""
    obj = _link(bpy.data.objects.new(name, data))
    for frame in FRAMES:
        obj.keyframe_insert("location", index=0, frame=frame)
        obj.keyframe_insert("location", index=2, frame=frame)
        obj.keyframe_insert("rotation_euler", index=2, frame=frame)
    for (path, index), fcurve in fcurves(obj).items():
        set_keys(fcurve, FRAMES, VALUES * (index + 1))
    return obj


def base_anim(work: Path) -> None:
    """A keyed mesh object "Ball", selected and active."""
    ball = keyed_object(BALL_NAME, bpy.data.meshes.new("BallMesh"))
    ball.data.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    _select_only(ball)


def base_mesh(work: Path) -> None:
    _select_only(mesh_object(MESH_NAME, cloud()))


def base_rigged(work: Path) -> None:
    """"Blob" with a KeyRig FFD of 3×3×3 control points whose cage is moved, the Blob selected and active."""
    blob = mesh_object(MESH_NAME, cloud())
    _select_only(blob)
    if bpy.ops.keyrig.ffd_add(resolution=(3, 3, 3)) != {"FINISHED"}:
        raise RuntimeError("the rigged base scene could not add its FFD")
    cage = _cage()
    points = np.empty(3 * len(cage.data.vertices), dtype=np.float32)
    cage.data.vertices.foreach_get("co", points)
    points += np.random.default_rng(3).normal(0.0, 0.2, len(points)).astype(np.float32)
    cage.data.vertices.foreach_set("co", points)
    cage.data.update()
    _select_only(blob)


WIRE_NAME = "Brow"


def _wire_curve(name: str = WIRE_NAME, anchors=((-1.0, -0.5, 0.3), (-0.3, 0.2, 0.4), (0.4, -0.1, 0.3), (1.0, 0.4, 0.2))):
    data = bpy.data.curves.new(name, "CURVE")
    data.dimensions = "3D"
    spline = data.splines.new("POLY")
    spline.points.add(len(anchors) - 1)
    for point, anchor in zip(spline.points, anchors):
        point.co = (*anchor, 1.0)
    return _link(bpy.data.objects.new(name, data))


def base_wire_ready(work: Path) -> None:
    """"Blob" and the curve "Brow", both selected, the curve active (as Add Wire takes them)."""
    blob = mesh_object(MESH_NAME, cloud())
    curve = _wire_curve()
    _select_only(curve, blob)
    bpy.context.view_layer.objects.active = curve


def base_wired(work: Path) -> None:
    """"Blob" with a KeyRig Wire driven by "Brow", whose points are then moved; the Blob selected
    and active."""
    base_wire_ready(work)
    if bpy.ops.keyrig.wire_add(radius=0.6) != {"FINISHED"}:
        raise RuntimeError("the wired base scene could not add its wire")
    for point in bpy.data.objects[WIRE_NAME].data.splines[0].points:
        point.co = (point.co[0], point.co[1] + 0.3, point.co[2] + 0.2, 1.0)
    _select_only(bpy.data.objects[MESH_NAME])


BASES: dict[str, Callable[[Path], None]] = {"anim": base_anim, "mesh": base_mesh, "rigged": base_rigged,
                                            "wire_ready": base_wire_ready, "wired": base_wired}


def _ball() -> bpy.types.Object:
    return bpy.data.objects[BALL_NAME]


def _curve(path: str = "location", index: int = 2) -> bpy.types.FCurve:
    return fcurves(_ball())[(path, index)]


def _cage() -> bpy.types.Object:
    """The Blob's (first) cage: KeyRig parents each cage to its target."""
    return next(child for child in bpy.data.objects[MESH_NAME].children if child.type == "MESH")


# Key data ---------------------------------------------------------------------------------------

def keys_0(work: Path) -> None:
    curve = _curve()
    while len(curve.keyframe_points):
        curve.keyframe_points.remove(curve.keyframe_points[-1])


def keys_1(work: Path) -> None:
    set_keys(_curve(), FRAMES[:1], VALUES[:1])


def keys_2(work: Path) -> None:
    set_keys(_curve(), FRAMES[:2], VALUES[:2])


def keys_100k(work: Path) -> None:
    frames = np.arange(100_000, dtype=np.float64) + 1.0
    set_keys(_curve("location", 0), frames, np.sin(frames / 7.0))


def nan_value(work: Path) -> None:
    values = VALUES.copy()
    values[2] = np.nan
    set_keys(_curve(), FRAMES, values, update=False)


def inf_value(work: Path) -> None:
    values = VALUES.copy()
    values[3] = -np.inf
    set_keys(_curve(), FRAMES, values, update=False)


def nan_handle(work: Path) -> None:
    curve = _curve()
    curve.keyframe_points.foreach_set("handle_left_type", np.zeros(len(FRAMES), dtype=np.int32))  # FREE
    curve.keyframe_points.foreach_set("handle_right_type", np.zeros(len(FRAMES), dtype=np.int32))
    right = np.empty(2 * len(FRAMES), dtype=np.float32)
    curve.keyframe_points.foreach_get("handle_right", right)
    right[3] = np.inf
    right[5] = np.nan
    curve.keyframe_points.foreach_set("handle_right", right)


def nan_frame(work: Path) -> None:
    frames = FRAMES.copy()
    frames[4] = np.nan
    set_keys(_curve(), frames, VALUES, update=False)


def huge_frames(work: Path) -> None:
    set_keys(_curve(), [-1e7, -1e7 + 2, 0.0, 1e7 - 2, 1e7], [0.0, 1.0, 0.0, 1.0, 0.0])


def huge_values(work: Path) -> None:
    set_keys(_curve(), FRAMES, [0.0, 1e30, -1e30, 3e38, 1e-30, 0.0])


def subframes(work: Path) -> None:
    set_keys(_curve(), [1.0, 1.0001, 1.25, 2.5, 2.50001, 3.0], VALUES)


def duplicate_frames(work: Path) -> None:
    set_keys(_curve(), [1.0, 4.0, 4.0, 11.0, 11.0, 20.0], VALUES, update=False)


def unsorted_keys(work: Path) -> None:
    set_keys(_curve(), [20.0, 4.0, 1.0, 11.0, 5.5, 12.0], VALUES, update=False)


def all_interpolations(work: Path) -> None:
    frames = np.arange(14, dtype=np.float64) * 3 + 1
    curve = _curve()
    set_keys(curve, frames, np.cos(frames))
    points = curve.keyframe_points
    points.foreach_set("interpolation", np.append(np.arange(13), 2).astype(np.int32))
    points.foreach_set("easing", (np.arange(14) % 4).astype(np.int32))


def all_handle_types(work: Path) -> None:
    curve = _curve("rotation_euler", 2)
    count = len(curve.keyframe_points)
    curve.keyframe_points.foreach_set("handle_left_type", (np.arange(count) % 5).astype(np.int32))
    curve.keyframe_points.foreach_set("handle_right_type", ((np.arange(count) + 2) % 5).astype(np.int32))
    curve.update()


def keyframe_types(work: Path) -> None:
    curve = _curve()
    curve.keyframe_points.foreach_set("type", (np.arange(len(curve.keyframe_points)) % 5).astype(np.int32))
    curve.keyframe_points.foreach_set("select_control_point", (np.arange(len(curve.keyframe_points)) % 2).astype(bool))


# F-curve state ----------------------------------------------------------------------------------

def locked_curve(work: Path) -> None:
    _curve().lock = True


def muted_curve(work: Path) -> None:
    _curve("location", 0).mute = True


def hidden_curve(work: Path) -> None:
    _curve("rotation_euler", 2).hide = True


def _group(curve: bpy.types.FCurve) -> bpy.types.ActionGroup:
    """The curve's group; Blender 4.2 keys an object's transforms without one, so one is made."""
    if curve.group is None:
        curve.group = curve.id_data.groups.new("Object Transforms")
    return curve.group


def locked_group(work: Path) -> None:
    _group(_curve("location", 0)).lock = True


def muted_group(work: Path) -> None:
    _group(_curve("location", 0)).mute = True


def driver(work: Path) -> None:
    driven = _ball().driver_add("scale", 0)
    for modifier in list(driven.modifiers):
        driven.modifiers.remove(modifier)
    driven.driver.expression = "frame / 10"
    for frame, value in ((0.0, 0.0), (5.0, 1.0), (10.0, 0.0)):
        driven.keyframe_points.insert(frame, value)


def fmodifier_cycles(work: Path) -> None:
    _curve().modifiers.new("CYCLES")


def fmodifier_noise(work: Path) -> None:
    _curve("location", 0).modifiers.new("NOISE")


def fmodifier_stepped(work: Path) -> None:
    _curve("rotation_euler", 2).modifiers.new("STEPPED")


def discrete_channels(work: Path) -> None:
    ball = _ball()
    ball["count"] = 1
    ball.keyframe_insert('["count"]', frame=1)
    ball["count"] = 7
    ball.keyframe_insert('["count"]', frame=10)
    ball.keyframe_insert("hide_render", frame=3)
    ball.hide_render = True
    ball.keyframe_insert("hide_render", frame=12)
    ball.rotation_mode = "XYZ"
    ball.keyframe_insert("rotation_mode", frame=2)
    ball.rotation_mode = "QUATERNION"
    ball.keyframe_insert("rotation_mode", frame=15)
    ball.rotation_mode = "XYZ"


def custom_property(work: Path) -> None:
    ball = _ball()
    for frame, value in ((1, 0.25), (6, -4.5), (14, 1e6)):
        ball["weight"] = value
        ball.keyframe_insert('["weight"]', frame=frame)


def quaternion_channels(work: Path) -> None:
    ball = _ball()
    ball.rotation_mode = "QUATERNION"
    for frame, angle in ((1, 0.0), (8, 2.0), (16, 3.1)):
        ball.rotation_quaternion = (np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2))
        ball.keyframe_insert("rotation_quaternion", frame=frame)


# NLA --------------------------------------------------------------------------------------------

def _second_action(name: str) -> bpy.types.Action:
    donor = keyed_object(name)
    action = donor.animation_data.action
    action.use_fake_user = True
    bpy.data.objects.remove(donor)
    return action


def nla_strips(work: Path) -> None:
    """The Ball's action in a strip with repeat, scale and a hold; another strip blended on top;
    and the Ball's own action still assigned above them."""
    animation = _ball().animation_data
    base = animation.nla_tracks.new()
    strip = base.strips.new("Take", 1, animation.action)
    strip.repeat = 2.5
    strip.scale = 1.5
    strip.extrapolation = "HOLD_FORWARD"
    top = animation.nla_tracks.new()
    blended = top.strips.new("Layer", 40, _second_action("Donor"))
    blended.blend_type = "ADD"
    blended.blend_in = 2.0
    blended.use_reverse = True
    muted = top.strips.new("Muted", 200, blended.action)
    muted.mute = True


def nla_only(work: Path) -> None:
    """The Ball's action only in an NLA strip (scaled, offset), no active action."""
    animation = _ball().animation_data
    strip = animation.nla_tracks.new().strips.new("Take", 101, animation.action)
    strip.scale = 2.0
    strip.blend_type = "COMBINE"
    animation.action = None


def nla_tweak(work: Path) -> None:
    """Tweak mode on a strip that starts at 101 and plays its action at half speed."""
    animation = _ball().animation_data
    track = animation.nla_tracks.new()
    strip = track.strips.new("Take", 101, animation.action)
    strip.scale = 2.0
    strip.repeat = 1.5
    animation.action = None
    for each in track.strips:
        each.select = each == strip
    track.select = True
    animation.use_tweak_mode = True
    if animation.action is None:
        raise RuntimeError("tweak mode did not start")


# Sharing, slots, libraries ----------------------------------------------------------------------

def shared_action(work: Path) -> None:
    ball = _ball()
    twin = _link(bpy.data.objects.new("Twin", None))
    twin.animation_data_create().action = ball.animation_data.action
    if LAYERED_ACTIONS:
        twin.animation_data.action_slot = ball.animation_data.action_slot
    twin.select_set(True)


def shared_mesh(work: Path) -> None:
    source = bpy.data.objects.get(MESH_NAME) or _ball()
    twin = _link(bpy.data.objects.new("MeshTwin", source.data))
    twin.location = (4.0, 0.0, 0.0)
    twin.select_set(True)


def action_slots(work: Path) -> None:
    """A second object keyed into the Ball's action in its own slot (4.4+), both selected."""
    if not LAYERED_ACTIONS:
        raise RuntimeError("actions have no slots before Blender 4.4")
    ball = _ball()
    action = ball.animation_data.action
    other = _link(bpy.data.objects.new("Slotted", None))
    other.animation_data_create().action = action
    slot = action.slots.new(id_type="OBJECT", name="Slotted")
    other.animation_data.action_slot = slot
    for frame in (2.0, 9.0, 30.0):
        other.location.y = frame / 10.0
        other.keyframe_insert("location", index=1, frame=frame)
    if len(action.slots) < 2 or other.animation_data.action != action:
        raise RuntimeError("the second slot was not made")
    other.select_set(True)


def unassigned_slot(work: Path) -> None:
    if not LAYERED_ACTIONS:
        raise RuntimeError("actions have no slots before Blender 4.4")
    _ball().animation_data.action_slot = None


def _library(work: Path, *ids: bpy.types.ID) -> Path:
    path = work / "library.blend"
    bpy.data.libraries.write(str(path), set(ids))
    return path


def linked_action(work: Path) -> None:
    """The Ball plays an action linked from a library file."""
    ball = _ball()
    path = _library(work, ball.animation_data.action)
    with bpy.data.libraries.load(str(path), link=True) as (source, target):
        target.actions = list(source.actions)
    (linked,) = target.actions
    own = ball.animation_data.action
    ball.animation_data.action = linked
    if LAYERED_ACTIONS:
        ball.animation_data.action_slot = linked.slots[0]
    bpy.data.actions.remove(own)


def linked_object(work: Path) -> None:
    """A keyed mesh object linked from a library, selected beside the scene's own."""
    donor = keyed_object("Linked", mesh_object("LinkedMesh", cloud(12)).data)
    bpy.data.objects.remove(bpy.data.objects["LinkedMesh"])
    path = _library(work, donor)
    bpy.data.objects.remove(donor)
    with bpy.data.libraries.load(str(path), link=True) as (source, target):
        target.objects = ["Linked"]
    (linked,) = target.objects
    _link(linked).select_set(True)
    bpy.context.view_layer.objects.active = linked


def override(work: Path) -> None:
    """A library override of a linked keyed mesh object, selected and active."""
    linked_object(work)
    overridden = bpy.data.objects["Linked"].override_create(remap_local_usages=True)
    overridden.select_set(True)
    bpy.context.view_layer.objects.active = overridden


# Modes and objects ------------------------------------------------------------------------------

def edit_mode(work: Path) -> None:
    """The base scene's mesh (the Blob, or the Ball) active and in Edit Mode."""
    bpy.context.view_layer.objects.active = bpy.data.objects.get(MESH_NAME) or _ball()
    bpy.ops.object.mode_set(mode="EDIT")


def empty_object(work: Path) -> None:
    _link(bpy.data.objects.new("Nothing", None)).select_set(True)


def camera_object(work: Path) -> None:
    camera = _link(bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera")))
    camera.select_set(True)
    bpy.context.view_layer.objects.active = camera


def empty_mesh(work: Path) -> None:
    obj = mesh_object("Hollow", np.empty((0, 3)))
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj


def single_vertex(work: Path) -> None:
    obj = mesh_object("Dot", np.zeros((1, 3)))
    obj.select_set(True)


def flat_mesh(work: Path) -> None:
    obj = mesh_object("Sheet", np.column_stack((cloud(20)[:, :2], np.zeros(20))))
    obj.select_set(True)


def nan_vertex(work: Path) -> None:
    mesh = (bpy.data.objects.get(MESH_NAME) or bpy.context.view_layer.objects.active).data
    points = np.empty(3 * len(mesh.vertices), dtype=np.float32)
    mesh.vertices.foreach_get("co", points)
    points[4] = np.nan
    points[9] = np.inf
    mesh.vertices.foreach_set("co", points)
    mesh.update()  # Blender 4.2 re-evaluates the object only when told; later versions see it anyway


def huge_mesh_coordinates(work: Path) -> None:
    mesh = bpy.context.view_layer.objects.active.data
    points = np.empty(3 * len(mesh.vertices), dtype=np.float32)
    mesh.vertices.foreach_get("co", points)
    mesh.vertices.foreach_set("co", points * np.float32(1e30))


def zero_scale(work: Path) -> None:
    bpy.context.view_layer.objects.active.scale = (1.0, 0.0, 1.0)


def shape_keys(work: Path) -> None:
    obj = bpy.data.objects.get(MESH_NAME) or bpy.context.view_layer.objects.active
    obj.shape_key_add(name="Basis")
    obj.shape_key_add(name="Smile").value = 0.5


def vertex_group(work: Path) -> None:
    obj = bpy.data.objects.get(MESH_NAME) or bpy.context.view_layer.objects.active
    group = obj.vertex_groups.new(name="Weights")
    group.add(list(range(0, len(obj.data.vertices), 2)), 0.5, "REPLACE")


# KeyRig data broken behind its back -------------------------------------------------------------

def cage_deleted(work: Path) -> None:
    bpy.data.objects.remove(_cage())


def cage_renamed(work: Path) -> None:
    _cage().name = "Renamed Cage"


def cage_not_mesh(work: Path) -> None:
    """The modifier's cage input pointed at an empty."""
    modifier = bpy.data.objects[MESH_NAME].modifiers[0]
    key = next(key for key, value in modifier_inputs(modifier).items() if isinstance(value, bpy.types.Object))
    set_modifier_input(modifier, key, _link(bpy.data.objects.new("Imposter", None)))


def cage_extra_vertex(work: Path) -> None:
    _cage().data.vertices.add(1)


def cage_lost_vertices(work: Path) -> None:
    import bmesh

    cage = _cage()
    editable = bmesh.new()
    editable.from_mesh(cage.data)
    bmesh.ops.delete(editable, geom=list(editable.verts)[:3], context="VERTS")
    editable.to_mesh(cage.data)
    editable.free()


def cage_nan(work: Path) -> None:
    cage = _cage()
    points = np.empty(3 * len(cage.data.vertices), dtype=np.float32)
    cage.data.vertices.foreach_get("co", points)
    points[5] = np.nan
    cage.data.vertices.foreach_set("co", points)


def cage_flattened(work: Path) -> None:
    cage = _cage()
    points = np.zeros(3 * len(cage.data.vertices), dtype=np.float32)
    cage.data.vertices.foreach_set("co", points)


def cage_shape_keys(work: Path) -> None:
    cage = _cage()
    cage.shape_key_add(name="Basis")
    cage.shape_key_add(name="Pose").value = 1.0


def cage_edit_mode(work: Path) -> None:
    cage = _cage()
    _select_only(cage)
    bpy.ops.object.mode_set(mode="EDIT")


def node_group_renamed(work: Path) -> None:
    for tree in bpy.data.node_groups:
        tree.name = f"Renamed {tree.name}"


def node_group_deleted(work: Path) -> None:
    for tree in list(bpy.data.node_groups):
        bpy.data.node_groups.remove(tree)


def node_group_broken(work: Path) -> None:
    """Links of the modifier's own group cut, as a user fiddling in the node editor might."""
    tree = bpy.data.objects[MESH_NAME].modifiers[0].node_group
    for link in list(tree.links)[::2]:
        tree.links.remove(link)


def node_group_foreign(work: Path) -> None:
    """The modifier's group replaced by an empty group of the user's own."""
    tree = bpy.data.node_groups.new("User Group", "GeometryNodeTree")
    bpy.data.objects[MESH_NAME].modifiers[0].node_group = tree


def modifier_renamed(work: Path) -> None:
    bpy.data.objects[MESH_NAME].modifiers[0].name = "Something"


def second_ffd(work: Path) -> None:
    if bpy.ops.keyrig.ffd_add(resolution=(2, 3, 4), basis="BSPLINE", target=MESH_NAME) != {"FINISHED"}:
        raise RuntimeError("the second FFD could not be added")
    _select_only(bpy.data.objects[MESH_NAME])


def cage_selected(work: Path) -> None:
    """The cage selected and active instead of the mesh (it stands for the mesh it deforms)."""
    _select_only(_cage())


def rigged_mesh_cleared(work: Path) -> None:
    """All of the rigged mesh's vertices deleted after the FFD was added."""
    bpy.data.objects[MESH_NAME].data.clear_geometry()


# Scene ------------------------------------------------------------------------------------------

def markers(work: Path) -> None:
    scene = bpy.context.scene
    for name, frame in (("Start", 1), ("Hit", 12), ("Far", 1_000_000), ("Before", -500), ("Twin", 12)):
        scene.timeline_markers.new(name, frame=frame)


def preview_range(work: Path) -> None:
    scene = bpy.context.scene
    scene.use_preview_range = True
    scene.frame_preview_start, scene.frame_preview_end = 4, 11


def shot_at_1001(work: Path) -> None:
    """A shot starting at 1001, its keys and range there, at 23.976 fps."""
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end, scene.frame_current = 1001, 1100, 1001
    scene.render.fps, scene.render.fps_base = 24, 1.001
    for fcurve in fcurves(_ball()).values():
        set_keys(fcurve, FRAMES + 1000, VALUES)


def frame_end_max(work: Path) -> None:
    scene = bpy.context.scene
    scene.frame_end = 1048574
    scene.frame_current = 1048574


OLD_FILE = Path(__file__).resolve().parent / "data" / "saved-by-4.2.blend"


def saved_by_blender_4_2(work: Path) -> None:
    """The base scene as Blender 4.2 saved it (make_old_file.py), opened here: the keyed Ball
    with an NLA strip and the Blob under a KeyRig FFD, selected as the base scene selected them."""
    selected = [obj.name for obj in bpy.context.selected_objects]
    bpy.ops.wm.open_mainfile(filepath=str(OLD_FILE), load_ui=False)
    _select_only(*(bpy.data.objects[name] for name in selected))


def reloaded_file(work: Path) -> None:
    """Saved and opened again, as KeyRig meets a file a user opens."""
    path = work / "reloaded.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))


# Wires ------------------------------------------------------------------------------------------

def _wire_spline() -> bpy.types.Spline:
    return bpy.data.objects[WIRE_NAME].data.splines[0]


def wire_bevel(work: Path) -> None:
    bpy.data.objects[WIRE_NAME].data.bevel_depth = 0.05


def wire_single_point(work: Path) -> None:
    """The curve is one point: its other points gone."""
    data = bpy.data.objects[WIRE_NAME].data
    data.splines.remove(data.splines[0])
    data.splines.new("POLY").points[0].co = (0.0, 0.0, 0.3, 1.0)


def wire_nan_point(work: Path) -> None:
    _wire_spline().points[1].co = (math.nan, 0.0, math.inf, 1.0)


def wire_cyclic(work: Path) -> None:
    _wire_spline().use_cyclic_u = True


def wire_curve_edit_mode(work: Path) -> None:
    """The curve active and in Edit Mode, the Blob still selected."""
    curve = bpy.data.objects[WIRE_NAME]
    curve.select_set(True)
    bpy.context.view_layer.objects.active = curve
    bpy.ops.object.mode_set(mode="EDIT")


def wire_second(work: Path) -> None:
    """A second wire, "Lip", on the Blob's modifier."""
    lip = _wire_curve("Lip", ((-1.0, -1.0, 0.0), (0.0, -0.8, 0.1), (1.0, -1.0, 0.0)))
    _select_only(lip, bpy.data.objects[MESH_NAME])
    bpy.context.view_layer.objects.active = lip
    if bpy.ops.keyrig.wire_add(radius=0.4, rotation=0.5) != {"FINISHED"}:
        raise RuntimeError("the second wire could not be added")
    lip.data.splines[0].points[1].co = (0.0, -0.5, 0.4, 1.0)
    _select_only(bpy.data.objects[MESH_NAME])


def wire_curve_deleted(work: Path) -> None:
    bpy.data.objects.remove(bpy.data.objects[WIRE_NAME])


def wire_rest_deleted(work: Path) -> None:
    bpy.data.objects.remove(bpy.data.objects[WIRE_NAME + " Rest"])


def wire_point_added(work: Path) -> None:
    """A point added to the curve after binding: another number of points than its rest."""
    points = _wire_spline().points
    points.add(1)
    points[-1].co = (1.4, 0.8, 0.2, 1.0)


# Presets ----------------------------------------------------------------------------------------

_HEADER = 'keyrig_preset = 1\ndescription = "Hostile"\n\n[values]\n'


def _preset(family: str, stem: str, data: bytes) -> None:
    folder = Path(bpy.utils.extension_path_user("bl_ext.user_default.keyrig", path=f"presets/{family}", create=True))
    (folder / f"{stem}.toml").write_bytes(data)


def preset_deep(work: Path) -> None:
    nested = "[" * 5000 + "]" * 5000
    for family in ("interpolation", "retime", "ffd"):
        _preset(family, "Hostile", (_HEADER + f"tension = {nested}\n").encode())


def preset_nan(work: Path) -> None:
    _preset("interpolation", "Hostile", (_HEADER + 'mode = "CATMULL_ROM"\ntension = nan\n').encode())
    _preset("retime", "Hostile", (_HEADER + "factor = nan\npivot = inf\nfps_to = nan\n").encode())
    _preset("ffd", "Hostile", (_HEADER + "padding = nan\n").encode())


def preset_huge(work: Path) -> None:
    _preset("interpolation", "Hostile", (_HEADER + 'mode = "STEPPED"\nstep_every = 99999999999999999999999\n').encode())
    _preset("retime", "Hostile", (_HEADER + "factor = 1e308\npivot = -1e308\n").encode())
    _preset("ffd", "Hostile", (_HEADER + "resolution = [65, 65, 65]\npadding = 1e300\n").encode())


def preset_odd_files(work: Path) -> None:
    """A BOM, NUL bytes, an empty file, a folder named like a preset, a duplicate key."""
    for family in ("interpolation", "retime", "ffd"):
        _preset(family, "Hostile", b"\xef\xbb\xbf" + _HEADER.encode())
        _preset(family, "Nul", _HEADER.encode() + b"mode = \"LIN\x00EAR\"\n")
        _preset(family, "Empty", b"")
        _preset(family, "Twice", (_HEADER + 'scope = "OBJECTS"\nscope = "SCENE"\n').encode())
        folder = Path(bpy.utils.extension_path_user("bl_ext.user_default.keyrig", path=f"presets/{family}"))
        (folder / "Folder.toml").mkdir()


def preset_wrong_family(work: Path) -> None:
    """Each family's Hostile preset holds another family's keys."""
    _preset("interpolation", "Hostile", (_HEADER + "factor = 2.0\n").encode())
    _preset("retime", "Hostile", (_HEADER + 'mode = "LINEAR"\n').encode())
    _preset("ffd", "Hostile", (_HEADER + "fps_to = 25.0\n").encode())


FEATURES: dict[str, Callable[[Path], None]] = {
    function.__name__: function for function in (
        keys_0, keys_1, keys_2, keys_100k, nan_value, inf_value, nan_handle, nan_frame, huge_frames,
        huge_values, subframes, duplicate_frames, unsorted_keys, all_interpolations, all_handle_types,
        keyframe_types, locked_curve, muted_curve, hidden_curve, locked_group, muted_group, driver,
        fmodifier_cycles, fmodifier_noise, fmodifier_stepped, discrete_channels, custom_property,
        quaternion_channels, nla_strips, nla_only, nla_tweak, shared_action, shared_mesh, action_slots,
        unassigned_slot, linked_action, linked_object, override, edit_mode, empty_object, camera_object,
        empty_mesh, single_vertex, flat_mesh, nan_vertex, huge_mesh_coordinates, zero_scale, shape_keys,
        vertex_group, cage_deleted, cage_renamed, cage_not_mesh, cage_extra_vertex, cage_lost_vertices,
        cage_nan, cage_flattened, cage_shape_keys, cage_edit_mode, node_group_renamed, node_group_deleted,
        node_group_broken, node_group_foreign, modifier_renamed, second_ffd, cage_selected,
        rigged_mesh_cleared, markers, preview_range, shot_at_1001, frame_end_max, saved_by_blender_4_2, reloaded_file,
        preset_deep, preset_nan, preset_huge, preset_odd_files, preset_wrong_family, wire_bevel, wire_single_point,
        wire_nan_point, wire_cyclic, wire_curve_edit_mode, wire_second, wire_curve_deleted, wire_rest_deleted,
        wire_point_added,
    )
}
