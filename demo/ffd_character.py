"""The FFD character demo: a small character of five objects (body, head, two eyes and a hat)
under one shared 3×3×4 Bernstein cage, squashed by a bone: the cage's Armature modifier follows a
bone "Squash" whose weight grows up the cage, so the top comes down and spreads while the feet stay
put. A rest copy stands beside it; the squash is keyed (frames 1, 12 and 24) in demo.blend's scene
"FFD Character", and rendered at its deepest."""

from __future__ import annotations

from pathlib import Path
from types import ModuleType

import bpy
import numpy as np

import stage

RESOLUTION = (3, 3, 4)
SQUASH_FRAME = 12


def _primitive(add, name: str, location, scale=(1.0, 1.0, 1.0), **options) -> bpy.types.Object:
    add(location=location, **options)
    obj = bpy.context.active_object
    obj.name = obj.data.name = name
    obj.scale = scale
    for polygon in obj.data.polygons:
        polygon.use_smooth = True
    return obj


def build_character(prefix: str, x: float, materials: dict) -> list[bpy.types.Object]:
    """The character's five objects, standing on the floor at (x, 0)."""
    sphere, cone = bpy.ops.mesh.primitive_uv_sphere_add, bpy.ops.mesh.primitive_cone_add
    parts = [
        stage.give(_primitive(sphere, f"{prefix} Body", (x, 0.0, 1.05), (0.85, 0.75, 1.05), segments=48,
                              ring_count=24), materials["body"]),
        stage.give(_primitive(sphere, f"{prefix} Head", (x, 0.0, 2.55), (0.62, 0.6, 0.58), segments=48,
                              ring_count=24), materials["body"]),
        stage.give(_primitive(cone, f"{prefix} Hat", (x, 0.0, 3.35), (0.5, 0.5, 0.45), vertices=48),
                   materials["hat"]),
    ]
    for side in (-1.0, 1.0):
        parts.append(stage.give(_primitive(sphere, f"{prefix} Eye {'L' if side < 0 else 'R'}",
                                           (x + 0.22 * side, -0.52, 2.68), (0.13, 0.08, 0.15), segments=24,
                                           ring_count=12), materials["eye"]))
    for obj in parts:
        subdivision = obj.modifiers.new("Subdivision", "SUBSURF")
        subdivision.levels = subdivision.render_levels = 1
    return parts


def squash_rig(scene: bpy.types.Scene, cage: bpy.types.Object, x: float) -> bpy.types.Object:
    """An armature with the bone "Squash" standing at (x, 0, 0), driving the cage through an
    Armature modifier with weights from 0 at the cage's foot to 1 at its top (growing with the
    square of the height; the rest of each point's weight is on the still bone "Base"); the
    squash keyed at frames 1 (rest), SQUASH_FRAME and 24 (rest)."""
    data = bpy.data.armatures.new("Squash Rig")
    rig = bpy.data.objects.new("Squash Rig", data)
    scene.collection.objects.link(rig)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="EDIT")
    # Blender's Armature modifier normalises the weights, so the part of each point that stays put
    # is weighted to a second bone that never moves.
    for name in ("Squash", "Base"):
        bone = data.edit_bones.new(name)
        bone.head, bone.tail = (x, 0.0, 0.0), (x, 0.0, 1.0)
    bpy.ops.object.mode_set(mode="OBJECT")
    heights = np.array([(cage.matrix_world @ vertex.co).z for vertex in cage.data.vertices])
    # Squared, so the lowest layers barely follow: a Bernstein cage is global, and every moved layer
    # pulls on the feet a little.
    weights = ((heights - heights.min()) / np.ptp(heights)) ** 2
    squash, base = cage.vertex_groups.new(name="Squash"), cage.vertex_groups.new(name="Base")
    for index, weight in enumerate(weights):
        squash.add([index], float(weight), "REPLACE")
        base.add([index], float(1.0 - weight), "REPLACE")
    modifier = cage.modifiers.new("Armature", "ARMATURE")
    modifier.object = rig
    pose = rig.pose.bones["Squash"]
    # Bone space: y runs along the bone, up the character.
    for frame, scale in ((1, (1.0, 1.0, 1.0)), (SQUASH_FRAME, (1.4, 0.62, 1.4)), (24, (1.0, 1.0, 1.0))):
        pose.scale = scale
        pose.keyframe_insert("scale", frame=frame)
    return rig


def build_character_scene(keyrig: ModuleType) -> bpy.types.Scene:
    """The scene "FFD Character" in the demo file. Returns it; the current scene stays current."""
    home = bpy.context.window.scene
    scene = bpy.data.scenes.new("FFD Character")
    bpy.context.window.scene = scene
    try:
        materials = {"body": stage.material("Body", (0.85, 0.36, 0.12)),
                     "hat": stage.material("Hat", (0.1, 0.25, 0.62), roughness=0.6),
                     "eye": stage.material("Eye", (0.9, 0.9, 0.88), roughness=0.15)}
        build_character("Rest", -1.7, materials)
        squashed = build_character("Squashed", 1.7, materials)
        for obj in scene.objects:
            obj.select_set(obj in squashed)
        bpy.context.view_layer.objects.active = squashed[0]
        result = bpy.ops.keyrig.ffd_add(resolution=RESOLUTION, shared=True, orientation="WORLD", padding=0.08)
        if result != {"FINISHED"}:
            raise RuntimeError(f"keyrig.ffd_add returned {result}")
        cage = keyrig.ffd_rig.cage_of(keyrig.ffd_rig.find_modifier(squashed[0]))
        squash_rig(scene, cage, 1.7)
        stage.set_stage(scene, (0.0, -13.0, 5.2), (74.0, 0.0, 0.0), lens=45.0)
        scene.frame_start, scene.frame_end = 1, 24
        scene.frame_set(SQUASH_FRAME)
    finally:
        bpy.context.window.scene = home
    return scene


def render_character(scene: bpy.types.Scene, path: Path) -> Path:
    """The scene at its deepest squash (made the window's scene while it renders, so the frame's
    animation is evaluated)."""
    home = bpy.context.window.scene
    bpy.context.window.scene = scene
    try:
        scene.frame_set(SQUASH_FRAME)
        return stage.render(scene, path)
    finally:
        bpy.context.window.scene = home
