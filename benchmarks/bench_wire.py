"""The KeyRig Wire modifier on a 1M-vertex mesh, against Blender's own Lattice modifier (4³ points)
on the same mesh, as the reference cost of a space deformer, and three wires against one.

Each case moves one point of its deformer (a lattice point, a wire's curve point) and times the
depsgraph update that re-evaluates its own copy of the mesh; the three cases are taken in turn,
median of 9, so that the machine's drift falls on all alike. The wires run straight across the mesh
with 100 points each, every one with the radius that reaches half the vertices (the median
distance to it). The deformations differ; only the cost is compared.
"""

from __future__ import annotations

import bpy
import numpy as np

from bench_ffd import SIZE, mesh_object, random_points
from installed import keyrig as installed_keyrig
from timing import medians_in_turn, print_ratio

WIRE_POINTS = 100


def _curve(name: str, x: float, z: float) -> bpy.types.Object:
    """A POLY curve of WIRE_POINTS points along y at (x, ·, z), across the mesh."""
    data = bpy.data.curves.new(name, "CURVE")
    data.dimensions = "3D"
    spline = data.splines.new("POLY")
    spline.points.add(WIRE_POINTS - 1)
    y = np.linspace(-0.5, 0.5, WIRE_POINTS) * SIZE[1]
    spline.points.foreach_set("co", np.column_stack([np.full(WIRE_POINTS, x), y, np.full(WIRE_POINTS, z),
                                                     np.ones(WIRE_POINTS)]).astype(np.float32).ravel())
    obj = bpy.data.objects.new(name, data)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def _half_radius(keyrig, points: np.ndarray, curve: bpy.types.Object) -> float:
    """The radius within which half the points lie: their median distance to the wire."""
    spline = curve.data.splines[0]
    line = np.empty(4 * len(spline.points), np.float32)
    spline.points.foreach_get("co", line)
    line = line.reshape(-1, 4)[:, :3].astype(np.float64)
    sample = points[:: len(points) // 20_000]
    _, _, nearest = keyrig.core.wire.closest(sample, line, keyrig.core.wire.segments([len(line)], [False]))
    return float(np.median(np.linalg.norm(sample - nearest, axis=1)))


def _lattice(obj: bpy.types.Object):
    """Blender's Lattice modifier of 4³ points around the mesh; returns the nudge of one point."""
    lattice = bpy.data.lattices.new("Native")
    lattice.points_u = lattice.points_v = lattice.points_w = 4
    holder = bpy.data.objects.new("Native", lattice)
    bpy.context.scene.collection.objects.link(holder)
    holder.scale = SIZE * 1.1
    obj.modifiers.new("Lattice", "LATTICE").object = holder

    def nudge() -> None:
        lattice.points[0].co_deform.x += 1e-4
        lattice.update_tag()

    return nudge


def _wires(keyrig, obj: bpy.types.Object, points: np.ndarray, placements):
    """One wire per (x, z) placement on the mesh; returns the nudge of a point of the first."""
    curves = [_curve(f"{obj.name} Wire {index}", x, z) for index, (x, z) in enumerate(placements)]
    for curve in curves:
        radius = _half_radius(keyrig, points, curve)
        assert bpy.ops.keyrig.wire_add(curve=curve.name, target=obj.name, radius=radius) == {"FINISHED"}
    moved = curves[0].data.splines[0].points[WIRE_POINTS // 2]

    def nudge() -> None:
        moved.co.z += 1e-4
        curves[0].data.update_tag()

    return nudge


def run() -> None:
    keyrig = installed_keyrig()
    points = random_points()
    print(f"Wire modifier, {points.shape[0]:,} vertices, {WIRE_POINTS}-point wires each reaching half of "
          "them, re-evaluation after moving one point, the cases in turn, median of 9")
    bpy.ops.wm.read_homefile(use_empty=True)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    nudges = {
        "native": _lattice(mesh_object("Lattice Mesh", points)),
        "one": _wires(keyrig, mesh_object("One Wire", points), points, [(0.0, 0.0)]),
        "three": _wires(keyrig, mesh_object("Three Wires", points), points, [(0.0, 0.0), (-0.5, 0.2), (0.5, -0.2)]),
    }
    times = medians_in_turn({name: (nudge, depsgraph.update) for name, nudge in nudges.items()}, rounds=9)
    print_ratio("Blender's Lattice modifier, 4^3 points", times["native"], "native", times["native"])
    print_ratio("KeyRig Wire, one wire", times["one"], "native", times["native"], target=2.0)
    print_ratio("KeyRig Wire, three wires", times["three"], "one wire", times["one"], target=3.5)
