"""One KeyRig FFD cage over many objects, and the outside policies, against what they replace.

Shared cage: 10 objects of 100,000 vertices each under one 4³ cage; each case moves one control
point and times the depsgraph update that re-evaluates all ten. Blender's Lattice modifier on the
same ten objects with one 4³ lattice object is timed the same way; the two are shown and timed in
turn, so the machine's drift falls on both (a different deformation: only the cost is compared).

Falloff: one 1M-vertex mesh, a third of it outside the box, with the FFD's Outside at Falloff
against the same FFD at Clamp, also in turn.

Curves: 1M hair-curve points (100,000 curves of 10) under a 4³ FFD, against the same FFD on a
1M-vertex mesh of the same points, and against the least a Geometry Nodes modifier that moves
every point of those Curves costs (one Set Position by a scaled position), all in turn.
"""

from __future__ import annotations

import bpy
import numpy as np

from bench_ffd import SIZE, mesh_object
from installed import keyrig as installed_keyrig
from timing import medians_in_turn, print_ratio

OBJECTS = 10
VERTICES = 100_000


def _parts() -> list[bpy.types.Object]:
    rng = np.random.default_rng(1)
    parts = []
    for index in range(OBJECTS):
        obj = mesh_object(f"Part{index}", rng.uniform(-0.5, 0.5, (VERTICES, 3)) * SIZE / 4)
        obj.location = ((index % 5 - 2) * 0.5 * SIZE[0] / 2, (index // 5 - 0.5) * SIZE[1] / 2, 0.0)
        parts.append(obj)
    bpy.context.view_layer.update()
    return parts


def _lattice(parts: list[bpy.types.Object]) -> tuple[list[bpy.types.Modifier], object]:
    """Blender's Lattice modifier on every part, one 4³ lattice object; and a nudge of its point."""
    lattice = bpy.data.lattices.new("Native")
    lattice.points_u = lattice.points_v = lattice.points_w = 4
    holder = bpy.data.objects.new("Native", lattice)
    bpy.context.scene.collection.objects.link(holder)
    holder.scale = SIZE * 1.2
    modifiers = []
    for obj in parts:
        modifier = obj.modifiers.new("Lattice", "LATTICE")
        modifier.object = holder
        modifiers.append(modifier)

    def nudge() -> None:
        lattice.points[0].co_deform.x += 1e-4
        lattice.update_tag()

    return modifiers, nudge


def _cage_nudge(cage: bpy.types.Object):
    def nudge() -> None:
        cage.data.vertices[0].co.x += 1e-4
        cage.data.update()

    return nudge


def _case(modifiers: list[bpy.types.Modifier], others: list[bpy.types.Modifier], nudge):
    """(prepare, timed) for medians_in_turn: only `modifiers` shown, then one re-evaluation after
    `nudge` timed."""
    depsgraph = bpy.context.evaluated_depsgraph_get()

    def prepare() -> None:
        for modifier in others:
            modifier.show_viewport = False
        for modifier in modifiers:
            modifier.show_viewport = True
        depsgraph.update()

    def timed() -> None:
        nudge()
        depsgraph.update()

    return prepare, timed


def _shared(keyrig, parts: list[bpy.types.Object]) -> tuple[list[bpy.types.Modifier], object]:
    with bpy.context.temp_override(selected_objects=parts, active_object=parts[0]):
        assert bpy.ops.keyrig.ffd_add(resolution=(4, 4, 4), shared=True) == {"FINISHED"}
    modifiers = [keyrig.ffd_rig.find_modifier(obj) for obj in parts]
    return modifiers, _cage_nudge(keyrig.ffd_rig.cage_of(modifiers[0]))


def _outside(keyrig) -> dict[str, float]:
    """Clamp and Falloff on 1M vertices, a third of them beyond the box's +x face: two FFDs on
    one mesh, shown in turn."""
    points = np.random.default_rng(2).uniform(-0.5, 0.5, (1_000_000, 3)) * SIZE
    obj = mesh_object("Mesh", points)
    box = dict(box_origin=(-0.5 * SIZE[0], -0.5 * SIZE[1], -0.5 * SIZE[2]), box_size=(SIZE[0] * 2 / 3, SIZE[1], SIZE[2]))
    cases = {}
    for outside in ("CLAMP", "FALLOFF"):
        assert bpy.ops.keyrig.ffd_add(target=obj.name, resolution=(4, 4, 4), fit="CUSTOM", outside=outside,
                                      falloff=0.5, **box) == {"FINISHED"}
        modifier = keyrig.ffd_rig.find_modifier(obj)
        cases[outside] = ([modifier], _cage_nudge(keyrig.ffd_rig.cage_of(modifier)))
    return medians_in_turn({name: _case(modifiers, [m for other in cases.values() for m in other[0]
                                                     if m not in modifiers], nudge)
                            for name, (modifiers, nudge) in cases.items()})


def _bare_set_position() -> tuple[bpy.types.NodeTree, str]:
    """A modifier group that only moves every point by Scale × its position: Blender's floor for
    a modifier that moves all points. Returns the group and its Scale input's identifier."""
    tree = bpy.data.node_groups.new("Bare Set Position", "GeometryNodeTree")
    tree.is_modifier = True
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    scale = tree.interface.new_socket("Scale", in_out="INPUT", socket_type="NodeSocketFloat")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    inputs, outputs = tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput")
    move = tree.nodes.new("GeometryNodeSetPosition")
    scaled = tree.nodes.new("ShaderNodeVectorMath")
    scaled.operation = "SCALE"
    tree.links.new(tree.nodes.new("GeometryNodeInputPosition").outputs[0], scaled.inputs[0])
    tree.links.new(inputs.outputs["Scale"], scaled.inputs["Scale"])
    tree.links.new(inputs.outputs["Geometry"], move.inputs["Geometry"])
    tree.links.new(scaled.outputs["Vector"], move.inputs["Offset"])
    tree.links.new(move.outputs["Geometry"], outputs.inputs["Geometry"])
    return tree, scale.identifier


def _curves_and_mesh(keyrig) -> dict[str, float]:
    points = np.random.default_rng(3).uniform(-0.5, 0.5, (1_000_000, 3)) * SIZE
    curves = bpy.data.hair_curves.new("Hair")
    curves.add_curves([10] * (len(points) // 10))
    curves.attributes["position"].data.foreach_set("vector", points.astype(np.float32).ravel())
    hair = bpy.data.objects.new("Hair", curves)
    bpy.context.scene.collection.objects.link(hair)
    mesh = mesh_object("Mesh", points)
    cases = {}
    for obj in (hair, mesh):
        assert bpy.ops.keyrig.ffd_add(target=obj.name, resolution=(4, 4, 4)) == {"FINISHED"}
        modifier = keyrig.ffd_rig.find_modifier(obj)
        cases[obj.type] = ([modifier], _cage_nudge(keyrig.ffd_rig.cage_of(modifier)))
    bare = hair.modifiers.new("Bare", "NODES")
    bare.node_group, identifier = _bare_set_position()

    def nudge_bare() -> None:
        keyrig.node_inputs.set_value(bare, identifier, keyrig.node_inputs.value(bare, identifier) + 1e-6)
        hair.update_tag()

    cases["BARE"] = ([bare], nudge_bare)
    everything = [modifier for modifiers, _ in cases.values() for modifier in modifiers]
    return medians_in_turn({name: _case(modifiers, [m for m in everything if m not in modifiers], nudge)
                            for name, (modifiers, nudge) in cases.items()})


def run() -> None:
    keyrig = installed_keyrig()
    bpy.ops.wm.read_homefile(use_empty=True)
    print(f"one 4^3 cage over {OBJECTS} objects of {VERTICES:,} vertices, re-evaluation after moving one "
          "point, the two taken in turn, median of 7")
    parts = _parts()
    native, native_nudge = _lattice(parts)
    shared, shared_nudge = _shared(keyrig, parts)
    times = medians_in_turn({"native": _case(native, shared, native_nudge),
                             "shared": _case(shared, native, shared_nudge)})
    print_ratio("Blender's Lattice modifier, one lattice", times["native"], "native", times["native"])
    print_ratio("KeyRig FFD, one shared cage", times["shared"], "native", times["native"], target=0.6)
    bpy.ops.wm.read_homefile(use_empty=True)
    print("Outside: Falloff against Clamp, 1,000,000 vertices at 4^3, a third outside, in turn, median of 7")
    times = _outside(keyrig)
    print_ratio("KeyRig FFD, Outside Clamp", times["CLAMP"], "Clamp", times["CLAMP"])
    print_ratio("KeyRig FFD, Outside Falloff", times["FALLOFF"], "Clamp", times["CLAMP"], target=1.2)
    bpy.ops.wm.read_homefile(use_empty=True)
    print("Curves: 1,000,000 hair-curve points at 4^3 against a 1,000,000-vertex mesh, in turn, median of 7")
    times = _curves_and_mesh(keyrig)
    print_ratio("KeyRig FFD on a mesh", times["MESH"], "mesh", times["MESH"])
    print_ratio("KeyRig FFD on Curves", times["CURVES"], "mesh", times["MESH"])
    print_ratio("Blender: a bare Set Position on the Curves", times["BARE"], "mesh", times["MESH"])
    print_ratio("KeyRig FFD on Curves", times["CURVES"], "bare", times["BARE"])
