"""The Geometry Nodes group that evaluates KeyRig's FFD natively (no Python at evaluation time).

The tree computes the same sum as core/ffd.deform, P + Σ_ijk B_i(s)·B_j(t)·B_k(u)·(P_ijk − rest_ijk),
in the cage's space, as Blender's Lattice modifier works in the lattice's:

- the cage's evaluated mesh (its shape keys, hooks and Armature modifier included) comes in
  through Object Info in its own space (Original), and each control point's displacement
  P_ijk − rest_ijk (taken into the object's space once per point) is one Sample Index on it with a
  constant index, of the field
  position − ``keyrig_rest`` (the cage's rest positions, stored on the cage). A constant index
  makes Sample Index output a single value, so each displacement is computed once, not once per
  vertex;
- the frame inputs P0, S, T, U are in the cage's space too. A second Object Info (Relative) gives
  M, the cage's space in the object's, so moving, turning or parenting either object moves the
  box with the cage. The frame and the displacements are taken into the object's space once
  (M·P0, M·S, ..., M·d_ijk);
- (s, t, u) come from the inverse frame, s = (P − P0)·(T×U)/det and so on, computed once;
- the sum runs as three successive contractions, Σ_k B_k(u)·Σ_j B_j(t)·Σ_i B_i(s)·d_ijk, the
  smallest number of multiply-adds.

The tree is built from nested groups, because every edit of a node tree from Python costs time in
proportion to the nodes already in it (BLENDER-FACTS: a flat tree for 10³ points took minutes):

    KeyRig FFD <basis> <l>×<m>×<n>     the modifier's group: frame, weights, n+1 layers, strength
      KeyRig FFD Layer <l+1>×<m+1>     Σ_j B_j(t)·row_j, for any k: its indices are inputs
        KeyRig FFD Row <l+1>           Σ_i B_i(s)·d_ijk, for any (j, k)
      KeyRig FFD Sum <c>               Σ_c W_c·V_c (the last contraction, and inside layers)
      KeyRig FFD <basis> Weights <l>   the basis functions of one axis, as vectors (w, w, w)

Each group is found again by the tag it carries and reused while it is sound (``ffd_groups``), so
objects with the same degrees and basis share one modifier group.

Outside the box, as core/ffd's ``outside``: Extrapolate continues the Bernstein polynomials;
Limit to Cage leaves points outside alone (Falloff 0, UNTOUCHED) or fades them out over the Falloff
distance (FALLOFF), with the weights continued linearly past the faces.

The modifier's group passes the geometry through unchanged whenever the cage cannot drive it (no
cage, not a mesh, another number of points, no rest positions): without that check a curve's or a
broken cage's points would be read as displacements from 0, with KeyRig installed or not.
Weights are vectors so that each is converted from a float once, not at every multiply-add.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from math import comb

import bpy

from .core import ffd
from .ffd_groups import cached
from .node_builder import Socket, Tree

#: The cage's attribute holding each control point's rest position.
REST_ATTRIBUTE = "keyrig_rest"

#: The modifier group's inputs, by name (the public surface: scripts set them on the modifier
#: under each input's identifier; node_inputs does it on every Blender).
CAGE = "Cage"
STRENGTH = "Strength"
MASK = "Mask"
EXTRAPOLATE = "Extrapolate"
LIMIT = "Limit to Cage"
FALLOFF = "Falloff"
ORIGIN = "Origin"
AXES = ("Axis S", "Axis T", "Axis U")

# --- the per-axis weights ---------------------------------------------------------------------


def _weights_tree(basis_name: str, degree: int, continued: bool = False) -> bpy.types.NodeTree:
    """Outputs W0..Wl, the axis' basis functions at "Parameter", each as a vector (w, w, w);
    `continued` adds the input "Past", l·(s − clamp(s)), and continues the weights linearly past
    the box by it (core/ffd._extend; give it the clamped parameter)."""
    if basis_name == "BSPLINE" and degree + 1 < 4:
        basis_name = "BERNSTEIN"  # as core/ffd: below four points the B-spline is Bernstein
    if basis_name != "BERNSTEIN" and degree == 0:
        basis_name = "BERNSTEIN"
    continued = continued and degree > 0

    def build(tag: dict) -> bpy.types.NodeTree:
        label = basis_name.title().replace("Bspline", "B-spline")
        tree = Tree(f"KeyRig FFD {label} {'Continued ' if continued else ''}Weights {degree}", tag)
        tree.socket("Parameter", "NodeSocketFloat")
        if continued:
            tree.socket("Past", "NodeSocketFloat")
        for index in range(degree + 1):
            tree.socket(f"W{index}", "NodeSocketVector", "OUTPUT")
        parameter = tree.inputs.outputs["Parameter"]
        tree.next_column()
        scalars = {
            "BERNSTEIN": _bernstein_weights,
            "LINEAR": _linear_weights,
            "BSPLINE": _bspline_weights,
        }[basis_name](tree, parameter, degree)
        if continued:
            _extend(tree, scalars, tree.inputs.outputs["Past"])
        tree.next_column()
        output = tree.output_node()
        for index, weight in enumerate(scalars):
            if isinstance(weight, float):
                output.inputs[index].default_value = (weight,) * 3
                continue
            combine = tree.node("ShaderNodeCombineXYZ")
            for axis in range(3):
                tree.feed(combine.inputs[axis], weight)
            tree.feed(output.inputs[index], combine.outputs[0])
        return tree.tree

    tag = {"kind": "weights", "basis": basis_name, "degree": degree}
    return cached(dict(tag, continued=True) if continued else tag, build)


def _powers(tree: Tree, value: Socket, degree: int) -> list[Socket | float]:
    """[1, x, x², ..., x^degree] by repeated multiplication (BLENDER-FACTS: faster than Power,
    and exact at 0)."""
    powers: list[Socket | float] = [1.0]
    for _ in range(degree):
        powers.append(value if len(powers) == 1 else tree.math("MULTIPLY", powers[-1], value))
    return powers


def _bernstein_weights(tree: Tree, s: Socket, degree: int) -> list[Socket | float]:
    """b_i(s) = C(l, i)·s^i·(1 − s)^(l − i): products of non-negative factors inside the box, so
    no cancellation (the power basis is never formed)."""
    if degree == 0:
        return [1.0]
    rest = tree.math("SUBTRACT", 1.0, s)
    up, down = _powers(tree, s, degree), _powers(tree, rest, degree)
    weights = []
    for index in range(degree + 1):
        a, b = up[index], down[degree - index]
        if isinstance(a, float):
            product = b
        elif isinstance(b, float):
            product = a
        else:
            product = tree.math("MULTIPLY", a, b)
        coefficient = comb(degree, index)
        weights.append(product if coefficient == 1 else tree.math("MULTIPLY", product, coefficient))
    return weights


def _linear_weights(tree: Tree, s: Socket, degree: int) -> list[Socket]:
    """Hats max(0, 1 − |l·s − i|) over the evenly spaced points."""
    x = tree.math("MULTIPLY", s, float(degree))
    weights = []
    for index in range(degree + 1):
        distance = tree.math("ABSOLUTE", tree.math("SUBTRACT", x, float(index)))
        weights.append(tree.math("SUBTRACT", 1.0, distance, clamp=True))
    return weights


def _bspline_weights(tree: Tree, s: Socket, degree: int) -> list[Socket]:
    """Uniform cubic B-spline with the phantom ends of core/ffd: point e (−1..l+1) weighs
    N(l·s − e), N the centred cubic kernel ((2 − a)₊³ − 4(1 − a)₊³)/6, a = |x|, and the phantoms
    P_−1 = 2P_0 − P_1, P_l+1 = 2P_l − P_l−1 fold back onto the end points."""
    x = tree.math("MULTIPLY", s, float(degree))

    def kernel(point: int) -> Socket:
        distance = tree.math("ABSOLUTE", tree.math("SUBTRACT", x, float(point)))
        far = tree.math("MAXIMUM", tree.math("SUBTRACT", 2.0, distance), 0.0)
        near = tree.math("MAXIMUM", tree.math("SUBTRACT", 1.0, distance), 0.0)
        far_cubed = tree.math("MULTIPLY", tree.math("MULTIPLY", far, far), far)
        near_cubed = tree.math("MULTIPLY", tree.math("MULTIPLY", near, near), near)
        numerator = tree.math("MULTIPLY_ADD", near_cubed, -4.0, far_cubed)
        return tree.math("DIVIDE", numerator, 6.0)

    weights = [kernel(point) for point in range(degree + 1)]
    before, after = kernel(-1), kernel(degree + 1)
    weights[0] = tree.math("MULTIPLY_ADD", before, 2.0, weights[0])
    weights[1] = tree.math("MULTIPLY_ADD", before, -1.0, weights[1])
    weights[-1] = tree.math("MULTIPLY_ADD", after, 2.0, weights[-1])
    weights[-2] = tree.math("MULTIPLY_ADD", after, -1.0, weights[-2])
    return weights


# --- the contractions -------------------------------------------------------------------------


def _weight_sockets(tree: Tree, prefix: str, count: int) -> None:
    for index in range(count):
        tree.socket(f"{prefix}{index}", "NodeSocketVector")


def _sum_tree(count: int) -> bpy.types.NodeTree:
    """Σ_c W_c·V_c over `count` vector pairs."""

    def build(tag: dict) -> bpy.types.NodeTree:
        tree = Tree(f"KeyRig FFD Sum {count}", tag)
        _weight_sockets(tree, "W", count)
        _weight_sockets(tree, "V", count)
        tree.socket("Sum", "NodeSocketVector", "OUTPUT")
        tree.next_column()
        inputs = tree.inputs.outputs
        total = tree.weighted_sum(
            [inputs[f"W{index}"] for index in range(count)],
            [inputs[f"V{index}"] for index in range(count)],
        )
        tree.next_column()
        tree.feed(tree.output_node().inputs["Sum"], total)
        return tree.tree

    return cached({"kind": "sum", "count": count}, build)


def _row_tree(points: int) -> bpy.types.NodeTree:
    """Σ_i W_i·d(First + i·Stride) over the `points` control points of one line along s, where
    d(index) is the cage's position − rest at that vertex: a single value, as the index is."""

    def build(tag: dict) -> bpy.types.NodeTree:
        tree = Tree(f"KeyRig FFD Row {points}", tag)
        tree.socket(CAGE, "NodeSocketGeometry")
        tree.socket("First", "NodeSocketInt")
        tree.socket("Stride", "NodeSocketInt")
        _weight_sockets(tree, "W", points)
        tree.socket("Sum", "NodeSocketVector", "OUTPUT")
        inputs = tree.inputs.outputs
        tree.next_column()
        rest = tree.node("GeometryNodeInputNamedAttribute", data_type="FLOAT_VECTOR")
        rest.inputs["Name"].default_value = REST_ATTRIBUTE
        position = tree.node("GeometryNodeInputPosition")
        displacement = tree.vector_math(
            "SUBTRACT", position.outputs[0], rest.outputs["Attribute"]
        )
        tree.next_column()
        samples = []
        for index in range(points):
            offset = tree.math("MULTIPLY_ADD", inputs["Stride"], float(index), inputs["First"])
            sample = tree.node(
                "GeometryNodeSampleIndex", data_type="FLOAT_VECTOR", domain="POINT"
            )
            tree.feed(sample.inputs["Geometry"], inputs[CAGE])
            tree.feed(sample.inputs["Index"], offset)
            tree.feed(sample.inputs["Value"], displacement)
            samples.append(sample.outputs[0])
        tree.next_column()
        total = tree.weighted_sum([inputs[f"W{index}"] for index in range(points)], samples)
        tree.next_column()
        tree.feed(tree.output_node().inputs["Sum"], total)
        return tree.tree

    return cached({"kind": "row", "points": points}, build)


def _layer_tree(points_s: int, points_t: int) -> bpy.types.NodeTree:
    """Σ_j T_j·row_j for one layer k: row_j starts at First + j·Step and strides by Stride."""

    def build(tag: dict) -> bpy.types.NodeTree:
        tree = Tree(f"KeyRig FFD Layer {points_s}×{points_t}", tag)
        tree.socket(CAGE, "NodeSocketGeometry")
        tree.socket("First", "NodeSocketInt")
        tree.socket("Step", "NodeSocketInt")
        tree.socket("Stride", "NodeSocketInt")
        _weight_sockets(tree, "S", points_s)
        _weight_sockets(tree, "T", points_t)
        tree.socket("Sum", "NodeSocketVector", "OUTPUT")
        inputs = tree.inputs.outputs
        tree.next_column()
        row = _row_tree(points_s)
        rows = []
        for j in range(points_t):
            node = tree.group(row)
            tree.feed(node.inputs[CAGE], inputs[CAGE])
            tree.feed(node.inputs["First"], tree.math("MULTIPLY_ADD", inputs["Step"], float(j),
                                                      inputs["First"]))
            tree.feed(node.inputs["Stride"], inputs["Stride"])
            for i in range(points_s):
                tree.feed(node.inputs[f"W{i}"], inputs[f"S{i}"])
            rows.append(node.outputs["Sum"])
        tree.next_column()
        total = tree.weighted_sum([inputs[f"T{j}"] for j in range(points_t)], rows)
        tree.next_column()
        tree.feed(tree.output_node().inputs["Sum"], total)
        return tree.tree

    return cached({"kind": "layer", "points": [points_s, points_t]}, build)


# --- outside the box --------------------------------------------------------------------------


def _extend(tree: Tree, weights: list[Socket], past: Socket) -> None:
    """core/ffd._extend: continue one axis' scalar weights linearly beyond the box, `past` being
    l·(s − clamp(s)) (0 inside): + on the end point, − on its neighbour, at either end."""
    high = tree.math("MAXIMUM", past, 0.0)
    low = tree.math("MINIMUM", past, 0.0)
    weights[-1] = tree.math("ADD", weights[-1], high)
    weights[-2] = tree.math("SUBTRACT", weights[-2], high)
    weights[0] = tree.math("SUBTRACT", weights[0], low)
    weights[1] = tree.math("ADD", weights[1], low)


def _limit(tree: Tree, inputs, gaps: Sequence[Socket]) -> Socket:
    """The factor Limit to Cage puts on a point's deformation (1 when it is off), as core/ffd's
    UNTOUCHED (Falloff 0: 0 beyond ON_FACE of a face) and FALLOFF (fade(d / Falloff), d the
    length of (stu − clamp(stu))·[S T U] in the cage's space); `gaps` are stu − clamp(stu)."""
    gap = tree.scale(inputs[AXES[0]], gaps[0])
    for name, value in zip(AXES[1:], gaps[1:]):
        gap = tree.vector_math("MULTIPLY_ADD", inputs[name], value, gap)
    distance = tree.node("ShaderNodeVectorMath", operation="LENGTH")
    tree.feed(distance.inputs[0], gap)
    # fade(x) = (1 − x)²(1 + 2x) = 1 + x²·(2x − 3), x = d / Falloff (its inverse is one value).
    x = tree.math("MULTIPLY", distance.outputs["Value"], tree.math("DIVIDE", 1.0, inputs[FALLOFF]), clamp=True)
    fade = tree.math("MULTIPLY_ADD", tree.math("MULTIPLY", x, x), tree.math("MULTIPLY_ADD", x, 2.0, -3.0), 1.0)
    farthest = tree.math("MAXIMUM", tree.math("ABSOLUTE", gaps[0]), tree.math("ABSOLUTE", gaps[1]))
    farthest = tree.math("MAXIMUM", farthest, tree.math("ABSOLUTE", gaps[2]))
    on_box = tree.math("SUBTRACT", 1.0, tree.math("GREATER_THAN", farthest, ffd.ON_FACE))
    graded = tree.math("GREATER_THAN", inputs[FALLOFF], 0.0)
    within = tree.switch("FLOAT", graded, on_box, fade)
    return tree.switch("FLOAT", inputs[LIMIT], 1.0, within)


def _displacements_in_object(tree: Tree, cage: Socket, to_object: Socket) -> Socket:
    """The cage with each point at rest + M·(position − rest), M the cage's space in the
    object's (linear part): the rows' position − rest is then the displacement in the object's
    space, taken there once per control point instead of once per deformed point. An untouched
    point stays at rest exactly, so an untouched cage is still exactly the identity."""
    rest = tree.node("GeometryNodeInputNamedAttribute", data_type="FLOAT_VECTOR")
    rest.inputs["Name"].default_value = REST_ATTRIBUTE
    position = tree.node("GeometryNodeInputPosition").outputs[0]
    moved = tree.vector_math("SUBTRACT", position, rest.outputs["Attribute"])
    turned = tree.transform("FunctionNodeTransformDirection", moved, to_object)
    placed = tree.node("GeometryNodeSetPosition")
    tree.feed(placed.inputs["Geometry"], cage)
    tree.feed(placed.inputs["Position"], tree.vector_math("ADD", rest.outputs["Attribute"], turned))
    return placed.outputs["Geometry"]


def _axis_weights(tree: Tree, basis_name: str, degrees: Sequence[int], parameters: Sequence[Socket],
                  past: Sequence[Socket] | None = None) -> list[list[Socket]]:
    """Each axis' basis functions at its parameter, as vectors (w, w, w); continued linearly by
    `past` per axis (l·(s − clamp(s))) when given."""
    weights = []
    for axis, (value, degree) in enumerate(zip(parameters, degrees)):
        node = tree.group(_weights_tree(basis_name, degree, continued=past is not None))
        tree.feed(node.inputs["Parameter"], value)
        if "Past" in node.inputs:
            tree.feed(node.inputs["Past"], past[axis])
        weights.append(list(_iter_weights(node, degree + 1)))
    return weights


def _contraction(tree: Tree, cage: Socket, degrees: Sequence[int],
                 weights: Sequence[Sequence[Socket]]) -> Socket:
    """Σ_k W_k(u)·Σ_j W_j(t)·Σ_i W_i(s)·d_ijk over the cage's displacements."""
    l, m, n = degrees
    layer = _layer_tree(l + 1, m + 1)
    layers = []
    for k in range(n + 1):
        node = tree.group(layer)
        tree.feed(node.inputs[CAGE], cage)
        node.inputs["First"].default_value = k
        node.inputs["Step"].default_value = n + 1
        node.inputs["Stride"].default_value = (m + 1) * (n + 1)
        for prefix, axis_weights in (("S", weights[0]), ("T", weights[1])):
            for index, weight in enumerate(axis_weights):
                tree.feed(node.inputs[f"{prefix}{index}"], weight)
        layers.append(node.outputs["Sum"])
    total = tree.group(_sum_tree(n + 1))
    for k, (weight, value) in enumerate(zip(weights[2], layers)):
        tree.feed(total.inputs[f"W{k}"], weight)
        tree.feed(total.inputs[f"V{k}"], value)
    return total.outputs["Sum"]


# --- the modifier's group ---------------------------------------------------------------------


def _iter_weights(node: bpy.types.Node, count: int) -> Iterator[Socket]:
    return (node.outputs[f"W{index}"] for index in range(count))


def _usable(tree: Tree, cage: Socket, points: int) -> Socket:
    """True when the cage geometry can drive the FFD: its mesh has exactly `points` points and
    the rest positions (ffd_rig.Rig.cage_problem says the same in words). A missing cage object
    or a curve has no mesh points at all."""
    size = tree.node("GeometryNodeAttributeDomainSize", component="MESH")
    tree.feed(size.inputs["Geometry"], cage)
    counted = tree.math("COMPARE", size.outputs["Point Count"], float(points), 0.5)
    rest = tree.node("GeometryNodeInputNamedAttribute", data_type="FLOAT_VECTOR")
    rest.inputs["Name"].default_value = REST_ATTRIBUTE
    has_rest = tree.node("GeometryNodeSampleIndex", data_type="BOOLEAN", domain="POINT")
    tree.feed(has_rest.inputs["Geometry"], cage)
    tree.feed(has_rest.inputs["Value"], rest.outputs["Exists"])
    tree.feed(has_rest.inputs["Index"], 0)
    both = tree.node("FunctionNodeBooleanMath", operation="AND")
    tree.feed(both.inputs[0], counted)
    tree.feed(both.inputs[1], has_rest.outputs[0])
    return both.outputs[0]


def modifier_tree(basis_name: str, degrees: Sequence[int]) -> bpy.types.NodeTree:
    """The modifier's node group for a basis in ffd.BASES and degrees (l, m, n), built on first
    use and reused after (found by its ``keyrig_ffd`` tag)."""
    l, m, n = (int(degree) for degree in degrees)

    def build(tag: dict) -> bpy.types.NodeTree:
        label = basis_name.title().replace("Bspline", "B-spline")
        tree = Tree(f"KeyRig FFD {label} {l + 1}×{m + 1}×{n + 1}", tag)
        tree.tree.is_modifier = True
        tree.socket("Geometry", "NodeSocketGeometry")
        tree.socket(CAGE, "NodeSocketObject",
                    description="The cage: a mesh of (l+1)(m+1)(n+1) control points whose "
                    "vertex index is (i·(m+1) + j)·(n+1) + k")
        tree.socket(STRENGTH, "NodeSocketFloat", default_value=1.0, min_value=0.0,
                    max_value=1.0, subtype="FACTOR",
                    description="How much of the deformation to apply")
        tree.socket(MASK, "NodeSocketFloat", default_value=1.0, min_value=0.0, max_value=1.0,
                    subtype="FACTOR",
                    description="Per-vertex weight of the deformation: pick a vertex group "
                    "with the attribute toggle")
        tree.socket(EXTRAPOLATE, "NodeSocketBool", default_value=False,
                    description="Outside the box, continue the Bernstein polynomials instead "
                    "of holding the deformation of the box's boundary (B-spline and linear "
                    "always hold; Limit to Cage overrides it)")
        tree.socket(LIMIT, "NodeSocketBool", default_value=False,
                    description="Leave points outside the box untouched, or fade their "
                    "deformation out over the Falloff distance")
        tree.socket(FALLOFF, "NodeSocketFloat", default_value=0.0, min_value=0.0,
                    subtype="DISTANCE",
                    description="With Limit to Cage: the distance outside the box, in the "
                    "cage's space, over which the deformation fades out smoothly (0: points "
                    "outside are not moved at all)")
        for name in (ORIGIN, *AXES):
            tree.socket(name, "NodeSocketVector", hide_in_modifier=True,
                        description="The lattice frame P0 + s·S + t·T + u·U, in the cage "
                        "object's local space")
        tree.socket("Geometry", "NodeSocketGeometry", "OUTPUT")
        inputs = tree.inputs.outputs
        tree.next_column()

        cage = tree.node("GeometryNodeObjectInfo", transform_space="ORIGINAL")
        tree.feed(cage.inputs["Object"], inputs[CAGE])
        placed = tree.node("GeometryNodeObjectInfo", transform_space="RELATIVE")
        tree.feed(placed.inputs["Object"], inputs[CAGE])
        usable = _usable(tree, cage.outputs["Geometry"], (l + 1) * (m + 1) * (n + 1))
        to_object = placed.outputs["Transform"]
        origin = tree.transform("FunctionNodeTransformPoint", inputs[ORIGIN], to_object)
        s_axis, t_axis, u_axis = (tree.transform("FunctionNodeTransformDirection", inputs[name],
                                                 to_object) for name in AXES)
        duals = [tree.vector_math("CROSS_PRODUCT", a, b)
                 for a, b in ((t_axis, u_axis), (u_axis, s_axis), (s_axis, t_axis))]
        inverse = tree.math("DIVIDE", 1.0, tree.dot(s_axis, duals[0]))
        position = tree.node("GeometryNodeInputPosition").outputs[0]
        tree.next_column()
        relative = tree.vector_math("SUBTRACT", position, origin)
        parameters = [tree.dot(relative, tree.scale(dual, inverse)) for dual in duals]
        tree.next_column()

        # Only Bernstein extrapolates; the piecewise bases are defined on [0, 1] (core/ffd).
        clamped = [tree.math("ADD", value, 0.0, clamp=True) for value in parameters]
        if basis_name == "BERNSTEIN":
            chosen = [tree.switch("FLOAT", inputs[EXTRAPOLATE], held, value)
                      for value, held in zip(parameters, clamped)]
        else:
            chosen = clamped
        tree.next_column()
        degrees = (l, m, n)
        held_weights = _axis_weights(tree, basis_name, degrees, chosen)
        # Limit to Cage: the weights at the clamped parameters, continued past the faces.
        gaps = [tree.math("SUBTRACT", value, held) for value, held in zip(parameters, clamped)]
        past = [tree.math("MULTIPLY", gap, float(degree)) for gap, degree in zip(gaps, degrees)]
        continued = _axis_weights(tree, basis_name, degrees, clamped, past)
        tree.next_column()
        factor = tree.math("MULTIPLY", inputs[STRENGTH], inputs[MASK])
        limited = tree.math("MULTIPLY", factor, _limit(tree, inputs, gaps))
        # Two branches, so that the plain one costs nothing for Limit to Cage: a Switch on a single
        # value evaluates only the geometry it passes on.
        displaced = _displacements_in_object(tree, cage.outputs["Geometry"], to_object)
        moved = []
        for weights, scale in ((held_weights, factor), (continued, limited)):
            total = _contraction(tree, displaced, degrees, weights)
            move = tree.node("GeometryNodeSetPosition")
            tree.feed(move.inputs["Geometry"], inputs["Geometry"])
            tree.feed(move.inputs["Offset"], tree.scale(total, scale))
            moved.append(move.outputs["Geometry"])
        tree.next_column()
        deformed = tree.switch("GEOMETRY", inputs[LIMIT], *moved)
        keep = tree.node("GeometryNodeSwitch", input_type="GEOMETRY")
        tree.feed(keep.inputs["Switch"], usable)
        tree.feed(keep.inputs["False"], inputs["Geometry"])
        tree.feed(keep.inputs["True"], deformed)
        tree.next_column()
        tree.feed(tree.output_node().inputs["Geometry"], keep.outputs[0])
        return tree.tree

    return cached({"kind": "modifier", "basis": basis_name, "degrees": [l, m, n]}, build)
