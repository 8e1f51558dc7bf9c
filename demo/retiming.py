"""The retiming demo: the Catmull-Rom ball converted from 24 to 30 fps, and the same ball with a
pin-based slow-in, plotted against real time (seconds)."""

from __future__ import annotations

from pathlib import Path
from types import ModuleType

import bpy
import matplotlib
import numpy as np

from interpolators import interpolated_ball

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (the backend must be chosen first)

#: Pins for the slow-in: the fall to the first contact takes 18 frames instead of 12.
SLOW_IN = ({"name": "drop", "old": 1.0, "new": 1.0}, {"name": "contact", "old": 13.0, "new": 19.0},
           {"name": "end", "old": 50.0, "new": 56.0})


def build_retimed_balls(keyrig: ModuleType) -> dict[str, tuple[bpy.types.Object, float]]:
    """Three balls behind the interpolator row: original (24 fps), converted to 30 fps, slowed in
    with pins (24 fps); each with the frame rate its frames are meant at."""
    original = interpolated_ball(keyrig, "Original 24 fps", (0.0, 4.0), mode="CATMULL_ROM")
    converted = interpolated_ball(keyrig, "Retimed 24 → 30 fps", (2.5, 4.0), mode="CATMULL_ROM")
    result = bpy.ops.keyrig.retime_fps(fps_from=24.0, fps_to=30.0, scope="OBJECTS")
    if result != {"FINISHED"}:
        raise RuntimeError(f"keyrig.retime_fps returned {result}")
    slowed = interpolated_ball(keyrig, "Retimed: pin slow-in", (5.0, 4.0), mode="CATMULL_ROM")
    result = bpy.ops.keyrig.retime_pins(pins=list(SLOW_IN), scope="OBJECTS")
    if result != {"FINISHED"}:
        raise RuntimeError(f"keyrig.retime_pins returned {result}")
    return {"original": (original, 24.0), "converted": (converted, 30.0), "slowed": (slowed, 24.0)}


def plot_retiming(keyrig: ModuleType, balls: dict, path: Path) -> Path:
    """Heights against seconds: the 30 fps copy lies on the original; the slow-in departs from it."""
    figure, axes = plt.subplots(figsize=(11, 5.5))
    styles = {"original": ("0.2", "-", 4.0), "converted": ("tab:orange", "--", 2.0), "slowed": ("tab:blue", "-", 2.0)}
    for key, (ball, fps) in balls.items():
        _, fcurves, _ = keyrig.anim_data.assigned_action(ball)
        fcurve = next(f for f in fcurves if f.data_path == "location" and f.array_index == 2)
        frames = np.linspace(0.0, 60.0 * fps / 24.0, 1500)
        color, line, width = styles[key]
        axes.plot(frames / fps, [fcurve.evaluate(float(frame)) for frame in frames], line, color=color,
                  linewidth=width, label=f"{ball.name} (frame / {fps:g})")
        keys = keyrig.anim_data.read_keys(fcurve)
        axes.plot(keys.co[:, 0] / fps, keys.co[:, 1], "o", color=color, markersize=4)
    axes.set_xlabel("time (s)")
    axes.set_ylabel("height (m)")
    axes.set_title("Retiming keeps the motion: 24 → 30 fps lies on the original; pins slow the fall in", fontsize=12)
    axes.grid(alpha=0.3)
    axes.legend(fontsize=10)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path
