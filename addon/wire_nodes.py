"""The Geometry Nodes group that evaluates KeyRig's wires natively (no Python at evaluation time),
computing what core/wire computes, in world space:

- each wire's driver W is its curve object's evaluated curves, turned into a polyline by Curve to
  Mesh (Blender's evaluated points: a POLY spline's points, a Bézier spline sampled at its
  resolution), and its rest R is the rest object's mesh (``wire_rig``: the same polyline as bound,
  with the same number of points). Both come in through Object Info in their own space (Original)
  and go to world space through their objects' matrices, so a wire whose curve and rest object
  have the same matrix and the same points gives W = R bit for bit;
- the closest rest segment comes from Sample Nearest on R's edges. Each edge carries its
  neighbours on its spline (``keyrig_prev`` and ``keyrig_next``), and the nearest of the three
  wins, the lowest index on a tie: a point nearest a corner is nearest both segments meeting
  there, and core/wire gives it to the lower one;
- every step is a displacement (scale, rotation, translation), so an untouched wire and every
  point beyond the radius move by exactly zero;
- several wires blend as core/wire.blend; a vertex group (Mask) multiplies each falloff, and
  Strength the result, which goes back to the object's space as a direction.

A wire that cannot drive (no curve or rest, not a curve, another number of points than bound)
moves nothing: the geometry passes through unchanged, with KeyRig installed or not.
"""

from __future__ import annotations

import bpy

from .ffd_groups import cached
from .node_builder import Socket, Tree

#: The rest mesh's edge attributes: the previous and next edge on the same spline (the edge
#: itself at an open end).
PREVIOUS = "keyrig_prev"
NEXT = "keyrig_next"

#: Most wires one modifier blends.
MAX_WIRES = 8

#: The modifier group's inputs, by name (the public surface, set through node_inputs); the wire
#: inputs are numbered from 1.
STRENGTH = "Strength"
MASK = "Mask"
LOCALITY = "Locality"
WIRE_INPUTS = ("Wire", "Rest", "Radius", "Scale", "Rotation")


def wire_input(name: str, number: int) -> str:
    """The name of wire `number`'s input `name` (one of WIRE_INPUTS): "Radius 2"."""
    return f"{name} {number}"


def _sample(tree: Tree, geometry: Socket, kind: str, value: Socket, index: Socket,
            domain: str = "EDGE") -> Socket:
    node = tree.node("GeometryNodeSampleIndex", data_type=kind, domain=domain)
    tree.feed(node.inputs["Geometry"], geometry)
    tree.feed(node.inputs["Value"], value)
    tree.feed(node.inputs["Index"], index)
    return node.outputs[0]


def _attribute(tree: Tree, name: str, kind: str = "INT") -> Socket:
    node = tree.node("GeometryNodeInputNamedAttribute", data_type=kind)
    node.inputs["Name"].default_value = name
    return node.outputs["Attribute"]


def _point_on(tree: Tree, start: Socket, end: Socket, fraction: Socket) -> Socket:
    """start + t·(end − start), with the end points themselves at t = 0 and t = 1 (core/wire)."""
    inside = tree.vector_math("MULTIPLY_ADD", tree.vector_math("SUBTRACT", end, start),
                              _as_vector(tree, fraction), start)
    after_start = tree.switch("VECTOR", tree.math("GREATER_THAN", fraction, 0.0), start, inside)
    return tree.switch("VECTOR", tree.math("LESS_THAN", fraction, 1.0), end, after_start)


def _as_vector(tree: Tree, value: Socket) -> Socket:
    node = tree.node("ShaderNodeCombineXYZ")
    for axis in "XYZ":
        tree.feed(node.inputs[axis], value)
    return node.outputs[0]


def _fraction(tree: Tree, position: Socket, start: Socket, end: Socket) -> Socket:
    """The fraction of the segment closest to `position`, clamped to [0, 1] (0 on a point)."""
    along = tree.vector_math("SUBTRACT", end, start)
    raw = tree.math("DIVIDE", tree.dot(tree.vector_math("SUBTRACT", position, start), along),
                    tree.dot(along, along))
    return tree.math("ADD", raw, 0.0, clamp=True)


def _segment_ends(tree: Tree, rest: Socket, index: Socket) -> tuple[Socket, Socket]:
    ends = tree.node("GeometryNodeInputMeshEdgeVertices")
    return (_sample(tree, rest, "FLOAT_VECTOR", ends.outputs["Position 1"], index),
            _sample(tree, rest, "FLOAT_VECTOR", ends.outputs["Position 2"], index))


def _candidate(tree: Tree, rest: Socket, position: Socket, index: Socket) -> tuple[Socket, Socket, Socket]:
    """(index, λ, squared distance) of `position` against one segment of R."""
    start, end = _segment_ends(tree, rest, index)
    fraction = _fraction(tree, position, start, end)
    offset = tree.vector_math("SUBTRACT", position, _point_on(tree, start, end, fraction))
    return index, fraction, tree.dot(offset, offset)


def _either(tree: Tree, first: tuple[Socket, Socket, Socket], second: tuple[Socket, Socket, Socket]) -> Socket:
    """The nearer of two segments where the first's end is the second's start, ties to the lower
    index. Where either's nearest point is the shared corner, its fraction decides (a corner
    nearest both is a tie); only two inner points compare distances. Two distances to nearly the
    same corner differ only to second order, below float32's reach, so comparing them would hand
    points near a corner to the wrong segment."""
    (a, a_fraction, a_distance), (b, b_fraction, b_distance) = first, second
    a_corner = tree.math("SUBTRACT", 1.0, tree.math("LESS_THAN", a_fraction, 1.0))
    b_corner = tree.math("SUBTRACT", 1.0, tree.math("GREATER_THAN", b_fraction, 0.0))
    b_lower = tree.math("LESS_THAN", b, a)
    nearer = tree.math("LESS_THAN", b_distance, a_distance)
    level = tree.math("MULTIPLY", tree.math("COMPARE", b_distance, a_distance, 0.0), b_lower)
    by_distance = tree.math("MAXIMUM", nearer, level)
    # Neither at the corner: by distance; only b at it: a; only a at it: b; both: the lower.
    inner = tree.switch("FLOAT", a_corner, by_distance, 1.0)
    take_b = tree.switch("FLOAT", b_corner, inner, tree.math("MULTIPLY", a_corner, b_lower))
    return tree.switch("INT", take_b, a, b)


def _nearest(tree: Tree, rest: Socket, position: Socket) -> Socket:
    """The index of R's segment closest to `position`, ties to the lowest: the nearest edge Sample
    Nearest finds, weighed against its neighbours on the spline (_either)."""
    found = tree.node("GeometryNodeSampleNearest", domain="EDGE")
    tree.feed(found.inputs["Geometry"], rest)
    tree.feed(found.inputs["Sample Position"], position)
    first = found.outputs["Index"]
    previous, following = (_sample(tree, rest, "INT", _attribute(tree, name), first) for name in (PREVIOUS, NEXT))
    candidates = [_candidate(tree, rest, position, index) for index in (previous, first, following)]
    before = _either(tree, candidates[0], candidates[1])
    after = _either(tree, candidates[1], candidates[2])
    # Only when the found edge beats its previous one is its next one in the running.
    # (Edge indices compare exactly as floats, below 2²⁴.)
    return tree.switch("INT", tree.math("COMPARE", before, first, 0.0), before, after)


def _world(tree: Tree, geometry: Socket, matrix: Socket) -> Socket:
    moved = tree.node("GeometryNodeSetPosition")
    tree.feed(moved.inputs["Geometry"], geometry)
    position = tree.node("GeometryNodeInputPosition").outputs[0]
    tree.feed(moved.inputs["Position"], tree.transform("FunctionNodeTransformPoint", position, matrix))
    return moved.outputs["Geometry"]


def _usable(tree: Tree, driver: Socket, rest: Socket) -> Socket:
    """True when the wire can drive: W has as many points as R, and R at least one segment."""
    driver_size = tree.node("GeometryNodeAttributeDomainSize", component="MESH")
    tree.feed(driver_size.inputs["Geometry"], driver)
    rest_size = tree.node("GeometryNodeAttributeDomainSize", component="MESH")
    tree.feed(rest_size.inputs["Geometry"], rest)
    same = tree.math("COMPARE", driver_size.outputs["Point Count"], rest_size.outputs["Point Count"], 0.0)
    return tree.math("MULTIPLY", same, tree.math("GREATER_THAN", rest_size.outputs["Edge Count"], 0.0))


def _rotated(tree: Tree, v: Socket, rest_along: Socket, driver_along: Socket, share: Socket) -> Socket:
    """core/wire._rotated: (a×v)·sin φ + (a(a·v) − v)·(1 − cos φ), φ = share·θ."""
    rest_unit = tree.vector_math("NORMALIZE", rest_along)
    driver_unit = tree.vector_math("NORMALIZE", driver_along)
    cross = tree.vector_math("CROSS_PRODUCT", rest_unit, driver_unit)
    length = tree.node("ShaderNodeVectorMath", operation="LENGTH")
    tree.feed(length.inputs[0], cross)
    sine = length.outputs["Value"]
    theta = tree.math("ARCTAN2", sine, tree.dot(rest_unit, driver_unit))
    turning = tree.math("GREATER_THAN", sine, 0.0)
    angle = tree.math("MULTIPLY", share, tree.math("MULTIPLY", theta, turning))
    axis = tree.vector_math("NORMALIZE", cross)
    turned = tree.scale(tree.vector_math("CROSS_PRODUCT", axis, v), tree.math("SINE", angle))
    pulled = tree.vector_math("SUBTRACT", tree.scale(axis, tree.dot(axis, v)), v)
    return tree.vector_math("MULTIPLY_ADD", pulled, _as_vector(tree, tree.math("SUBTRACT", 1.0, tree.math("COSINE", angle))),
                            turned)


def displacement_tree() -> bpy.types.NodeTree:
    """One wire's displacement of a world position (a field), core/wire.displacement, and whether
    the wire can drive at all."""

    def build(tag: dict) -> bpy.types.NodeTree:
        tree = Tree("KeyRig Wire Displacement", tag)
        for name, kind in (("Driver", "NodeSocketGeometry"), ("Driver Matrix", "NodeSocketMatrix"),
                           ("Rest", "NodeSocketGeometry"), ("Rest Matrix", "NodeSocketMatrix"),
                           ("Radius", "NodeSocketFloat"), ("Scale", "NodeSocketFloat"),
                           ("Rotation", "NodeSocketFloat"), ("Position", "NodeSocketVector"),
                           ("Weight", "NodeSocketFloat")):
            tree.socket(name, kind)
        tree.socket("Displacement", "NodeSocketVector", "OUTPUT")
        tree.socket("Usable", "NodeSocketBool", "OUTPUT")
        inputs = tree.inputs.outputs
        tree.next_column()
        driver = _world(tree, inputs["Driver"], inputs["Driver Matrix"])
        rest = _world(tree, inputs["Rest"], inputs["Rest Matrix"])
        position = inputs["Position"]
        tree.next_column()
        segment = _nearest(tree, rest, position)
        tree.next_column()
        start, end = _segment_ends(tree, rest, segment)
        fraction = _fraction(tree, position, start, end)
        p_rest = _point_on(tree, start, end, fraction)
        ends = tree.node("GeometryNodeInputMeshEdgeVertices")
        first, second = (_sample(tree, rest, "INT", ends.outputs[name], segment)
                         for name in ("Vertex Index 1", "Vertex Index 2"))
        where = tree.node("GeometryNodeInputPosition").outputs[0]
        driver_start, driver_end = (_sample(tree, driver, "FLOAT_VECTOR", where, index, "POINT")
                                    for index in (first, second))
        p_driver = _point_on(tree, driver_start, driver_end, fraction)
        tree.next_column()
        offset = tree.vector_math("SUBTRACT", position, p_rest)
        length = tree.node("ShaderNodeVectorMath", operation="LENGTH")
        tree.feed(length.inputs[0], offset)
        x = tree.math("MULTIPLY", length.outputs["Value"], tree.math("DIVIDE", 1.0, inputs["Radius"]))
        y = tree.math("MINIMUM", x, 1.0)
        # F = (1 − y²)², 0 from the radius on, and nothing at all for a radius of 0.
        inner = tree.math("SUBTRACT", 1.0, tree.math("MULTIPLY", y, y))
        reach = tree.math("MULTIPLY", inputs["Weight"], tree.math("GREATER_THAN", inputs["Radius"], 0.0))
        f = tree.math("MULTIPLY", tree.math("MULTIPLY", inner, inner), reach)
        grow = tree.math("MULTIPLY", tree.math("SUBTRACT", inputs["Scale"], 1.0), f)
        scaled = tree.scale(offset, tree.math("ADD", grow, 1.0))
        moved = tree.scale(offset, grow)
        tree.next_column()
        turned = _rotated(tree, scaled, tree.vector_math("SUBTRACT", end, start),
                          tree.vector_math("SUBTRACT", driver_end, driver_start),
                          tree.math("MULTIPLY", inputs["Rotation"], f))
        carried = tree.scale(tree.vector_math("SUBTRACT", p_driver, p_rest), f)
        total = tree.vector_math("ADD", tree.vector_math("ADD", moved, turned), carried)
        # Nothing at all where F is 0: a point at infinity (x = ∞) moves by 0, not by ∞ · 0.
        total = tree.switch("VECTOR", tree.math("GREATER_THAN", f, 0.0), (0.0, 0.0, 0.0), total)
        tree.next_column()
        outputs = tree.output_node()
        tree.feed(outputs.inputs["Displacement"], total)
        tree.feed(outputs.inputs["Usable"], _usable(tree, driver, rest))
        return tree.tree

    return cached({"kind": "wire displacement"}, build)


def _blend(tree: Tree, moves: list[Socket], locality: Socket) -> Socket:
    """core/wire.blend: Σ Δᵢ·|Δᵢ|^m / Σ |Δᵢ|^m, 0 where no wire moves the point."""
    shares = []
    for move in moves:
        length = tree.node("ShaderNodeVectorMath", operation="LENGTH")
        tree.feed(length.inputs[0], move)
        size = length.outputs["Value"]
        shares.append(tree.math("MULTIPLY", tree.math("POWER", size, locality), tree.math("GREATER_THAN", size, 0.0)))
    total = shares[0]
    for share in shares[1:]:
        total = tree.math("ADD", total, share)
    blended = tree.scale(moves[0], shares[0])
    for move, share in zip(moves[1:], shares[1:]):
        blended = tree.vector_math("MULTIPLY_ADD", move, _as_vector(tree, share), blended)
    return tree.scale(blended, tree.math("DIVIDE", 1.0, total))


def modifier_tree(wires: int) -> bpy.types.NodeTree:
    """The modifier's node group for `wires` wires (1 to MAX_WIRES), built on first use and reused
    after (found by its tag)."""
    count = int(wires)

    def build(tag: dict) -> bpy.types.NodeTree:
        tree = Tree("KeyRig Wire" if count == 1 else f"KeyRig Wire ×{count}", tag)
        tree.tree.is_modifier = True
        tree.socket("Geometry", "NodeSocketGeometry")
        tree.socket(STRENGTH, "NodeSocketFloat", default_value=1.0, min_value=0.0, max_value=1.0,
                    subtype="FACTOR", description="How much of the deformation to apply")
        tree.socket(MASK, "NodeSocketFloat", default_value=1.0, min_value=0.0, max_value=1.0,
                    subtype="FACTOR",
                    description="Per-vertex weight of every wire's falloff: pick a vertex group "
                    "with the attribute toggle")
        if count > 1:
            tree.socket(LOCALITY, "NodeSocketFloat", default_value=1.0, min_value=0.0, max_value=10.0,
                        description="How wires meeting share a point: each wire's displacement "
                        "weighs as its length to this power (0: an even average; higher: the "
                        "wire that moves the point most wins)")
        for number in range(1, count + 1):
            tree.socket(wire_input("Wire", number), "NodeSocketObject",
                        description="The driver: a curve object, edited, keyed, hooked or "
                        "parented as you like")
            tree.socket(wire_input("Rest", number), "NodeSocketObject", hide_in_modifier=True,
                        description="The wire's rest shape, a mesh KeyRig makes when binding")
            tree.socket(wire_input("Radius", number), "NodeSocketFloat", default_value=1.0,
                        min_value=0.0, subtype="DISTANCE",
                        description="How far from the wire points are moved, in world units: "
                        "the falloff (1 − x²)² reaches 0 there")
            tree.socket(wire_input("Scale", number), "NodeSocketFloat", default_value=1.0,
                        description="Scales points about the wire, by the falloff (1: none)")
            tree.socket(wire_input("Rotation", number), "NodeSocketFloat", default_value=1.0,
                        min_value=0.0, max_value=1.0, subtype="FACTOR",
                        description="How much points turn with the wire's bends")
        tree.socket("Geometry", "NodeSocketGeometry", "OUTPUT")
        inputs = tree.inputs.outputs
        tree.next_column()

        # The object's own matrix, from the first wire's: world = Original · Relative⁻¹.
        located = tree.node("GeometryNodeObjectInfo", transform_space="ORIGINAL")
        tree.feed(located.inputs["Object"], inputs[wire_input("Wire", 1)])
        related = tree.node("GeometryNodeObjectInfo", transform_space="RELATIVE")
        tree.feed(related.inputs["Object"], inputs[wire_input("Wire", 1)])
        inverse = tree.node("FunctionNodeInvertMatrix")
        tree.feed(inverse.inputs[0], related.outputs["Transform"])
        to_world = tree.node("FunctionNodeMatrixMultiply")
        tree.feed(to_world.inputs[0], located.outputs["Transform"])
        tree.feed(to_world.inputs[1], inverse.outputs["Matrix"])
        to_object = tree.node("FunctionNodeInvertMatrix")
        tree.feed(to_object.inputs[0], to_world.outputs[0])
        position = tree.node("GeometryNodeInputPosition").outputs[0]
        world = tree.transform("FunctionNodeTransformPoint", position, to_world.outputs[0])
        tree.next_column()

        moves, usable = [], None
        for number in range(1, count + 1):
            sources = {}
            for role in ("Wire", "Rest"):
                info = tree.node("GeometryNodeObjectInfo", transform_space="ORIGINAL")
                tree.feed(info.inputs["Object"], inputs[wire_input(role, number)])
                sources[role] = info
            polyline = tree.node("GeometryNodeCurveToMesh")
            tree.feed(polyline.inputs["Curve"], sources["Wire"].outputs["Geometry"])
            node = tree.group(displacement_tree())
            tree.feed(node.inputs["Driver"], polyline.outputs["Mesh"])
            tree.feed(node.inputs["Driver Matrix"], sources["Wire"].outputs["Transform"])
            tree.feed(node.inputs["Rest"], sources["Rest"].outputs["Geometry"])
            tree.feed(node.inputs["Rest Matrix"], sources["Rest"].outputs["Transform"])
            for name in ("Radius", "Scale", "Rotation"):
                tree.feed(node.inputs[name], inputs[wire_input(name, number)])
            tree.feed(node.inputs["Position"], world)
            tree.feed(node.inputs["Weight"], inputs[MASK])
            moves.append(tree.switch("VECTOR", node.outputs["Usable"], (0.0, 0.0, 0.0), node.outputs["Displacement"]))
            usable = node.outputs["Usable"] if usable is None else tree.math("MAXIMUM", usable, node.outputs["Usable"])
        tree.next_column()
        total = moves[0] if count == 1 else _blend(tree, moves, inputs[LOCALITY])
        local = tree.transform("FunctionNodeTransformDirection", total, to_object.outputs["Matrix"])
        move = tree.node("GeometryNodeSetPosition")
        tree.feed(move.inputs["Geometry"], inputs["Geometry"])
        tree.feed(move.inputs["Offset"], tree.scale(local, inputs[STRENGTH]))
        tree.next_column()
        keep = tree.switch("GEOMETRY", usable, inputs["Geometry"], move.outputs["Geometry"])
        tree.feed(tree.output_node().inputs["Geometry"], keep)
        return tree.tree

    return cached({"kind": "wire", "wires": count}, build)
