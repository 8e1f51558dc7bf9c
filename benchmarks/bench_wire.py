"""The KeyRig Wire modifier on a 1M-vertex mesh, against Blender's own Lattice modifier (4³ points)
on the same mesh, as the reference cost of a space deformer, and three wires against one.

Each case moves one point of a wire's curve and times the depsgraph update that re-evaluates the
mesh, median of 7. The wires run straight across the mesh with 100 points each, every one with the
radius that reaches half the vertices (the median distance to it). The deformations differ; only
the cost is compared.
"""

from __future__ import annotations

import bpy
import numpy as np

from bench_ffd import SIZE, evaluate_after, mesh_object, native_lattice, random_points
from installed import keyrig as installed_keyrig
from timing import print_ratio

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


def _wires(keyrig, obj: bpy.types.Object, points: np.ndarray, placements) -> float:
    """Bind one wire per (x, z) placement, then time moving a point of the first."""
    curves = [_curve(f"Wire {index}", x, z) for index, (x, z) in enumerate(placements)]
    for curve in curves:
        radius = _half_radius(keyrig, points, curve)
        assert bpy.ops.keyrig.wire_add(curve=curve.name, target=obj.name, radius=radius) == {"FINISHED"}
    moved = curves[0].data.splines[0].points[WIRE_POINTS // 2]

    def nudge() -> None:
        moved.co.z += 1e-4
        curves[0].data.update_tag()

    return evaluate_after(nudge)


def run() -> None:
    keyrig = installed_keyrig()
    points = random_points()
    print(f"Wire modifier, {points.shape[0]:,} vertices, {WIRE_POINTS}-point wires each reaching half of "
          "them, re-evaluation after moving one wire point, median of 7")
    bpy.ops.wm.read_homefile(use_empty=True)
    obj = mesh_object("Mesh", points)
    native = native_lattice(obj, 4)
    print_ratio("Blender's Lattice modifier, 4^3 points", native, "native", native)
    one = _wires(keyrig, obj, points, [(0.0, 0.0)])
    print_ratio("KeyRig Wire, one wire", one, "native", native, target=2.0)
    bpy.ops.wm.read_homefile(use_empty=True)
    obj = mesh_object("Mesh", points)
    three = _wires(keyrig, obj, points, [(0.0, 0.0), (-0.5, 0.2), (0.5, -0.2)])
    print_ratio("KeyRig Wire, three wires", three, "one wire", one, target=3.5)
