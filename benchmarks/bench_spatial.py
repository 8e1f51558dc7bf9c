"""keyrig.interpolate's centripetal 3D path against its per-channel spline, on 1000 location groups
x 1000 keys (1000 objects, 3000 F-curves), both on every key of the selected objects, median of 3.
The target: the path within 1.3x the per-channel time."""

from __future__ import annotations

import bpy
import numpy as np

from installed import keyrig as installed_keyrig
from timing import median_seconds, print_ratio

GROUPS = 1000
KEYS = 1000
TARGET = 1.3


def _flyers(keyrig) -> list[bpy.types.Object]:
    rng = np.random.default_rng(7)
    frames = 1.0 + np.cumsum(rng.uniform(0.5, 3.0, KEYS))
    flyers = []
    for index in range(GROUPS):
        flyer = bpy.data.objects.new(f"Flyer{index:04d}", None)
        bpy.context.scene.collection.objects.link(flyer)
        path = np.cumsum(rng.normal(size=(KEYS, 3)), axis=0)
        for axis in range(3):
            keyrig.anim_data.insert_keys(flyer, "location", axis, frames, path[:, axis])
        flyers.append(flyer)
    return flyers


def run() -> None:
    keyrig = installed_keyrig()
    bpy.ops.wm.read_homefile(use_empty=True)
    flyers = _flyers(keyrig)
    print(f"\nspatial Catmull-Rom: {GROUPS} location groups x {KEYS} keys, median of 3")
    with bpy.context.temp_override(selected_objects=flyers):
        def per_channel() -> None:
            bpy.ops.keyrig.interpolate(mode="CATMULL_ROM", scope="OBJECTS")

        def centripetal() -> None:
            bpy.ops.keyrig.interpolate(mode="CATMULL_ROM", path="CENTRIPETAL", scope="OBJECTS")

        channels = median_seconds(per_channel, repeat=3)
        spatial = median_seconds(centripetal, repeat=3)
    print_ratio("interpolate(CATMULL_ROM), per channel", channels, "per channel", channels)
    print_ratio("interpolate(CATMULL_ROM, path=CENTRIPETAL)", spatial, "per channel", channels, target=TARGET)
