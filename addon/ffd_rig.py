"""An FFD rig in Blender's data: a target object, its "KeyRig FFD" modifier, and the cage.

A cage is a mesh object: a target's own, parented to it with an identity transform (so its space is
the target's), or one shared by several targets, unparented; the modifier works in the cage's
space. Its vertex (i·(m+1) + j)·(n+1) + k is control point P_ijk; the ``keyrig_rest`` attribute
keeps each point's rest position, so an untouched cage has exactly zero displacement. The
modifier's hidden frame inputs hold P0, S, T, U in the cage's space.

This module only moves data: the cage's points in and out (through ffd_geometry's bulk reads and
writes), finding a rig again from an object, and the cage's construction. The maths is core/ffd's."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import bpy
import mathutils
import numpy as np

from . import ffd_geometry, ffd_groups, ffd_nodes, node_inputs
from .core import ffd

MODIFIER_NAME = "KeyRig FFD"


#: The group inputs every KeyRig FFD has, and the tag entries it is read with.
_INPUTS = (ffd_nodes.CAGE, ffd_nodes.ORIGIN, *ffd_nodes.AXES)
_TAG_ENTRIES = ("basis", "degrees")


def tag_of(tree: bpy.types.NodeTree | None) -> dict | None:
    """The tag of a KeyRig modifier group, or None for any other group."""
    tag = ffd_groups.tag_of(tree)
    return tag if tag is not None and tag.get("kind") == "modifier" else None


def is_ffd(modifier: bpy.types.Modifier) -> bool:
    """Whether a modifier is a KeyRig FFD: a Geometry Nodes modifier running a KeyRig group
    (known by the group's tag, whatever the modifier or group is called) with the FFD's inputs.
    A user's own group carrying a copy of the tag is not one."""
    if modifier.type != "NODES":
        return False
    tag = tag_of(modifier.node_group)
    return (tag is not None and all(entry in tag for entry in _TAG_ENTRIES)
            and set(_INPUTS) <= set(node_inputs.identifiers(modifier.node_group)))


def ffd_modifiers(obj: bpy.types.Object) -> list[bpy.types.Modifier]:
    return [modifier for modifier in obj.modifiers if is_ffd(modifier)]


def find_modifier(obj: bpy.types.Object, name: str = "") -> bpy.types.Modifier | None:
    """The KeyRig FFD modifier called `name`, or (no name) the active modifier if it is one,
    else the first one."""
    modifiers = ffd_modifiers(obj)
    if name:
        return next((modifier for modifier in modifiers if modifier.name == name), None)
    active = obj.modifiers.active
    if active is not None and is_ffd(active):
        return active
    return modifiers[0] if modifiers else None


def cage_of(modifier: bpy.types.Modifier) -> bpy.types.Object | None:
    return node_inputs.value(modifier, node_inputs.identifiers(modifier.node_group)[ffd_nodes.CAGE])


def targets_of_cage(cage: bpy.types.Object) -> list[tuple[bpy.types.Object, bpy.types.Modifier]]:
    """The (object, modifier) pairs whose KeyRig FFD uses `cage`."""
    return [(obj, modifier) for obj in bpy.data.objects for modifier in ffd_modifiers(obj)
            if cage_of(modifier) == cage]


def cages() -> set[bpy.types.Object]:
    """Every object some KeyRig FFD uses as its cage."""
    return {cage_of(modifier) for obj in bpy.data.objects for modifier in ffd_modifiers(obj)} - {None}


def ffds_of(obj: bpy.types.Object, name: str = "") -> list[tuple[bpy.types.Object, bpy.types.Modifier]]:
    """The (object, modifier) pairs `obj` stands for: its own KeyRig FFD (find_modifier), or,
    when it has none, the FFDs it is the cage of."""
    own = find_modifier(obj, name)
    return [(obj, own)] if own is not None else targets_of_cage(obj)


def lattice_label(lattice: ffd.Lattice) -> str:
    """E.g. "3×4×5 Bernstein": the control points per axis and the basis."""
    counts = "×".join(str(count) for count in lattice.shape)
    return f"{counts} {lattice.basis.title().replace('Bspline', 'B-spline')}"


@dataclass
class Rig:
    """One KeyRig FFD as found in the data: the object, its modifier, the lattice the modifier's
    frame inputs and group describe, and the cage (None when it was deleted or unset)."""

    obj: bpy.types.Object
    modifier: bpy.types.Modifier
    lattice: ffd.Lattice
    cage: bpy.types.Object | None

    @classmethod
    def of(cls, obj: bpy.types.Object, modifier: bpy.types.Modifier) -> Rig:
        tree = modifier.node_group
        tag = tag_of(tree)
        ids = node_inputs.identifiers(tree)
        origin = np.array(node_inputs.value(modifier, ids[ffd_nodes.ORIGIN]), dtype=np.float64)
        axes = np.array([node_inputs.value(modifier, ids[name]) for name in ffd_nodes.AXES], dtype=np.float64)
        lattice = ffd.Lattice(origin, axes, tuple(tag["degrees"]), tag["basis"])
        return cls(obj, modifier, lattice, cage_of(modifier))

    @property
    def label(self) -> str:
        return lattice_label(self.lattice)

    def tree_problem(self) -> str | None:
        """Why the modifier's group cannot be trusted (ffd_groups.problem), or None."""
        problem = ffd_groups.problem(self.modifier.node_group)
        if problem is None:
            return None
        return (f"its node group '{self.modifier.node_group.name}' is broken ({problem}); the next "
                "Add FFD rebuilds it")

    def cage_problem(self) -> str | None:
        """Why the cage cannot drive the modifier, in the user's words, or None when it can."""
        if self.cage is None:
            return "its cage is missing (deleted, or not set)"
        if self.cage.type != "MESH":
            return f"its cage '{self.cage.name}' is not a mesh"
        expected = int(np.prod(self.lattice.shape))
        mesh = self.cage.data
        if len(mesh.vertices) != expected:
            return (f"its cage '{self.cage.name}' has {len(mesh.vertices)} vertices, not the "
                    f"{expected} control points of a {self.label} lattice")
        if ffd_nodes.REST_ATTRIBUTE not in mesh.attributes:
            return (f"its cage '{self.cage.name}' has no {ffd_nodes.REST_ATTRIBUTE} attribute (the "
                    "control points' rest positions)")
        return None

    def points_problem(self) -> str | None:
        """Why the cage's control points cannot be baked or refitted (a point at NaN or infinity),
        or None; ask after cage_problem() found the cage usable."""
        positions = shown_positions(self.cage)
        bad = np.flatnonzero(~np.isfinite(positions).all(axis=1))
        if not len(bad):
            return None
        return (f"its cage '{self.cage.name}' has {len(bad)} of its control points at NaN or "
                f"infinity (point {bad[0]} first): Reset Cage puts them back at rest")

    def space_problem(self) -> str | None:
        """Why Blender cannot map the cage into the object's space (a zero scale makes the
        object's matrix singular, and the modifier's relative transform with it), or None."""
        if zero_scale(self.obj):
            return (f"'{self.obj.name}' has a zero scale on some axis, where Blender cannot map the "
                    "cage into its space")
        return None


def zero_scale(obj: bpy.types.Object) -> bool:
    """Whether the object's world matrix is singular: a zero scale, its own or a parent's (a tiny
    one, even 1e-30, still inverts). Its volume is compared with its axes' lengths, since float
    round-off leaves the determinant of a rotated, flattened matrix a little off zero."""
    matrix = np.array(obj.matrix_world, dtype=np.float64)[:3, :3]
    lengths = np.linalg.norm(matrix, axis=0)
    return not lengths.all() or abs(np.linalg.det(matrix)) < 1e-6 * float(np.prod(lengths))


# --- bulk data --------------------------------------------------------------------------------


def shown_positions(obj: bpy.types.Object) -> np.ndarray:
    """A mesh object's vertex positions as the user sees them: in Edit Mode, the edit mesh's (its
    mesh data is out of date then, and has no position attribute)."""
    if obj.mode != "EDIT":
        return ffd_geometry.positions(obj.data)
    import bmesh  # only here: Edit Mode data lives in a BMesh

    vertices = bmesh.from_edit_mesh(obj.data).verts
    return np.array([vertex.co for vertex in vertices], dtype=np.float64).reshape(len(vertices), 3)


def cage_points(cage: bpy.types.Object) -> tuple[np.ndarray, np.ndarray]:
    """The cage's (positions, rest positions) from its original mesh data."""
    mesh = cage.data
    rest = ffd_geometry.read_vectors(mesh.attributes[ffd_nodes.REST_ATTRIBUTE].data, "vector", len(mesh.vertices))
    return ffd_geometry.positions(mesh), rest


def control_points(rig: Rig) -> np.ndarray:
    """The cage's control points relative to the core's own rest cage: rest_points() plus each
    point's displacement (position − stored rest), so an untouched cage is exactly at rest."""
    positions, rest = cage_points(rig.cage)
    return rig.lattice.rest_points() + (positions - rest)


@contextmanager
def only_modifier(obj: bpy.types.Object, modifier: bpy.types.Modifier) -> Iterator[None]:
    """Within the block the object evaluates with `modifier` alone, on its basis shape: every
    other modifier is switched off in the viewport and shape keys show the basis. Restored after,
    whatever happens."""
    saved = [(item, item.show_viewport) for item in obj.modifiers]
    shape = (obj.show_only_shape_key, obj.active_shape_key_index)
    try:
        for item in obj.modifiers:
            item.show_viewport = item == modifier
        if getattr(obj.data, "shape_keys", None) is not None:
            obj.show_only_shape_key, obj.active_shape_key_index = True, 0
        yield
    finally:
        for item, shown in saved:
            item.show_viewport = shown
        obj.show_only_shape_key, obj.active_shape_key_index = shape


# --- building a rig ---------------------------------------------------------------------------


def cage_edges(shape: tuple[int, int, int]) -> np.ndarray:
    """The lattice wireframe: each control point joined to its next neighbour on every axis."""
    index = np.arange(int(np.prod(shape))).reshape(shape)
    edges = [
        np.stack([np.take(index, range(count - 1), axis), np.take(index, range(1, count), axis)],
                 axis=-1).reshape(-1, 2)
        for axis, count in enumerate(shape) if count > 1
    ]
    return np.concatenate(edges) if edges else np.empty((0, 2), dtype=np.intp)


def new_cage_mesh(name: str, lattice: ffd.Lattice, points: np.ndarray | None = None) -> bpy.types.Mesh:
    """A cage mesh for `lattice`: its rest points (stored in ``keyrig_rest`` too) moved to
    `points` when given, and the wireframe edges."""
    rest = np.asarray(lattice.rest_points(), dtype=np.float32)
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(rest))
    edges = cage_edges(lattice.shape)
    mesh.edges.add(len(edges))
    mesh.edges.foreach_set("vertices", edges.astype(np.int32).ravel())
    attribute = mesh.attributes.new(ffd_nodes.REST_ATTRIBUTE, "FLOAT_VECTOR", "POINT")
    attribute.data.foreach_set("vector", rest.ravel())
    moved = rest if points is None else np.asarray(points, dtype=np.float32)
    ffd_geometry.write_positions(mesh, moved)
    return mesh


def _new_cage(context: bpy.types.Context, name: str, beside: bpy.types.Object,
              lattice: ffd.Lattice) -> bpy.types.Object:
    """A cage object for `lattice`, drawn as an always-visible wireframe and not rendered, in the
    first of `beside`'s collections that is local (else the scene's)."""
    mesh = new_cage_mesh(name, lattice)
    cage = bpy.data.objects.new(mesh.name, mesh)
    collections = beside.users_collection or (context.scene.collection,)
    for collection in collections:
        if collection.library is None:
            collection.objects.link(cage)
            break
    else:
        context.scene.collection.objects.link(cage)
    cage.display_type = "WIRE"
    cage.show_in_front = True
    cage.hide_render = True
    return cage


def set_rest(mesh: bpy.types.Mesh, lattice: ffd.Lattice, points: np.ndarray) -> None:
    """Give a cage mesh `lattice`'s rest points (``keyrig_rest``) and the control points `points`."""
    rest = np.asarray(lattice.rest_points(), dtype=np.float32)
    mesh.attributes[ffd_nodes.REST_ATTRIBUTE].data.foreach_set("vector", rest.ravel())
    ffd_geometry.write_positions(mesh, points)


def add_cage(context: bpy.types.Context, target: bpy.types.Object, lattice: ffd.Lattice) -> bpy.types.Object:
    """A new cage of `target`'s own, parented to it with an identity transform, so that its space
    is the target's and `lattice` is given there."""
    cage = _new_cage(context, f"{target.name} FFD Cage", target, lattice)
    cage.parent = target
    cage.matrix_parent_inverse.identity()
    return cage


def add_shared_cage(context: bpy.types.Context, active: bpy.types.Object, lattice: ffd.Lattice,
                    placement: np.ndarray) -> bpy.types.Object:
    """A new cage for several targets, unparented, at the world matrix `placement`, with `lattice`
    in its own space; beside the `active` target."""
    cage = _new_cage(context, "FFD Cage", active, lattice)
    cage.matrix_world = mathutils.Matrix(placement.tolist())
    return cage


#: Modifiers a deformer goes before, as riggers stack them: those that generate geometry (a
#: Subdivision's vertices are not the mesh the cage was fitted to) and those that simulate it.
STACK_AFTER = frozenset((
    "ARRAY", "BEVEL", "BOOLEAN", "BUILD", "DECIMATE", "EDGE_SPLIT", "MASK", "MIRROR", "MESH_TO_VOLUME",
    "MULTIRES", "REMESH", "SCREW", "SKIN", "SOLIDIFY", "SUBSURF", "TRIANGULATE", "VOLUME_TO_MESH", "WELD",
    "WIREFRAME", "CLOTH", "COLLISION", "DYNAMIC_PAINT", "EXPLODE", "FLUID", "OCEAN", "PARTICLE_INSTANCE",
    "PARTICLE_SYSTEM", "SOFT_BODY", "SURFACE",
))


def stack_index(target: bpy.types.Object) -> int:
    """Where a new FFD goes in `target`'s stack: before the first modifier that generates or
    simulates geometry (any Geometry Nodes modifier but a KeyRig FFD counts as generating), after
    every deformer above it; at the end if there is none."""
    for index, modifier in enumerate(target.modifiers):
        if modifier.type in STACK_AFTER or (modifier.type == "NODES" and not is_ffd(modifier)):
            return index
    return len(target.modifiers)


def add_modifier(target: bpy.types.Object, lattice: ffd.Lattice, cage: bpy.types.Object,
                 strength: float, outside: str, falloff: float, vertex_group: str) -> bpy.types.Modifier:
    """The "KeyRig FFD" Geometry Nodes modifier on `target` at ``stack_index``, its group shared
    with every FFD of the same degrees and basis; `lattice` is in the cage's space."""
    index = stack_index(target)
    modifier = target.modifiers.new(MODIFIER_NAME, "NODES")
    target.modifiers.move(len(target.modifiers) - 1, index)
    tree = ffd_nodes.modifier_tree(lattice.basis, lattice.degrees)
    modifier.node_group = tree
    set_frame(modifier, lattice)
    ids = node_inputs.identifiers(tree)
    node_inputs.set_value(modifier, ids[ffd_nodes.CAGE], cage)
    node_inputs.set_value(modifier, ids[ffd_nodes.STRENGTH], float(strength))
    set_outside(modifier, outside, falloff)
    if vertex_group:
        set_vertex_group(modifier, vertex_group)
    target.modifiers.active = modifier
    return modifier


def vertex_group(modifier: bpy.types.Modifier) -> str:
    """The vertex group whose weights the FFD's Mask input reads, or "" when it reads its value."""
    return node_inputs.attribute(modifier, node_inputs.identifiers(modifier.node_group)[ffd_nodes.MASK])


def mask_label(modifier: bpy.types.Modifier) -> str:
    """What the FFD's Mask is, for the panel: its vertex group, else "All Vertices", with the
    Mask's value when Blender's modifier panel has set it other than 1."""
    group = vertex_group(modifier)
    if group:
        return group
    value = node_inputs.value(modifier, node_inputs.identifiers(modifier.node_group)[ffd_nodes.MASK])
    return "All Vertices" if value == 1.0 else f"All Vertices × {value:.2f}"


def set_vertex_group(modifier: bpy.types.Modifier, name: str) -> None:
    """Make the FFD's Mask read the vertex group `name`, or its value (1 unless changed) when ""."""
    node_inputs.use_attribute(modifier, node_inputs.identifiers(modifier.node_group)[ffd_nodes.MASK], name)


def set_outside(modifier: bpy.types.Modifier, outside: str, falloff: float) -> None:
    """Set the inputs that say how points outside the box deform, for core/ffd's `outside` (one of
    ffd.OUTSIDE_POLICIES) and `falloff`: Extrapolate, Limit to Cage and Falloff."""
    ids = node_inputs.identifiers(modifier.node_group)
    node_inputs.set_value(modifier, ids[ffd_nodes.EXTRAPOLATE], outside == "EXTRAPOLATE")
    node_inputs.set_value(modifier, ids[ffd_nodes.LIMIT], outside in ("UNTOUCHED", "FALLOFF"))
    node_inputs.set_value(modifier, ids[ffd_nodes.FALLOFF], float(falloff) if outside == "FALLOFF" else 0.0)


def outside_of(modifier: bpy.types.Modifier) -> tuple[str, float]:
    """(outside, falloff) as core/ffd takes them, from the modifier's inputs (a group of an older
    recipe has no Limit to Cage: it clamps or extrapolates)."""
    ids = node_inputs.identifiers(modifier.node_group)
    if ffd_nodes.LIMIT in ids and node_inputs.value(modifier, ids[ffd_nodes.LIMIT]):
        falloff = float(node_inputs.value(modifier, ids[ffd_nodes.FALLOFF]))
        return ("FALLOFF", falloff) if falloff > 0 else ("UNTOUCHED", 0.0)
    return ("EXTRAPOLATE" if node_inputs.value(modifier, ids[ffd_nodes.EXTRAPOLATE]) else "CLAMP"), 0.0


def set_frame(modifier: bpy.types.Modifier, lattice: ffd.Lattice) -> None:
    """Set the modifier's frame inputs, the public way to place its box: Origin (P0) and Axis S,
    T, U, in the cage object's local space (hidden in the modifier's panel; scripts set them here
    or with ``keyrig.ffd_set_box``). The cage's ``keyrig_rest`` must be the lattice's rest points
    (``new_cage_mesh``), or an untouched cage is no longer the identity."""
    ids = node_inputs.identifiers(modifier.node_group)
    node_inputs.set_value(modifier, ids[ffd_nodes.ORIGIN], lattice.origin.tolist())
    for name, axis in zip(ffd_nodes.AXES, lattice.axes):
        node_inputs.set_value(modifier, ids[name], axis.tolist())


def switch_tree(modifier: bpy.types.Modifier, lattice: ffd.Lattice) -> None:
    """Give `modifier` the group for `lattice`'s degrees and basis, keeping every input's value
    and attribute."""
    old = modifier.node_group
    values = node_inputs.snapshot(modifier)
    modifier.node_group = ffd_nodes.modifier_tree(lattice.basis, lattice.degrees)
    node_inputs.restore(modifier, values)
    set_frame(modifier, lattice)
    release_tree(old)


def repair_trees() -> list[str]:
    """Put every KeyRig FFD whose group is broken (ffd_groups.problem: a nested group deleted or
    swapped, a node deleted inside) on a sound group of the same basis and degrees, built anew
    when none is left, keeping every input. Returns a note per broken group: what was wrong and
    whose FFD now uses the sound one."""
    checked: dict[int, str | None] = {}
    repaired: dict[str, tuple[str, str, list[str]]] = {}
    for obj in bpy.data.objects:
        if obj.library is not None:
            continue
        for modifier in ffd_modifiers(obj):
            tree = modifier.node_group
            reason = ffd_groups.problem(tree, checked)
            if reason is None:
                continue
            try:
                rig = Rig.of(obj, modifier)
            except ValueError:  # a broken frame: its lattice cannot be known
                continue
            name = tree.name
            switch_tree(modifier, rig.lattice)
            repaired.setdefault(name, (reason, modifier.node_group.name, []))[2].append(f"'{obj.name}'")
    return [f"rebuilt the broken node group '{name}' ({reason}) as '{new}' for the FFD of {', '.join(owners)}"
            for name, (reason, new, owners) in repaired.items()]


def release_tree(tree: bpy.types.NodeTree | None) -> None:
    """Remove a KeyRig group nobody uses any more, and then the KeyRig groups inside it that are
    left unused: no orphaned trees pile up in the file."""
    if tree is None or tree.users or ffd_groups.TAG not in tree or tree.library is not None:
        return
    children = {node.node_tree for node in tree.nodes if node.type == "GROUP" and node.node_tree}
    bpy.data.node_groups.remove(tree)
    for child in children:
        release_tree(child)


def remove_rig(rig: Rig, keep_cage: bool = False) -> str | None:
    """Remove the modifier (and its group when unused) and, unless kept or still used by another
    FFD, the cage object and its mesh. Returns the removed cage's name."""
    tree = rig.modifier.node_group
    rig.obj.modifiers.remove(rig.modifier)
    release_tree(tree)
    cage = rig.cage
    if keep_cage or cage is None or targets_of_cage(cage):
        return None
    name, mesh = cage.name, cage.data
    bpy.data.objects.remove(cage)
    if mesh is not None and mesh.users == 0:
        bpy.data.meshes.remove(mesh)
    return name
