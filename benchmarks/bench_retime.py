"""keyrig.retime_pins on 1000 F-curves × 1000 keys, against the foreach floor.

The floor reads and writes the same arrays the retime must move (co and both handles of every key)
with one foreach_get and one foreach_set each, and does nothing else: no retime can be faster.
"""

from __future__ import annotations

import bpy
import numpy as np

from bench_interpolate import KEYS, keyed_object
from installed import keyrig as installed_keyrig
from timing import median_seconds, print_ratio

PINS = (
    {"name": "start", "old": 0.0, "new": 0.0},
    {"name": "slow in", "old": 500.0, "new": 650.0},
    {"name": "end", "old": 1500.0, "new": 1700.0},
)


def _floor(fcurves) -> None:
    for fcurve in fcurves:
        points = fcurve.keyframe_points
        buffer = np.empty(2 * len(points), dtype=np.float32)
        for name in ("co", "handle_left", "handle_right"):
            points.foreach_get(name, buffer)
            points.foreach_set(name, buffer)


def run() -> None:
    keyrig = installed_keyrig()
    bpy.ops.wm.read_homefile(use_empty=True)
    holder = keyed_object(keyrig)
    _, fcurves, _ = keyrig.anim_data.assigned_action(holder)
    print(f"retime by pins, {len(fcurves)} F-curves x {KEYS} keys, median of 5")
    floor = median_seconds(lambda: _floor(fcurves), repeat=5)
    print_ratio("foreach floor (read + write co and handles)", floor, "floor", floor)
    # Alternate the map and its inverse so the keys stay in range run after run.
    inverse = tuple(dict(pin, old=pin["new"], new=pin["old"]) for pin in PINS)
    state = {"forward": True}

    def retime(measure: bool) -> None:
        bpy.ops.keyrig.retime_pins(pins=list(PINS if state["forward"] else inverse), scope="OBJECTS", measure=measure)
        state["forward"] = not state["forward"]

    for measure in (True, False):
        seconds = median_seconds(lambda: retime(measure), repeat=5)
        print_ratio(f"keyrig.retime_pins(measure={measure})", seconds, "floor", floor)
