"""keyrig.interpolate's centripetal 3D path against its per-channel spline, on 1000 location groups
x 1000 keys (1000 objects, 3000 F-curves), both on every key of the selected objects, taken in
turn, median of 5 (after one run of each).
The target: the path within 1.3x the per-channel time."""

from __future__ import annotations

import statistics
import time

import bpy
import numpy as np

from installed import keyrig as installed_keyrig
from timing import print_ratio

GROUPS = 1000
KEYS = 1000
TARGET = 1.3
REPEAT = 5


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
    print(f"\nspatial Catmull-Rom: {GROUPS} location groups x {KEYS} keys, median of {REPEAT}")
    timings: dict[str, list[float]] = {"CHANNELS": [], "CENTRIPETAL": []}
    with bpy.context.temp_override(selected_objects=flyers):
        # Taken in turn, so that the machine's drift falls on both alike.
        for _ in range(1 + REPEAT):
            for path, samples in timings.items():
                start = time.perf_counter()
                bpy.ops.keyrig.interpolate(mode="CATMULL_ROM", path=path, scope="OBJECTS")
                samples.append(time.perf_counter() - start)
    channels, spatial = (statistics.median(samples[1:]) for samples in timings.values())
    print_ratio("interpolate(CATMULL_ROM), per channel", channels, "per channel", channels)
    print_ratio("interpolate(CATMULL_ROM, path=CENTRIPETAL)", spatial, "per channel", channels, target=TARGET)
