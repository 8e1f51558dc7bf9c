"""A wire rig in Blender's data: a target object, its "KeyRig Wire" modifier, and per wire a curve
object (the driver W) and its rest object (R).

The rest is a mesh object, "<curve> Rest", hidden: the curve's evaluated polyline as it was bound
(Blender's Curve data has no attributes to keep it on, in any supported version; Maya calls the
same thing the base wire). Binding makes it the curve's sibling, with the curve's parent and the
curve's own transform values, so the two have the same matrix and an untouched wire is exactly the
identity. Whatever moves the curve but not its rest deforms: editing or keying its points, hooks,
moving or keying the curve object, parenting it to a bone. Whatever moves both together (their
common parent, a head bone say) does not. Parent the rest where the wire's rest should ride.

Each rest edge carries its neighbours on the spline (wire_nodes.PREVIOUS, NEXT). One modifier
blends up to wire_nodes.MAX_WIRES wires; its group is rebuilt for the new count when one is added
or removed, the other wires' inputs kept.

This module only moves data; the maths is core/wire's, evaluated natively by wire_nodes.
"""

from __future__ import annotations

from dataclasses import dataclass

import bpy
import numpy as np

from . import ffd_geometry, ffd_groups, node_inputs, wire_nodes
from .node_builder import Tree

MODIFIER_NAME = "KeyRig Wire"
REST_SUFFIX = " Rest"

#: The object channels a rest copies from its curve, so that both compute the same matrix.
_TRANSFORM = ("location", "rotation_mode", "rotation_euler", "rotation_quaternion", "rotation_axis_angle",
              "scale", "delta_location", "delta_rotation_euler", "delta_rotation_quaternion", "delta_scale")


def tag_of(tree: bpy.types.NodeTree | None) -> dict | None:
    tag = ffd_groups.tag_of(tree)
    return tag if tag is not None and tag.get("kind") == "wire" else None


def is_wire(modifier: bpy.types.Modifier) -> bool:
    """Whether a modifier is a KeyRig Wire: a Geometry Nodes modifier running KeyRig's wire group
    (known by its tag and inputs, whatever it is called)."""
    if modifier.type != "NODES":
        return False
    tag = tag_of(modifier.node_group)
    if tag is None or not isinstance(tag.get("wires"), int):
        return False
    wanted = {wire_nodes.wire_input(name, number) for name in wire_nodes.WIRE_INPUTS
              for number in range(1, tag["wires"] + 1)}
    return wanted <= set(node_inputs.identifiers(modifier.node_group))


def wire_modifiers(obj: bpy.types.Object) -> list[bpy.types.Modifier]:
    return [modifier for modifier in obj.modifiers if is_wire(modifier)]


def find_modifier(obj: bpy.types.Object, name: str = "") -> bpy.types.Modifier | None:
    """The KeyRig Wire modifier called `name`, or (no name) the active one if it is one, else the
    first."""
    modifiers = wire_modifiers(obj)
    if name:
        return next((modifier for modifier in modifiers if modifier.name == name), None)
    active = obj.modifiers.active
    if active is not None and is_wire(active):
        return active
    return modifiers[0] if modifiers else None


@dataclass
class Binding:
    """One wire of a modifier, as its inputs hold it."""

    curve: bpy.types.Object | None
    rest: bpy.types.Object | None
    radius: float
    scale: float = 1.0
    rotation: float = 1.0


def bindings(modifier: bpy.types.Modifier) -> list[Binding]:
    ids = node_inputs.identifiers(modifier.node_group)
    found = []
    for number in range(1, tag_of(modifier.node_group)["wires"] + 1):
        values = [node_inputs.value(modifier, ids[wire_nodes.wire_input(name, number)])
                  for name in wire_nodes.WIRE_INPUTS]
        found.append(Binding(*values))
    return found


def locality(modifier: bpy.types.Modifier) -> float:
    ids = node_inputs.identifiers(modifier.node_group)
    return node_inputs.value(modifier, ids[wire_nodes.LOCALITY]) if wire_nodes.LOCALITY in ids else 1.0


def vertex_group(modifier: bpy.types.Modifier) -> str:
    return node_inputs.attribute(modifier, node_inputs.identifiers(modifier.node_group)[wire_nodes.MASK])


def wires_of_curve(curve: bpy.types.Object) -> list[tuple[bpy.types.Object, bpy.types.Modifier, int]]:
    """Every (object, modifier, wire number) driven by `curve`."""
    return [(obj, modifier, number) for obj in bpy.data.objects for modifier in wire_modifiers(obj)
            for number, binding in enumerate(bindings(modifier), 1) if binding.curve == curve]


def rests() -> set[bpy.types.Object]:
    """Every object some KeyRig Wire uses as a rest."""
    return {binding.rest for obj in bpy.data.objects for modifier in wire_modifiers(obj)
            for binding in bindings(modifier)} - {None}


# --- the rest: the curve's polyline, read the way the modifier reads it ------------------------


def _reader_tree() -> bpy.types.NodeTree:
    """Object Info (Original) → Curve to Mesh: the modifier's own reading of a driver."""

    def build(tag: dict) -> bpy.types.NodeTree:
        tree = Tree("KeyRig Wire Reader", tag)
        tree.tree.is_modifier = True
        tree.socket("Geometry", "NodeSocketGeometry")
        tree.socket("Curve", "NodeSocketObject")
        tree.socket("Geometry", "NodeSocketGeometry", "OUTPUT")
        tree.next_column()
        info = tree.node("GeometryNodeObjectInfo", transform_space="ORIGINAL")
        tree.feed(info.inputs["Object"], tree.inputs.outputs["Curve"])
        polyline = tree.node("GeometryNodeCurveToMesh")
        tree.feed(polyline.inputs["Curve"], info.outputs["Geometry"])
        tree.next_column()
        tree.feed(tree.output_node().inputs["Geometry"], polyline.outputs["Mesh"])
        return tree.tree

    return ffd_groups.cached({"kind": "wire reader"}, build)


def read_polyline(context: bpy.types.Context, curve: bpy.types.Object) -> bpy.types.Mesh:
    """A new mesh: `curve`'s evaluated polyline in its own space, exactly as the modifier reads it
    (through a temporary Geometry Nodes modifier), with each edge's neighbours stored."""
    reader = bpy.data.objects.new("KeyRig Wire Reader", bpy.data.meshes.new("KeyRig Wire Reader"))
    context.scene.collection.objects.link(reader)
    tree = _reader_tree()
    try:
        modifier = reader.modifiers.new("Reader", "NODES")
        modifier.node_group = tree
        node_inputs.set_value(modifier, node_inputs.identifiers(modifier.node_group)["Curve"], curve)
        depsgraph = context.evaluated_depsgraph_get()
        depsgraph.update()
        mesh = bpy.data.meshes.new_from_object(reader.evaluated_get(depsgraph))
    finally:
        empty = reader.data
        bpy.data.objects.remove(reader)
        bpy.data.meshes.remove(empty)
        if tree.users == 0:  # built for this reading only: a refusal must leave nothing behind
            bpy.data.node_groups.remove(tree)
    _store_neighbours(mesh)
    return mesh


def _store_neighbours(mesh: bpy.types.Mesh) -> None:
    edges = ffd_geometry.read_vectors(mesh.edges, "vertices", len(mesh.edges), 2).astype(np.int64)
    ending = {int(end): index for index, end in enumerate(edges[:, 1])}
    starting = {int(start): index for index, start in enumerate(edges[:, 0])}
    own = range(len(edges))
    previous = np.array([ending.get(int(start), index) for index, start in zip(own, edges[:, 0])], np.int32)
    following = np.array([starting.get(int(end), index) for index, end in zip(own, edges[:, 1])], np.int32)
    for name, values in ((wire_nodes.PREVIOUS, previous), (wire_nodes.NEXT, following)):
        mesh.attributes.new(name, "INT", "EDGE").data.foreach_set("value", values)


def polyline_points(mesh: bpy.types.Mesh) -> np.ndarray:
    return ffd_geometry.read_vectors(mesh.vertices, "co", len(mesh.vertices))


def match_transform(rest: bpy.types.Object, curve: bpy.types.Object) -> None:
    """Give `rest` the curve's parent and transform values, so both have the same matrix."""
    rest.parent = curve.parent
    rest.parent_type = curve.parent_type
    rest.parent_bone = curve.parent_bone
    rest.matrix_parent_inverse = curve.matrix_parent_inverse.copy()
    for name in _TRANSFORM:
        value = getattr(curve, name)
        setattr(rest, name, value if isinstance(value, str) else tuple(value))


def new_rest(context: bpy.types.Context, curve: bpy.types.Object, mesh: bpy.types.Mesh) -> bpy.types.Object:
    """The rest object of `curve` as it is now, its `mesh` read_polyline's reading of it: beside the
    curve in its collections, and hidden."""
    mesh.name = curve.name + REST_SUFFIX
    rest = bpy.data.objects.new(curve.name + REST_SUFFIX, mesh)
    for collection in curve.users_collection or (context.scene.collection,):
        collection.objects.link(rest)
    match_transform(rest, curve)
    rest.display_type = "WIRE"
    rest.hide_render = True
    rest.hide_viewport = True
    return rest


def rebind(rest: bpy.types.Object, curve: bpy.types.Object, mesh: bpy.types.Mesh) -> None:
    """Make `rest` the curve's shape and place as they are now (Reset), `mesh` read_polyline's
    reading of the curve."""
    old = rest.data
    mesh.name = old.name
    rest.data = mesh
    if old.users == 0:
        bpy.data.meshes.remove(old)
    match_transform(rest, curve)


# --- the modifier --------------------------------------------------------------------------


def write(modifier: bpy.types.Modifier, wires: list[Binding], blend: float) -> None:
    """Give the modifier the group for len(wires) wires and set every wire's inputs, keeping
    Strength and the vertex group."""
    kept = {name: entry for name, entry in node_inputs.snapshot(modifier).items()
            if name in (wire_nodes.STRENGTH, wire_nodes.MASK)} if modifier.node_group else {}
    old = modifier.node_group
    modifier.node_group = wire_nodes.modifier_tree(len(wires))
    release_tree(old)
    node_inputs.restore(modifier, kept)
    ids = node_inputs.identifiers(modifier.node_group)
    for number, binding in enumerate(wires, 1):
        for name in wire_nodes.WIRE_INPUTS:
            stored = getattr(binding, name.lower()) if name != "Wire" else binding.curve
            node_inputs.set_value(modifier, ids[wire_nodes.wire_input(name, number)],
                                  stored if name in ("Wire", "Rest") else float(stored))
    if wire_nodes.LOCALITY in ids:
        node_inputs.set_value(modifier, ids[wire_nodes.LOCALITY], float(blend))


def release_tree(tree: bpy.types.NodeTree | None) -> None:
    """Remove a KeyRig wire group nothing uses any more (the groups it nests stay, shared)."""
    if tree is not None and tag_of(tree) is not None and tree.users == 0:
        bpy.data.node_groups.remove(tree)


def add_modifier(target: bpy.types.Object) -> bpy.types.Modifier:
    """A new "KeyRig Wire" modifier at the end of `target`'s stack (after its Armature, say)."""
    modifier = target.modifiers.new(MODIFIER_NAME, "NODES")
    target.modifiers.active = modifier
    return modifier


def set_vertex_group(modifier: bpy.types.Modifier, name: str) -> None:
    node_inputs.use_attribute(modifier, node_inputs.identifiers(modifier.node_group)[wire_nodes.MASK], name)


def remove_rest(rest: bpy.types.Object | None) -> None:
    """Delete a rest object no wire uses any more."""
    if rest is None or rest in rests():
        return
    mesh = rest.data
    bpy.data.objects.remove(rest)
    if mesh is not None and mesh.users == 0:
        bpy.data.meshes.remove(mesh)
