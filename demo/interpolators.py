"""The interpolator demo: a bouncing ball per interpolator, side by side, and a plot of each
ball's height curve as Blender itself evaluates it (``fcurve.evaluate``)."""

from __future__ import annotations

from pathlib import Path
from types import ModuleType

import bpy
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (the backend must be chosen first)

# A ball dropped from 4 m, bouncing lower and quicker each time; the contacts are keyed too.
FRAMES = np.array([1.0, 13.0, 23.0, 31.0, 38.0, 43.0, 47.0, 50.0])
HEIGHTS = np.array([4.0, 0.0, 2.2, 0.0, 1.1, 0.0, 0.45, 0.0]) + 0.5

# (operator options, panel title): every interpolator once, with its characteristic options.
BALLS = (
    (dict(mode="CATMULL_ROM"), "Spline (Catmull-Rom)"),
    (dict(mode="NATURAL"), "Smooth C2 (natural, flat ends)"),
    (dict(mode="BSPLINE"), "B-spline (approximating)"),
    (dict(mode="LINEAR"), "Linear"),
    (dict(mode="STEPPED"), "Stepped"),
    (dict(mode="EASE", ease_shape="SINE"), "Ease in-out (sine)"),
    (dict(mode="TANGENT", tangent_type="PLATEAU"), "Tangents: plateau"),
    (dict(mode="MONOTONE"), "No overshoot (monotone)"),
    (dict(mode="TCB", tension=0.3, bias=-0.3), "TCB (tension 0.3, bias -0.3)"),
)


def interpolated_ball(keyrig: ModuleType, name: str, location: tuple[float, float], **options) -> bpy.types.Object:
    """A ball at ``location`` (x, y) with the bounce keyed on its height and interpolated with
    keyrig.interpolate(**options); it is left the only selected object."""
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.5, location=(*location, 0.0))
    ball = bpy.context.active_object
    ball.name = name
    keyrig.anim_data.insert_keys(ball, "location", 2, FRAMES, HEIGHTS)
    for other in bpy.context.selected_objects:
        other.select_set(False)
    ball.select_set(True)
    result = bpy.ops.keyrig.interpolate(scope="OBJECTS", **options)
    if result != {"FINISHED"}:
        raise RuntimeError(f"keyrig.interpolate({options}) returned {result}")
    return ball


def build_balls(keyrig: ModuleType) -> list[bpy.types.Object]:
    """One keyed ball per interpolator in the current scene, 2.5 m apart along x."""
    return [interpolated_ball(keyrig, title, (2.5 * index, 0.0), **options)
            for index, (options, title) in enumerate(BALLS)]


def _height_curve(keyrig: ModuleType, ball: bpy.types.Object) -> bpy.types.FCurve:
    _, fcurves, _ = keyrig.anim_data.assigned_action(ball)
    return next(fcurve for fcurve in fcurves if fcurve.data_path == "location" and fcurve.array_index == 2)


def plot_interpolators(keyrig: ModuleType, balls: list[bpy.types.Object], path: Path) -> Path:
    """One panel per ball: Blender's evaluation of its height, its keys, and the original keys."""
    samples = np.linspace(FRAMES[0] - 1, FRAMES[-1] + 1, 1200)
    figure, grid = plt.subplots(3, 3, figsize=(15, 10.5), sharex=True, sharey=True)
    for axes, ball in zip(grid.flat, balls):
        fcurve = _height_curve(keyrig, ball)
        heights = [fcurve.evaluate(float(frame)) for frame in samples]
        keys = keyrig.anim_data.read_keys(fcurve)
        axes.plot(samples, heights, color="tab:blue", linewidth=2, label="fcurve.evaluate")
        axes.plot(FRAMES, HEIGHTS, "o", color="0.55", markersize=7, fillstyle="none", label="original keys")
        axes.plot(keys.co[:, 0], keys.co[:, 1], "o", color="tab:orange", markersize=4, label="keys written")
        axes.axhline(0.5, color="0.8", linewidth=1)
        axes.set_title(ball.name, fontsize=12, fontweight="bold")
        axes.grid(alpha=0.3)
    for axes in grid[-1]:
        axes.set_xlabel("frame")
    for axes in grid[:, 0]:
        axes.set_ylabel("height (m)")
    handles, labels = grid[0, 0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="lower center", ncol=3, fontsize=11, frameon=False)
    figure.suptitle("KeyRig interpolators on one bouncing ball, as Blender evaluates them", fontsize=15)
    figure.tight_layout(rect=(0, 0.04, 1, 0.97))
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path
