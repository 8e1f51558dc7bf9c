"""The KeyRig FFD modifier on a 1M-vertex mesh, against Blender's own Lattice modifier, and baking
it against PyGeM's algorithm written straightforwardly in numpy.

Evaluation: each case moves one control point and times the depsgraph update that re-evaluates
the mesh, median of 7; Blender's Lattice modifier on the same mesh, with the same number of points
per axis, is timed the same way in the same process. (The two are different deformations: the
native one is local, at most 4³ points per vertex; only the cost is compared.)

Baking: keyrig.ffd_bake_shape_key reads the modifier's evaluated positions back into a new shape
key. The floor it races is PyGeM's FFD (mathLab/PyGeM, pygem/ffd.py) as written there: Bernstein
weights per axis from binomials and powers, then one accumulation per control point over all
points, then the same shape-key write.
"""

from __future__ import annotations

from math import comb

import bpy
import numpy as np

from installed import keyrig as installed_keyrig
from timing import median_seconds, print_ratio

VERTICES = 1_000_000
SIZE = np.array([2.0, 3.0, 1.0])


def random_points() -> np.ndarray:
    return np.random.default_rng(0).uniform(-0.5, 0.5, (VERTICES, 3)) * SIZE


def mesh_object(name: str, points: np.ndarray) -> bpy.types.Object:
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(points))
    mesh.attributes["position"].data.foreach_set("vector", points.astype(np.float32).ravel())
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def evaluate_after(change) -> float:
    """The median time of a depsgraph update after `change()`, which tags one control point."""
    depsgraph = bpy.context.evaluated_depsgraph_get()

    def step() -> None:
        change()
        depsgraph.update()

    return median_seconds(step, repeat=7)


def native_lattice(obj: bpy.types.Object, points_per_axis: int) -> float:
    lattice = bpy.data.lattices.new("Native")
    lattice.points_u = lattice.points_v = lattice.points_w = points_per_axis
    holder = bpy.data.objects.new("Native", lattice)
    bpy.context.scene.collection.objects.link(holder)
    holder.scale = SIZE * 1.1
    modifier = obj.modifiers.new("Lattice", "LATTICE")
    modifier.object = holder

    def nudge() -> None:
        lattice.points[0].co_deform.x += 1e-4
        lattice.update_tag()

    seconds = evaluate_after(nudge)
    obj.modifiers.remove(modifier)
    return seconds


def _keyrig(keyrig, obj: bpy.types.Object, count: int) -> float:
    assert bpy.ops.keyrig.ffd_add(resolution=(count,) * 3, target=obj.name) == {"FINISHED"}
    modifier = keyrig.ffd_rig.find_modifier(obj)
    cage = keyrig.ffd_rig.cage_of(modifier)

    def nudge() -> None:
        cage.data.vertices[0].co.x += 1e-4
        cage.data.update()

    return evaluate_after(nudge)


def pygem_ffd(points: np.ndarray, origin: np.ndarray, lengths: np.ndarray, displacements: np.ndarray) -> np.ndarray:
    """PyGeM's FFD.__call__, straightforwardly: map into the unit box, Bernstein weights
    C(n, i)·x^i·(1 − x)^(n − i) per axis, then for every control point (i, j, k) add
    b_i(x)·b_j(y)·b_k(z)·μ_ijk over all points; μ is in box units, so scale back at the end."""
    local = (points - origin) / lengths
    counts = displacements.shape[:3]
    weights = []
    for axis, count in enumerate(counts):
        n = count - 1
        x = local[:, axis]
        weights.append([comb(n, i) * x**i * (1 - x) ** (n - i) for i in range(count)])
    shift = np.zeros_like(points)
    for i in range(counts[0]):
        for j in range(counts[1]):
            for k in range(counts[2]):
                weight = weights[0][i] * weights[1][j] * weights[2][k]
                shift += weight[:, None] * displacements[i, j, k]
    return points + shift * lengths


def _bake(keyrig, obj: bpy.types.Object, points: np.ndarray) -> None:
    modifier = keyrig.ffd_rig.find_modifier(obj)
    rig = keyrig.ffd_rig.Rig.of(obj, modifier)
    cage = rig.cage
    moved = keyrig.ffd_geometry.positions(cage.data)
    moved += np.random.default_rng(1).normal(0, 0.05, moved.shape)
    keyrig.ffd_geometry.write_positions(cage.data, moved)
    obj.shape_key_add(name="Basis")

    def keyrig_bake() -> None:
        assert bpy.ops.keyrig.ffd_bake_shape_key(target=obj.name, keep_modifier=True) == {"FINISHED"}
        obj.shape_key_remove(obj.data.shape_keys.key_blocks["KeyRig FFD"])

    lattice = rig.lattice
    displacements = ((moved - keyrig.ffd_rig.cage_points(cage)[1]).reshape(*lattice.shape, 3)
                     / np.linalg.norm(lattice.axes, axis=1))

    def numpy_bake() -> None:
        positions = pygem_ffd(points, lattice.origin, np.linalg.norm(lattice.axes, axis=1), displacements)
        key = obj.shape_key_add(name="PyGeM", from_mix=False)
        key.points.foreach_set("co", positions.astype(np.float32).ravel())
        obj.shape_key_remove(key)

    reference = pygem_ffd(points[:1000], lattice.origin, np.linalg.norm(lattice.axes, axis=1), displacements)
    agree = np.abs(reference - keyrig.core.ffd.deform(lattice, keyrig.ffd_rig.control_points(rig), points[:1000])).max()
    # The same deformation, to the float32 the cage is stored in.
    assert agree < 1e-6 * np.linalg.norm(lattice.axes, axis=1).max(), agree
    floor = median_seconds(numpy_bake, repeat=3)
    print_ratio("PyGeM's algorithm in numpy + shape key write", floor, "PyGeM", floor)
    seconds = median_seconds(keyrig_bake, repeat=3)
    # 5x as fast as PyGeM's algorithm or better (0.2x its time).
    print_ratio("keyrig.ffd_bake_shape_key (4^3)", seconds, "PyGeM", floor, target=0.2)


def run() -> None:
    keyrig = installed_keyrig()
    bpy.ops.wm.read_homefile(use_empty=True)
    points = random_points()
    print(f"FFD modifier, {VERTICES:,} vertices, re-evaluation after moving one point, median of 7")
    for count in (2, 4, 6):
        bpy.ops.wm.read_homefile(use_empty=True)
        obj = mesh_object("Mesh", points)
        native = native_lattice(obj, count)
        print_ratio(f"Blender's Lattice modifier, {count}^3 points", native, "native", native)
        seconds = _keyrig(keyrig, obj, count)
        print_ratio(f"KeyRig FFD (Bernstein), {count}^3 points", seconds, "native", native,
                    target=0.5 if count == 4 else None)
        if count == 4:
            print("baking the 4^3 FFD into a shape key, median of 3")
            _bake(keyrig, obj, points)
