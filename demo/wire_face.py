"""The wire demo: a face-like head with two KeyRig wires, a brow wire raised and a lip wire bent into
a smile, beside a rest copy, in demo.blend's scene "Wire Face", and rendered with Cycles. Thin
tubes show where each wire's curve now runs (the wires themselves are plain curves)."""

from __future__ import annotations

from pathlib import Path
from types import ModuleType

import bpy
import numpy as np

import stage

#: Head centre height and the two heads' x.
HEIGHT = 1.3
PLACES = {"Rest": -1.05, "Wired": 1.05}

#: The head's semi-axes (a scaled UV sphere).
AXES = (0.72, 0.68, 0.9)

#: Each wire: its points across the face, as (x, z) relative to the head's centre (on the surface),
#: its radius, and how each point moves.
BROW = ([(-0.38, 0.3), (-0.13, 0.36), (0.13, 0.36), (0.38, 0.3)], 0.24,
        [(0.0, -0.05, 0.08), (0.0, -0.1, 0.18), (0.0, -0.1, 0.18), (0.0, -0.05, 0.08)])
LIP = ([(-0.3, -0.32), (0.0, -0.38), (0.3, -0.32)], 0.2,
       [(0.04, -0.04, 0.15), (0.0, -0.02, -0.04), (-0.04, -0.04, 0.15)])


def on_face(x: float, z: float, lift: float = 0.0) -> tuple[float, float, float]:
    """The point of the head's front at (x, z) from its centre, `lift` in front of it."""
    a, b, c = AXES
    depth = b * max(0.0, 1.0 - (x / a) ** 2 - (z / c) ** 2) ** 0.5
    return (x, -depth - lift, z)


def _head(prefix: str, x: float, materials: dict) -> bpy.types.Object:
    bpy.ops.mesh.primitive_uv_sphere_add(segments=64, ring_count=32, location=(x, 0.0, HEIGHT))
    head = bpy.context.active_object
    head.name = head.data.name = f"{prefix} Head"
    head.scale = AXES
    for polygon in head.data.polygons:
        polygon.use_smooth = True
    stage.give(head, materials["skin"])
    subdivision = head.modifiers.new("Subdivision", "SUBSURF")
    subdivision.levels = subdivision.render_levels = 1
    for side in (-1.0, 1.0):
        ex, ey, ez = on_face(side * 0.22, 0.1, lift=-0.06)
        bpy.ops.mesh.primitive_uv_sphere_add(segments=32, ring_count=16, radius=0.1,
                                             location=(x + ex, ey, HEIGHT + ez))
        eye = bpy.context.active_object
        eye.name = eye.data.name = f"{prefix} Eye {'L' if side < 0 else 'R'}"
        for polygon in eye.data.polygons:
            polygon.use_smooth = True
        stage.give(eye, materials["eye"])
    return head


def _curve(name: str, x: float, points) -> bpy.types.Object:
    data = bpy.data.curves.new(name, "CURVE")
    data.dimensions = "3D"
    data.resolution_u = 8
    spline = data.splines.new("BEZIER")
    spline.bezier_points.add(len(points) - 1)
    for point, (px, pz) in zip(spline.bezier_points, points):
        _, py, _ = on_face(px, pz)
        point.co = (x + px, py, HEIGHT + pz)
        point.handle_left_type = point.handle_right_type = "AUTO"
    obj = bpy.data.objects.new(name, data)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def _tube(curve: bpy.types.Object, found: bpy.types.Material) -> None:
    """A thin tube along the curve's shape now, to show the wire in the render."""
    tube = bpy.data.objects.new(f"{curve.name} Tube", curve.data.copy())
    tube.data.bevel_depth = 0.008
    tube.data.bevel_resolution = 2
    bpy.context.scene.collection.objects.link(tube)
    stage.give(tube, found)


def build_wire_scene(keyrig: ModuleType) -> bpy.types.Scene:
    """The scene "Wire Face" in the demo file. Returns it; the current scene stays current."""
    home = bpy.context.window.scene
    scene = bpy.data.scenes.new("Wire Face")
    bpy.context.window.scene = scene
    try:
        materials = {"skin": stage.material("Skin", (0.8, 0.55, 0.42), roughness=0.55),
                     "eye": stage.material("Eye", (0.9, 0.9, 0.88), roughness=0.15),
                     "wire": stage.material("Wire", (0.9, 0.12, 0.08), roughness=0.3)}
        _head("Rest", PLACES["Rest"], materials)
        head = _head("Wired", PLACES["Wired"], materials)
        x = PLACES["Wired"]
        for name, (points, radius, moves) in (("Brow Wire", BROW), ("Lip Wire", LIP)):
            curve = _curve(name, x, points)
            for obj in scene.objects:
                obj.select_set(obj in (head, curve))
            bpy.context.view_layer.objects.active = curve
            result = bpy.ops.keyrig.wire_add(radius=radius)
            if result != {"FINISHED"}:
                raise RuntimeError(f"keyrig.wire_add returned {result}")
            for point, move in zip(curve.data.splines[0].bezier_points, moves):
                point.co = tuple(np.array(point.co) + move)
            _tube(curve, materials["wire"])
        stage.set_stage(scene, (2.6, -6.9, 2.3), (82.0, 0.0, 20.0), lens=50.0)
    finally:
        bpy.context.window.scene = home
    return scene


def render_wire(scene: bpy.types.Scene, path: Path) -> Path:
    home = bpy.context.window.scene
    bpy.context.window.scene = scene
    try:
        return stage.render(scene, path)
    finally:
        bpy.context.window.scene = home
