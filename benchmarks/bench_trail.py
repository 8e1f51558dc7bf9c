"""Motion trails: the core's path of a bone 10 deep in an unconstrained, animated chain over 1000
frames (reading its keys included) against stepping the same frames through ``frame_set``; one
trail key edit on a 1000-key curve (the keys moved, the trail recomputed) against one frame at
60 Hz; and the vertex data the draw handler builds for 10 trails of 250 frames. Medians, taken
in turn. The GPU draw call itself needs a window: the GUI session (tools/real_blender) times it.

Stepping is timed in a scene of the armature alone, where a frame costs least, and with the
armature deforming a mesh, as in a character's scene.

Targets: the core trail at least 20x faster than stepping, an edit within 16 ms."""

from __future__ import annotations

import importlib

import bpy
import numpy as np

from installed import keyrig as installed_keyrig
from timing import medians_in_turn, print_ratio, print_speedup

DEPTH = 10
FRAMES = 1000
KEYS = 1000
SKIN = 20000
FRAME_BUDGET = 1 / 60


def _chain(keyrig) -> bpy.types.Object:
    """An animated armature with a DEPTH-bone chain, each bone keyed every 20 frames on location,
    Euler rotation and scale."""
    rng = np.random.default_rng(3)
    armature = bpy.data.objects.new("Rig", bpy.data.armatures.new("Rig"))
    bpy.context.scene.collection.objects.link(armature)
    bpy.context.view_layer.objects.active = armature
    bpy.ops.object.mode_set(mode="EDIT")
    parent = None
    for index in range(DEPTH):
        bone = armature.data.edit_bones.new(f"Bone{index}")
        bone.head, bone.tail = (0.0, 0.0, float(index)), (0.1, 0.0, index + 1.0)
        bone.parent = parent
        parent = bone
    bpy.ops.object.mode_set(mode="OBJECT")
    for pose_bone in armature.pose.bones:
        pose_bone.rotation_mode = "XYZ"
    frames = np.arange(1.0, FRAMES + 1.0, 20.0)
    for index in range(DEPTH):
        path = f'pose.bones["Bone{index}"]'
        for prop, spread, base in (("location", 0.2, 0.0), ("rotation_euler", 0.3, 0.0), ("scale", 0.1, 1.0)):
            for axis in range(3):
                keyrig.anim_data.insert_keys(armature, f"{path}.{prop}", axis, frames,
                                             base + spread * rng.normal(size=len(frames)))
    for axis in range(3):
        keyrig.anim_data.insert_keys(armature, "location", axis, frames, rng.normal(size=len(frames)))
    return armature


def _skin(armature: bpy.types.Object) -> bpy.types.Object:
    """A SKIN-vertex grid around the chain, each vertex weighted to the bone at its height, under
    an Armature modifier: what frame_set evaluates in a character's scene."""
    side = int(np.sqrt(SKIN / DEPTH))
    grid = np.stack(np.meshgrid(np.linspace(-0.5, 0.5, side), np.linspace(-0.5, 0.5, side)), -1).reshape(-1, 2)
    points = np.concatenate([np.column_stack([grid, np.full(len(grid), level + 0.5)]) for level in range(DEPTH)])
    mesh = bpy.data.meshes.new("Skin")
    mesh.vertices.add(len(points))
    mesh.vertices.foreach_set("co", points.astype(np.float32).ravel())
    skin = bpy.data.objects.new("Skin", mesh)
    bpy.context.scene.collection.objects.link(skin)
    for level in range(DEPTH):
        skin.vertex_groups.new(name=f"Bone{level}").add(range(level * len(grid), (level + 1) * len(grid)), 1.0,
                                                         "REPLACE")
    skin.modifiers.new("Armature", "ARMATURE").object = armature
    return skin


def _edited(keyrig) -> bpy.types.Object:
    """An object whose location is keyed on KEYS frames."""
    rng = np.random.default_rng(5)
    ball = bpy.data.objects.new("Ball", None)
    bpy.context.scene.collection.objects.link(ball)
    frames = np.arange(1.0, KEYS + 1.0)
    for axis in range(3):
        keyrig.anim_data.insert_keys(ball, "location", axis, frames, np.cumsum(rng.normal(size=KEYS)))
    return ball


def run() -> None:
    keyrig = installed_keyrig()
    trails = importlib.import_module(keyrig.__name__ + ".trails")
    trail_keys = importlib.import_module(keyrig.__name__ + ".trail_keys")
    overlay = importlib.import_module(keyrig.__name__ + ".trail_overlay")
    bpy.ops.wm.read_homefile(use_empty=True)
    scene, layer = bpy.context.scene, bpy.context.view_layer
    armature = _chain(keyrig)
    tip = f"Bone{DEPTH - 1}"
    frames = np.arange(1.0, FRAMES + 1.0)
    assert trails.inexact(armature, tip) == ""
    exact = trails.path(scene, layer, armature, tip, frames)[0]
    assert np.abs(exact - trails.stepped(scene, layer, armature, tip, frames)).max() < 1e-4
    nothing = lambda: None  # noqa: E731 (nothing to prepare)
    print(f"\nmotion trail of a bone {DEPTH} deep over {FRAMES} frames, median of 5")
    for scene_kind in ("the armature alone", f"the armature deforming a {SKIN}-vertex mesh"):
        if scene_kind != "the armature alone":
            _skin(armature)
        times = medians_in_turn({
            "core": (nothing, lambda: trails.path(scene, layer, armature, tip, frames)),
            "stepped": (nothing, lambda: trails.stepped(scene, layer, armature, tip, frames)),
        }, rounds=5)
        print(f" in a scene of {scene_kind}:")
        print_ratio("frame_set on every frame", times["stepped"], "stepping", times["stepped"])
        print_speedup("core trail (keys read, forward kinematics)", times["core"], "stepping", times["stepped"],
                      target=20)

    ball = _edited(keyrig)
    scene.frame_set(500)
    settings = scene.keyrig_trail
    settings.before, settings.after = 125, 124
    move = trail_keys.find(scene, "Ball", "", 500.0)
    trail_keys.prepare(move, bpy.context)
    offsets = iter(np.random.default_rng(1).normal(size=(100, 3)))

    def edit() -> None:
        trail_keys.preview(move, next(offsets))
        overlay.compute(scene, ball, "")

    colours = {"before": (0, 0, 1, 1), "after": (1, 0, 0, 1), "key": (1, 1, 1, 1), "hover": (1, 1, 0, 1),
               "current": (0, 1, 0, 1)}
    shown = [overlay.compute(scene, armature, f"Bone{index}") for index in range(DEPTH)]
    times = medians_in_turn({
        "edit": (nothing, edit),
        "draw": (nothing, lambda: [overlay.vertex_data(item, 500.0, colours, False) for item in shown]),
    }, rounds=9)
    move.restore()
    print(f"\ntrail edits: one key of a {KEYS}-key curve moved and its 250-frame trail recomputed; draw data of"
          f" {DEPTH} trails of 250 frames; median of 9")
    print_ratio("one key moved, trail recomputed", times["edit"], "60 Hz frame", FRAME_BUDGET, target=1.0)
    print_ratio("vertex data for 10 trails (CPU side of a redraw)", times["draw"], "60 Hz frame", FRAME_BUDGET)
