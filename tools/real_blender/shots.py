"""The screenshots the GUI session of ``make test-blender`` takes (gui_session.py runs them).

A shot is a scene, one editor showing KeyRig's sidebar tab, and optionally one operator run the
way its button runs it, so that its redo panel shows.  To add one, write a setup function that
builds the scene in the empty file each shot starts from, and append a ``Shot`` to ``SHOTS``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import bpy


@dataclass(frozen=True)
class Shot:
    """One picture: ``out/blender/<name>.png``."""

    #: The file name, without ".png".
    name: str
    #: The area type the shot's editor is switched to: "GRAPH_EDITOR", "DOPESHEET_EDITOR", "VIEW_3D".
    editor: str
    #: Builds the scene; called from a timer (no area in the context) in an empty file
    #: (``read_homefile(use_empty=True)``), add-ons enabled.
    setup: Callable[[bpy.types.Context], None]
    #: An operator run once in the editor's main region as a button runs it (INVOKE_DEFAULT, with
    #: an undo step), so its redo panel appears; "" for none.
    operator: str = ""
    #: The operator's properties.
    properties: dict = field(default_factory=dict)
    #: The sidebar tab shown.
    tab: str = "KeyRig"
    #: The regions of the editor the picture is cropped to: by default the main region ("WINDOW",
    #: which holds the redo panel) and the sidebar ("UI"); also "HEADER", "CHANNELS", "TOOLS", ...
    regions: tuple[str, ...] = ("WINDOW", "UI")
    #: Called once the window is arranged (dragging the sidebar's edge can box-select in the
    #: viewport): the selection the shot needs, made again; None when it needs none.
    select: Callable[[bpy.types.Context], None] | None = None


# A ball dropped from 4 m, bouncing lower and quicker each time, rolling along x.
BOUNCE = ((1, 4.5), (13, 0.5), (23, 2.7), (31, 0.5), (38, 1.6), (43, 0.5), (47, 0.95), (50, 0.5))


def bouncing_ball(context: bpy.types.Context) -> None:
    """A ball keyed as an animator keys it (its X and Z location, every key selected as inserted),
    the only selected object, with the current frame at the first contact."""
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.5)
    ball = context.view_layer.objects.active
    ball.name = "Ball"
    for frame, height in BOUNCE:
        ball.location = (frame / 10.0, 0.0, height)
        for axis in (0, 2):
            ball.keyframe_insert("location", index=axis, frame=frame)
    context.scene.frame_set(13)
    context.scene.frame_end = 50


#: The Retime panel's pins in the pins shot: (old frame, new frame).
PINS = ((1, 1), (13, 19), (50, 56))


def bouncing_ball_with_pins(context: bpy.types.Context) -> None:
    """The ball, with the Retime panel's pins slowing the first fall: frame 13 lands on 19."""
    bouncing_ball(context)
    for old, new in PINS:
        pin = context.scene.keyrig_retime.pins.add()
        pin.old, pin.new = old, new


def suzanne(context: bpy.types.Context) -> None:
    """Suzanne, smooth-shaded, the only selected object, ready for an FFD."""
    bpy.ops.mesh.primitive_monkey_add()
    monkey = context.view_layer.objects.active
    monkey.name = "Suzanne"
    for polygon in monkey.data.polygons:
        polygon.use_smooth = True


def face_and_brow(context: bpy.types.Context) -> None:
    """A wavy sheet "Face" and a POLY curve "Brow" over it, both selected, the curve active: ready
    for Add Wire."""
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=60, y_subdivisions=60, size=4.0)
    face = context.view_layer.objects.active
    face.name = "Face"
    curve = bpy.data.curves.new("Brow", "CURVE")
    curve.dimensions = "3D"
    spline = curve.splines.new("POLY")
    spline.points.add(3)
    for point, x in zip(spline.points, (-1.5, -0.5, 0.5, 1.5)):
        point.co = (x, 0.2 * x * x - 0.3, 0.05, 1.0)
    brow = bpy.data.objects.new("Brow", curve)
    context.scene.collection.objects.link(brow)
    face.select_set(True)
    brow.select_set(True)
    context.view_layer.objects.active = brow


def select_hand(context: bpy.types.Context) -> None:
    """The Arm's Hand the only selected bone, and the active one."""
    arm = bpy.data.objects["Arm"]
    for pose_bone in arm.pose.bones:
        selected = pose_bone.name == "Hand"
        if "select" in bpy.types.PoseBone.bl_rna.properties:  # Blender 5.0 moved it from the Bone
            pose_bone.select = selected
        else:
            pose_bone.bone.select = selected
    arm.data.bones.active = arm.data.bones["Hand"]


def swinging_arm(context: bpy.types.Context) -> None:
    """An arm (Shoulder > Elbow, connected, > Hand) swinging and bending over 48 frames, the Hand
    keyed on its location at 1, 12, 24, 36 and 48; in Pose Mode with the Hand selected, at frame 18,
    its motion trail shown 20 frames back and 30 ahead."""
    arm = bpy.data.objects.new("Arm", bpy.data.armatures.new("Arm"))
    context.scene.collection.objects.link(arm)
    context.view_layer.objects.active = arm
    arm.select_set(True)
    with context.temp_override(window=context.window_manager.windows[0], active_object=arm, object=arm):
        bpy.ops.object.mode_set(mode="EDIT")
        bones = arm.data.edit_bones
        shoulder = bones.new("Shoulder")
        shoulder.head, shoulder.tail = (0.0, 0.0, 0.0), (0.0, 0.0, 1.6)
        elbow = bones.new("Elbow")
        elbow.head, elbow.tail, elbow.parent, elbow.use_connect = (0.0, 0.0, 1.6), (0.0, 0.0, 3.0), shoulder, True
        hand = bones.new("Hand")
        hand.head, hand.tail, hand.parent = (0.0, 0.0, 3.0), (0.0, 0.0, 3.5), elbow
        bpy.ops.object.mode_set(mode="POSE")
    poses = ((1, (0.0, 0.0, -0.6), (0.4, 0.0, 0.0), (0.0, 0.0, 0.0)),
             (12, (0.5, 0.0, 0.2), (0.9, 0.0, 0.0), (0.0, 0.2, 0.3)),
             (24, (0.2, 0.0, 0.9), (0.2, 0.0, 0.0), (0.3, 0.0, 0.0)),
             (36, (-0.4, 0.0, 0.4), (1.1, 0.0, 0.0), (0.0, -0.2, -0.3)),
             (48, (0.0, 0.0, -0.6), (0.4, 0.0, 0.0), (0.0, 0.0, 0.0)))
    for frame, shoulder_turn, elbow_turn, hand_offset in poses:
        for name, turn in (("Shoulder", shoulder_turn), ("Elbow", elbow_turn)):
            pose_bone = arm.pose.bones[name]
            pose_bone.rotation_mode = "XYZ"
            pose_bone.rotation_euler = turn
            pose_bone.keyframe_insert("rotation_euler", frame=frame)
        arm.pose.bones["Hand"].location = hand_offset
        arm.pose.bones["Hand"].keyframe_insert("location", frame=frame)
    select_hand(context)
    context.scene.frame_start, context.scene.frame_end = 1, 48
    context.scene.frame_set(18)
    settings = context.scene.keyrig_trail
    settings.before, settings.after, settings.show = 20, 30, True


SHOTS = [
    Shot("graph-editor-interpolate", "GRAPH_EDITOR", bouncing_ball,
         "keyrig.interpolate", dict(mode="TCB", tension=0.3, bias=-0.3)),
    Shot("graph-editor-retime-pins", "GRAPH_EDITOR", bouncing_ball_with_pins,
         "keyrig.retime_pins", dict(pins=[dict(name="", old=old, new=new) for old, new in PINS], ease=0.3)),
    Shot("dope-sheet-retime-scale", "DOPESHEET_EDITOR", bouncing_ball,
         "keyrig.retime_scale", dict(factor=1.25)),
    Shot("dope-sheet-retime-fps", "DOPESHEET_EDITOR", bouncing_ball,
         "keyrig.retime_fps", dict(fps_to=30.0)),
    Shot("view-3d-ffd", "VIEW_3D", suzanne, "keyrig.ffd_add", dict(resolution=(3, 4, 5), basis="BERNSTEIN")),
    Shot("view-3d-wire", "VIEW_3D", face_and_brow, "keyrig.wire_add", dict(radius=0.6, scale=1.2)),
    Shot("view-3d-trail", "VIEW_3D", swinging_arm, select=select_hand),
]
