"""The FFD demo: Suzanne under the notes' lattice of degrees (2, 3, 4) (3×4×5 = 60 control points),
bent and twisted by moving the cage, beside an undeformed copy; rendered with Cycles on the CPU,
denoised, on the demo's stage."""

from __future__ import annotations

from pathlib import Path
from types import ModuleType

import bpy
import numpy as np

import stage

DEGREES = (2, 3, 4)


def _monkey(name: str, location: tuple[float, float, float], collection) -> bpy.types.Object:
    mesh = bpy.data.meshes.new(name)
    template = bpy.data.objects.new("Template", mesh)
    bpy.context.scene.collection.objects.link(template)
    bpy.context.view_layer.objects.active = template
    bpy.ops.mesh.primitive_monkey_add(location=(0.0, 0.0, 0.0))
    monkey = bpy.context.active_object
    bpy.data.objects.remove(template)
    monkey.name = name
    monkey.location = location
    for polygon in monkey.data.polygons:
        polygon.use_smooth = True
    subdivision = monkey.modifiers.new("Subdivision", "SUBSURF")
    subdivision.levels = subdivision.render_levels = 2
    for other in bpy.context.scene.collection.objects:
        if other is not monkey:
            other.select_set(False)
    if collection is not bpy.context.scene.collection:
        bpy.context.scene.collection.objects.unlink(monkey)
        collection.objects.link(monkey)
    return monkey


def bend(keyrig: ModuleType, cage: bpy.types.Object) -> None:
    """Move the cage: layers up the monkey's height (u) lean sideways and twist more the higher
    they are, and the middle layers swell: one smooth, global bend, as a Bernstein lattice gives."""
    l, m, n = DEGREES
    points = keyrig.ffd_geometry.positions(cage.data)
    centre = points.mean(axis=0)
    for i in range(l + 1):
        for j in range(m + 1):
            for k in range(n + 1):
                index = (i * (m + 1) + j) * (n + 1) + k
                height = k / n
                x, y = points[index, :2] - centre[:2]
                x *= 1.0 + 0.45 * np.sin(np.pi * height)
                angle = 0.7 * height
                points[index, 0] = centre[0] + x * np.cos(angle) - y * np.sin(angle) + 0.9 * height**2
                points[index, 1] = centre[1] + x * np.sin(angle) + y * np.cos(angle)
    keyrig.ffd_geometry.write_positions(cage.data, points)


def build_ffd_scene(keyrig: ModuleType) -> bpy.types.Scene:
    """A scene "FFD" in the demo file: a deformed Suzanne with its cage, an undeformed one, a
    camera and a light. Returns the scene; the current scene stays current."""
    home = bpy.context.window.scene
    scene = bpy.data.scenes.new("FFD")
    bpy.context.window.scene = scene
    try:
        original = _monkey("Suzanne (rest)", (-1.4, 0.0, 0.0), scene.collection)
        deformed = _monkey("Suzanne (FFD)", (1.4, 0.0, 0.0), scene.collection)
        original.select_set(False)
        deformed.select_set(True)
        bpy.context.view_layer.objects.active = deformed
        result = bpy.ops.keyrig.ffd_add(resolution=[degree + 1 for degree in DEGREES], basis="BERNSTEIN",
                                        padding=0.05)
        if result != {"FINISHED"}:
            raise RuntimeError(f"keyrig.ffd_add returned {result}")
        # The cage deforms the subdivided surface: put the FFD after the subdivision.
        deformed.modifiers.move(1, 0)
        bend(keyrig, keyrig.ffd_rig.cage_of(keyrig.ffd_rig.find_modifier(deformed)))
        rest_clay, bent_clay = stage.material("Clay", (0.55, 0.56, 0.6)), stage.material("Bent", (0.8, 0.42, 0.16))
        stage.give(original, rest_clay)
        stage.give(deformed, bent_clay)
        stage.set_stage(scene, (0.3, -9.0, 2.2), (78.0, 0.0, 0.0), lens=40.0, floor_height=-1.15)
    finally:
        bpy.context.window.scene = home
    return scene


def render_ffd(scene: bpy.types.Scene, path: Path) -> Path:
    """Cycles on the CPU, denoised (stage.render)."""
    return stage.render(scene, path)
