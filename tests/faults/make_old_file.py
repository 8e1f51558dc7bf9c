"""Write data/saved-by-4.2.blend, the file the feature ``saved_by_blender_4_2`` opens: KeyRig's
base scenes (the keyed "Ball", with an NLA strip, and "Blob" under a KeyRig FFD) as Blender 4.2
LTS saves them, before slotted actions.  Run with the oldest supported bpy, from the repository:

    .venv/bpy-4.2.23/bin/python tests/faults/make_old_file.py
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE), str(HERE.parents[1] / "tools")]

from installed import keyrig, use_private_user_resources  # noqa: E402 (needs the path above)

use_private_user_resources()

import bpy  # noqa: E402 (after the user folder is set)

import scenes  # noqa: E402

if __name__ == "__main__":
    keyrig()
    bpy.ops.wm.read_homefile(use_empty=True)
    work = Path(bpy.app.tempdir)
    scenes.base_rigged(work)
    scenes.base_anim(work)
    animation = bpy.data.objects[scenes.BALL_NAME].animation_data
    animation.nla_tracks.new().strips.new("Take", 101, animation.action).scale = 2.0
    bpy.context.scene.timeline_markers.new("Hit", frame=12)
    bpy.ops.wm.save_as_mainfile(filepath=str(HERE / "data" / "saved-by-4.2.blend"), compress=True)
