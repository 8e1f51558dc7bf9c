"""The Geometry Nodes group that evaluates KeyRig's wires natively (no Python at evaluation time),
computing what core/wire computes, in world space:

- each wire's driver W is its curve object's evaluated curves, turned into a polyline by Curve to
  Mesh (Blender's evaluated points: a POLY spline's points, a Bézier spline sampled at its
  resolution), and its rest R is the rest object's mesh (``wire_rig``: the same polyline as bound,
  with the same number of points). Both come in through Object Info in their own space (Original)
  and go to world space through their objects' matrices, so a wire whose curve and rest object
  have the same matrix and the same points gives W = R bit for bit;
- the closest rest segment comes from Sample Nearest on R's edges. Each edge carries its
  neighbours on its spline (``keyrig_prev`` and ``keyrig_next``): a point nearest a corner is
  nearest both segments meeting there, and core/wire gives it to the lower one (``_nearest``);
- whatever depends on the segment alone (its ends, the driver's ends, the rotation's axis and
  angle) is computed once per segment and gathered per point (``_Segments``);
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


class _Segments:
    """Per-segment values of R (and of W on the same segment), each gathered at a segment index
    for every point: a Sample Index over R's edges of a field evaluated once per edge, so whatever
    depends on the segment alone costs one gather per point. A gather costs as much as several
    vector operations, so values travel packed: both neighbours in one vector, the rotation as
    a ⋅ θ, and the translation at either end as W − R there."""

    def __init__(self, tree: Tree, rest: Socket, driver: Socket) -> None:
        self.tree, self.rest = tree, rest
        ends = tree.node("GeometryNodeInputMeshEdgeVertices")
        where = tree.node("GeometryNodeInputPosition").outputs[0]
        start, end = ends.outputs["Position 1"], ends.outputs["Position 2"]
        driver_start, driver_end = (_sample(tree, driver, "FLOAT_VECTOR", where, ends.outputs[socket], "POINT")
                                    for socket in ("Vertex Index 1", "Vertex Index 2"))
        neighbours = tree.node("ShaderNodeCombineXYZ")
        tree.feed(neighbours.inputs["X"], _attribute(tree, PREVIOUS))
        tree.feed(neighbours.inputs["Y"], _attribute(tree, NEXT))
        self.fields = {
            "start": start, "end": end, "neighbours": neighbours.outputs[0],
            "carried at start": tree.vector_math("SUBTRACT", driver_start, start),
            "carried at end": tree.vector_math("SUBTRACT", driver_end, end),
            "turn": _turn(tree, tree.vector_math("SUBTRACT", end, start),
                          tree.vector_math("SUBTRACT", driver_end, driver_start)),
        }

    def at(self, name: str, index: Socket) -> Socket:
        return _sample(self.tree, self.rest, "FLOAT_VECTOR", self.fields[name], index)

    def neighbours(self, index: Socket) -> tuple[Socket, Socket]:
        """(previous, next) segment of the one at `index` (edge indices are exact as floats)."""
        split = self.tree.node("ShaderNodeSeparateXYZ")
        self.tree.feed(split.inputs[0], self.at("neighbours", index))
        return split.outputs["X"], split.outputs["Y"]


def _turn(tree: Tree, rest_along: Socket, driver_along: Socket) -> Socket:
    """a·θ: the minimal rotation taking the rest direction to the driver's as a rotation vector,
    0 when they are parallel (core/wire._rotated)."""
    rest_unit = tree.vector_math("NORMALIZE", rest_along)
    driver_unit = tree.vector_math("NORMALIZE", driver_along)
    cross = tree.vector_math("CROSS_PRODUCT", rest_unit, driver_unit)
    length = tree.node("ShaderNodeVectorMath", operation="LENGTH")
    tree.feed(length.inputs[0], cross)
    sine = length.outputs["Value"]
    theta = tree.math("ARCTAN2", sine, tree.dot(rest_unit, driver_unit))
    return tree.scale(tree.vector_math("NORMALIZE", cross), tree.math("MULTIPLY", theta, tree.math("GREATER_THAN", sine, 0.0)))


def _fraction(tree: Tree, position: Socket, start: Socket, end: Socket) -> Socket:
    """The fraction of the segment closest to `position`, clamped to [0, 1] (0 on a point)."""
    along = tree.vector_math("SUBTRACT", end, start)
    raw = tree.math("DIVIDE", tree.dot(tree.vector_math("SUBTRACT", position, start), along),
                    tree.dot(along, along))
    return tree.math("ADD", raw, 0.0, clamp=True)


def _nearest(tree: Tree, segments: _Segments, position: Socket) -> tuple[Socket, Socket, Socket, Socket]:
    """(k, λ, R_k, R_k'): R's segment closest to `position` (ties to the lowest index), the
    fraction on it and its ends.

    Sample Nearest finds the nearest edge, whose nearest point is the true one but where it is a
    corner, which is also the end of a neighbour on the spline. There the neighbour's fraction
    decides, not distances (two distances to nearly the same corner differ only to second order,
    below float32's reach): a neighbour whose nearest point is that corner too ties, and the lower
    index takes it; one whose nearest point is inside it is nearer, and takes it."""
    found = tree.node("GeometryNodeSampleNearest", domain="EDGE")
    tree.feed(found.inputs["Geometry"], segments.rest)
    tree.feed(found.inputs["Sample Position"], position)
    first = found.outputs["Index"]
    start, end = segments.at("start", first), segments.at("end", first)
    fraction = _fraction(tree, position, start, end)
    previous, following = segments.neighbours(first)
    at_start = tree.math("SUBTRACT", 1.0, tree.math("GREATER_THAN", fraction, 0.0))
    at_end = tree.math("SUBTRACT", 1.0, tree.math("LESS_THAN", fraction, 1.0))
    other = tree.switch("INT", at_start, tree.switch("INT", at_end, first, following), previous)
    other_start, other_end = segments.at("start", other), segments.at("end", other)
    other_fraction = _fraction(tree, position, other_start, other_end)
    # The neighbour's nearest point is the shared corner: its end (a previous one), its start (a next one).
    other_at_end = tree.math("SUBTRACT", 1.0, tree.math("LESS_THAN", other_fraction, 1.0))
    other_at_start = tree.math("SUBTRACT", 1.0, tree.math("GREATER_THAN", other_fraction, 0.0))
    other_cornered = tree.switch("FLOAT", at_start, other_at_start, other_at_end)
    take = tree.switch("FLOAT", other_cornered, 1.0, tree.math("LESS_THAN", other, first))
    return (tree.switch("INT", take, first, other), tree.switch("FLOAT", take, fraction, other_fraction),
            tree.switch("VECTOR", take, start, other_start), tree.switch("VECTOR", take, end, other_end))


def _reach(tree: Tree, rest: Socket, position: Socket, radius: Socket) -> Socket:
    """Whether `position` may be within the radius of R: nearer than it to R's bounding box (with
    a margin for rounding). Points beyond move by exactly 0, so the modifier leaves them out."""
    bounds = tree.node("GeometryNodeBoundBox")
    tree.feed(bounds.inputs["Geometry"], rest)
    inside = tree.vector_math("MAXIMUM", tree.vector_math("MINIMUM", position, bounds.outputs["Max"]),
                              bounds.outputs["Min"])
    gap = tree.node("ShaderNodeVectorMath", operation="LENGTH")
    tree.feed(gap.inputs[0], tree.vector_math("SUBTRACT", position, inside))
    return tree.math("LESS_THAN", gap.outputs["Value"], tree.math("MULTIPLY", radius, 1.0 + 1e-4))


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
        tree.socket("Reach", "NodeSocketBool", "OUTPUT")
        inputs = tree.inputs.outputs
        tree.next_column()
        driver = _world(tree, inputs["Driver"], inputs["Driver Matrix"])
        rest = _world(tree, inputs["Rest"], inputs["Rest Matrix"])
        position = inputs["Position"]
        segments = _Segments(tree, rest, driver)
        tree.next_column()
        segment, fraction, start, end = _nearest(tree, segments, position)
        tree.next_column()
        p_rest = _point_on(tree, start, end, fraction)
        carried = _point_on(tree, segments.at("carried at start", segment), segments.at("carried at end", segment),
                            fraction)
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
        # Rotation: (a×v)·sin φ + (a(a·v) − v)·(1 − cos φ), φ = ρ·F·θ (core/wire._rotated).
        turn = segments.at("turn", segment)
        size = tree.node("ShaderNodeVectorMath", operation="LENGTH")
        tree.feed(size.inputs[0], turn)
        axis = tree.vector_math("NORMALIZE", turn)
        angle = tree.math("MULTIPLY", tree.math("MULTIPLY", inputs["Rotation"], f), size.outputs["Value"])
        turned = tree.scale(tree.vector_math("CROSS_PRODUCT", axis, scaled), tree.math("SINE", angle))
        pulled = tree.vector_math("SUBTRACT", tree.scale(axis, tree.dot(axis, scaled)), scaled)
        turned = tree.vector_math("MULTIPLY_ADD", pulled,
                                  _as_vector(tree, tree.math("SUBTRACT", 1.0, tree.math("COSINE", angle))), turned)
        carried = tree.scale(carried, f)
        total = tree.vector_math("ADD", tree.vector_math("ADD", moved, turned), carried)
        # Nothing at all where F is 0: a point at infinity (x = ∞) moves by 0, not by ∞ · 0.
        total = tree.switch("VECTOR", tree.math("GREATER_THAN", f, 0.0), (0.0, 0.0, 0.0), total)
        tree.next_column()
        outputs = tree.output_node()
        tree.feed(outputs.inputs["Displacement"], total)
        usable = _usable(tree, driver, rest)
        tree.feed(outputs.inputs["Usable"], usable)
        reach = tree.math("MULTIPLY", _reach(tree, rest, position, inputs["Radius"]), usable)
        tree.feed(outputs.inputs["Reach"], reach)
        return tree.tree

    return cached({"kind": "wire displacement"}, build)


def _blend(tree: Tree, moves: list[Socket], locality: Socket) -> Socket:
    """core/wire.blend: Σ Δᵢ·|Δᵢ|^m / Σ |Δᵢ|^m, 0 where no wire moves the point."""
    shares = []
    for move in moves:
        length = tree.node("ShaderNodeVectorMath", operation="LENGTH")
        tree.feed(length.inputs[0], move)
        size = length.outputs["Value"]
        # |Δ|^1 is |Δ| itself: the default locality skips the power (a Switch on one value
        # evaluates only the branch it passes on).
        powered = tree.switch("FLOAT", tree.math("COMPARE", locality, 1.0, 0.0), tree.math("POWER", size, locality), size)
        shares.append(tree.math("MULTIPLY", powered, tree.math("GREATER_THAN", size, 0.0)))
    total = shares[0]
    for share in shares[1:]:
        total = tree.math("ADD", total, share)
    blended = tree.scale(moves[0], shares[0])
    for move, share in zip(moves[1:], shares[1:]):
        blended = tree.vector_math("MULTIPLY_ADD", move, _as_vector(tree, share), blended)
    return tree.scale(blended, tree.math("DIVIDE", 1.0, total))


def _stored(number: int) -> str:
    """The hidden attribute wire `number`'s displacement is kept in while several blend."""
    return f".keyrig_wire_{number}"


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

        moves, usable, reach = [], None, None
        geometry = inputs["Geometry"]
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
            move = tree.switch("VECTOR", node.outputs["Usable"], (0.0, 0.0, 0.0), node.outputs["Displacement"])
            if count > 1:
                # Each wire computed only where it reaches, kept in a hidden attribute (0 elsewhere).
                stored = tree.node("GeometryNodeStoreNamedAttribute", data_type="FLOAT_VECTOR", domain="POINT")
                tree.feed(stored.inputs["Geometry"], geometry)
                tree.feed(stored.inputs["Selection"], node.outputs["Reach"])
                stored.inputs["Name"].default_value = _stored(number)
                tree.feed(stored.inputs["Value"], move)
                geometry = stored.outputs["Geometry"]
                move = _attribute(tree, _stored(number), "FLOAT_VECTOR")
            moves.append(move)
            usable = node.outputs["Usable"] if usable is None else tree.math("MAXIMUM", usable, node.outputs["Usable"])
            reach = node.outputs["Reach"] if reach is None else tree.math("MAXIMUM", reach, node.outputs["Reach"])
        tree.next_column()
        total = moves[0] if count == 1 else _blend(tree, moves, inputs[LOCALITY])
        local = tree.transform("FunctionNodeTransformDirection", total, to_object.outputs["Matrix"])
        move = tree.node("GeometryNodeSetPosition")
        tree.feed(move.inputs["Geometry"], geometry)
        # Only points some wire may reach are computed at all: the others would move by 0.
        tree.feed(move.inputs["Selection"], reach)
        tree.feed(move.inputs["Offset"], tree.scale(local, inputs[STRENGTH]))
        deformed = move.outputs["Geometry"]
        for number in range(1, count + 1) if count > 1 else ():  # a single wire stores nothing
            removed = tree.node("GeometryNodeRemoveAttribute")
            tree.feed(removed.inputs["Geometry"], deformed)
            removed.inputs["Name"].default_value = _stored(number)
            deformed = removed.outputs["Geometry"]
        tree.next_column()
        keep = tree.switch("GEOMETRY", usable, inputs["Geometry"], deformed)
        tree.feed(tree.output_node().inputs["Geometry"], keep)
        return tree.tree

    return cached({"kind": "wire", "wires": count}, build)
