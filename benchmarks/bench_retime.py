"""The retime operators on both shapes of animation (1000 x 1000 and 10000 x 100), against the
retime floor.

The floor reads and writes the arrays every retime must move (co and both handles of every key)
with one foreach_get and one foreach_set each, and does nothing else: no retime can be faster.
Each operator alternates a map and its inverse, so the keys stay in range run after run.
"""

from __future__ import annotations

import bpy
import numpy as np

from bench_interpolate import shapes
from installed import keyrig as installed_keyrig
from timing import median_seconds, print_ratio

PINS = (
    {"name": "start", "old": 0.0, "new": 0.0},
    {"name": "slow in", "old": 100.0, "new": 130.0},
    {"name": "end", "old": 300.0, "new": 340.0},
)
REPEAT = 5
#: retime_pins(measure=False) and retime_fps within this ratio of the floor; measuring, within
#: MEASURED_TARGET.
TARGET = 1.3
MEASURED_TARGET = 2.0


def _floor(fcurves) -> None:
    for fcurve in fcurves:
        points = fcurve.keyframe_points
        buffer = np.empty(2 * len(points), dtype=np.float32)
        for name in ("co", "handle_left", "handle_right"):
            points.foreach_get(name, buffer)
            points.foreach_set(name, buffer)


def _alternating(forward, backward):
    """A callable running ``forward`` and ``backward`` in turn."""
    state = {"forward": True}

    def step() -> None:
        (forward if state["forward"] else backward)()
        state["forward"] = not state["forward"]

    return step


def run() -> None:
    keyrig = installed_keyrig()
    for keys, fcurves in shapes(keyrig):
        print(f"retime, {len(fcurves)} F-curves x {keys} keys, every key, median of {REPEAT}")
        floor = median_seconds(lambda: _floor(fcurves), repeat=REPEAT)
        print_ratio("retime floor (read + write co and handles)", floor, "floor", floor)
        # Pins over the keys' own span (a 300-frame shot here, 1000 keys on it or 100).
        span = keyrig.anim_data.read_co(fcurves[:1])[0][[0, -1], 0]
        pins = [dict(pin, old=span[0] + pin["old"] / 300 * np.ptp(span), new=span[0] + pin["new"] / 300 * np.ptp(span))
                for pin in PINS]
        inverse = [dict(pin, old=pin["new"], new=pin["old"]) for pin in pins]
        for measure in (False, True):
            def pinned(chosen, measure=measure):
                return lambda: bpy.ops.keyrig.retime_pins(pins=chosen, scope="OBJECTS", measure=measure)

            seconds = median_seconds(_alternating(pinned(pins), pinned(inverse)), repeat=REPEAT)
            print_ratio(f"keyrig.retime_pins(measure={measure})", seconds, "floor", floor,
                        MEASURED_TARGET if measure else TARGET)

        def fps(rate_from, rate_to):
            return lambda: bpy.ops.keyrig.retime_fps(fps_from=rate_from, fps_to=rate_to, scope="OBJECTS", measure=False)

        seconds = median_seconds(_alternating(fps(24.0, 25.0), fps(25.0, 24.0)), repeat=REPEAT)
        print_ratio("keyrig.retime_fps(24 to 25, measure=False)", seconds, "floor", floor, TARGET)
