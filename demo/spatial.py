"""The spatial-path demo: a ball flying a figure eight through 8 unevenly spaced keys (a close
pair at each tip), interpolated three ways: each channel in time, the uniform 3D path and the
centripetal 3D path; plotted in the XY plane as Blender evaluates each."""

from __future__ import annotations

import math
from pathlib import Path
from types import ModuleType

import bpy
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (the backend must be chosen first)

#: Where the keys sit along the eight (radians): four a lobe, a close pair at each tip.
_TIPS = 0.04
ANGLES = np.array([0.6, math.pi / 2 - _TIPS, math.pi / 2 + _TIPS, math.pi - 0.6, math.pi + 0.6,
                   3 * math.pi / 2 - _TIPS, 3 * math.pi / 2 + _TIPS, 2 * math.pi - 0.6])
FRAMES = np.array([1.0, 9.0, 11.0, 19.0, 29.0, 37.0, 39.0, 47.0])
#: The eights fly in front of the interpolators' row.
OFFSET_Y = -8.0
#: The three balls: name, keyrig.interpolate's path, height in the scene, colour in the plot.
WAYS = (("Path: per channel", "CHANNELS", 0.0, "0.45"), ("Path: uniform 3D", "UNIFORM", 3.0, "tab:red"),
        ("Path: centripetal 3D", "CENTRIPETAL", 6.0, "tab:blue"))


def keys_xy() -> np.ndarray:
    return np.column_stack([3.0 * np.sin(ANGLES), 2.2 * np.sin(2 * ANGLES)])


def build_flyers(keyrig: ModuleType) -> list[tuple[bpy.types.Object, str, float, str]]:
    """The three balls, stacked in height, each interpolated its way."""
    flyers = []
    xy = keys_xy()
    for name, path, height, color in WAYS:
        ball = bpy.data.objects.new(name, None)
        ball.empty_display_type = "SPHERE"
        ball.empty_display_size = 0.2
        bpy.context.scene.collection.objects.link(ball)
        for axis, values in enumerate((xy[:, 0], xy[:, 1] + OFFSET_Y, np.full(len(FRAMES), height))):
            keyrig.anim_data.insert_keys(ball, "location", axis, FRAMES, values)
        with bpy.context.temp_override(selected_objects=[ball]):
            result = bpy.ops.keyrig.interpolate(mode="CATMULL_ROM", path=path, scope="OBJECTS")
        if result != {"FINISHED"}:
            raise RuntimeError(f"keyrig.interpolate(path={path!r}) returned {result}")
        flyers.append((ball, path, height, color))
    return flyers


def plot_spatial_paths(keyrig: ModuleType, flyers: list, path: Path) -> Path:
    """Each ball's path in the XY plane from Blender's fcurve.evaluate, the keys marked, and the
    right-hand tip enlarged, where the uniform path loops."""
    figure, (whole, tip) = plt.subplots(1, 2, figsize=(13, 5.2), gridspec_kw={"width_ratios": [2.2, 1]})
    frames = np.linspace(FRAMES[0], FRAMES[-1], 4000)
    xy = keys_xy()
    for ball, way, _, color in flyers:
        _, fcurves, _ = keyrig.anim_data.assigned_action(ball)
        x, y = (next(f for f in fcurves if f.data_path == "location" and f.array_index == axis) for axis in (0, 1))
        shown = np.array([[x.evaluate(float(frame)), y.evaluate(float(frame)) - OFFSET_Y] for frame in frames])
        for axes in (whole, tip):
            axes.plot(shown[:, 0], shown[:, 1], color=color, linewidth=2.0 if way != "CHANNELS" else 1.5,
                      label=ball.name)
    for axes in (whole, tip):
        axes.plot(xy[:, 0], xy[:, 1], "o", color="black", markersize=5, label="keys")
        axes.set_aspect("equal")
        axes.grid(alpha=0.3)
    tip.set_xlim(2.55, 3.45)
    tip.set_ylim(-0.55, 0.55)
    tip.set_title("the right-hand tip, enlarged", fontsize=11)
    whole.set_title("A figure eight through 8 uneven keys: the uniform path spikes into a loop at each tip, "
                    "the centripetal one never does", fontsize=11)
    whole.legend(fontsize=9, loc="upper center")
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path
