"""keyrig.interpolate in Blender: exact native keys, first-principles checks, undo, redo, headless."""

from __future__ import annotations

import math
from dataclasses import fields
from pathlib import Path

import bpy
import numpy as np
import pytest

# Uneven spacing on purpose, a sub-frame key included.
FRAMES = np.array([1.0, 4.0, 5.5, 11.0, 12.0, 20.0])
HEIGHTS = np.array([0.0, 3.0, 2.5, -1.0, 0.5, 2.0])
SIDEWAYS = np.array([2.0, -1.0, 0.0, 4.0, 3.0, 3.0])

CASES = {
    "spline": dict(mode="CATMULL_ROM"),
    "cardinal_reflect": dict(mode="CATMULL_ROM", tension=0.4, catmull_rom_end="REFLECT"),
    "cardinal_flat_ends": dict(mode="CATMULL_ROM", tension=-0.5, catmull_rom_end="ZERO"),
    "natural_flat": dict(mode="NATURAL"),
    "natural_natural": dict(mode="NATURAL", natural_end="NATURAL"),
    "natural_not_a_knot": dict(mode="NATURAL", natural_end="NOT_A_KNOT"),
    "bspline": dict(mode="BSPLINE"),
    "linear": dict(mode="LINEAR"),
    "stepped": dict(mode="STEPPED"),
    "stepped_next": dict(mode="STEPPED", step="NEXT"),
    "ease_cubic": dict(mode="EASE"),
    "ease_in_strong": dict(mode="EASE", ease="IN", strength=0.9),
    "ease_out_sine": dict(mode="EASE", ease="OUT", ease_shape="SINE"),
    "ease_sine": dict(mode="EASE", ease_shape="SINE"),
    "tangent_custom": dict(mode="TANGENT", tangent_in=0.5, tangent_out=-0.3, broken=True,
                           weight_in=0.25, weight_out=0.5),
    "tangent_angle": dict(mode="TANGENT", tangent_unit="ANGLE", tangent_in=30.0),
    "tangent_flat": dict(mode="TANGENT", tangent_type="FLAT"),
    "tangent_linear": dict(mode="TANGENT", tangent_type="LINEAR"),
    "tangent_spline": dict(mode="TANGENT", tangent_type="SPLINE"),
    "tangent_clamped": dict(mode="TANGENT", tangent_type="CLAMPED"),
    "tangent_plateau": dict(mode="TANGENT", tangent_type="PLATEAU"),
    "monotone": dict(mode="MONOTONE"),
    "tcb": dict(mode="TCB", tension=0.3, continuity=-0.2, bias=0.4),
}


def key_ball(keyrig, name: str = "Ball"):
    """An object with uneven keys on location z and x, selected and active."""
    ball = bpy.data.objects.new(name, None)
    bpy.context.scene.collection.objects.link(ball)
    keyrig.anim_data.insert_keys(ball, "location", 2, FRAMES, HEIGHTS)
    keyrig.anim_data.insert_keys(ball, "location", 0, FRAMES, SIDEWAYS)
    for other in bpy.context.selected_objects:
        other.select_set(False)
    ball.select_set(True)
    bpy.context.view_layer.objects.active = ball
    return ball


def object_with_linked_action(keyrig, library: Path) -> bpy.types.Object:
    """A fresh scene's selected object "User" playing an action linked from ``library`` (written
    there first from a keyed ball)."""
    key_ball(keyrig, "Source")
    bpy.data.libraries.write(str(library), {bpy.data.objects["Source"].animation_data.action})
    bpy.ops.wm.read_homefile(use_empty=True)
    with bpy.data.libraries.load(str(library), link=True) as (source, target):
        target.actions = list(source.actions)
    (linked,) = target.actions
    user = bpy.data.objects.new("User", None)
    bpy.context.scene.collection.objects.link(user)
    user.animation_data_create().action = linked
    if keyrig.anim_data.LAYERED_ACTIONS:
        user.animation_data.action_slot = linked.slots[0]
    user.select_set(True)
    return user


def graph_editor(mode: str = "FCURVES", region: str = "WINDOW") -> dict:
    """temp_override() arguments for a real Graph Editor (in ``mode``) and one of its regions."""
    area = bpy.context.window.screen.areas[0]
    area.type = "GRAPH_EDITOR"
    area.spaces.active.mode = mode
    return {"area": area, "region": next(each for each in area.regions if each.type == region)}


def curves_of(keyrig, animated) -> dict[tuple[str, int], bpy.types.FCurve]:
    _, fcurves, _ = keyrig.anim_data.assigned_action(animated)
    return {(fcurve.data_path, fcurve.array_index): fcurve for fcurve in fcurves}


def snapshot(keyrig, animated) -> dict:
    """Every key attribute of every F-curve, as bytes, for byte-for-byte comparisons."""
    result = {}
    for path, fcurve in curves_of(keyrig, animated).items():
        keys = keyrig.anim_data.read_keys(fcurve)
        result[path] = {field.name: getattr(keys, field.name).tobytes() for field in fields(keys)}
        result[path]["modifiers"] = [modifier.type for modifier in fcurve.modifiers]
    return result


def options_for(keyrig, case: dict):
    """The core's Options for an operator call: the dataclass defaults overridden by the call."""
    interpolation = keyrig.core.interpolation
    names = {field.name for field in fields(interpolation.Options)}
    return interpolation.Options(**{name: value for name, value in case.items() if name in names})


def blender_samples(fcurve: bpy.types.FCurve, frames: np.ndarray) -> np.ndarray:
    return np.array([fcurve.evaluate(float(frame)) for frame in frames])


@pytest.mark.parametrize("case", CASES.values(), ids=CASES.keys())
def test_blender_evaluates_exactly_the_core_curve(keyrig, scene, case: dict) -> None:
    ball = key_ball(keyrig)
    interpolation = keyrig.core.interpolation
    planned = {}
    for path, fcurve in curves_of(keyrig, ball).items():
        keys = keyrig.anim_data.read_keys(fcurve)
        keys.select[:] = True
        planned[path] = interpolation.plan(case["mode"], keys, options_for(keyrig, case)).keys

    assert bpy.ops.keyrig.interpolate(scope="OBJECTS", **case) == {"FINISHED"}

    samples = np.linspace(FRAMES[0] - 2, FRAMES[-1] + 2, 1000)
    for path, fcurve in curves_of(keyrig, ball).items():
        expected = interpolation.evaluate(planned[path], samples)
        spread = max(float(np.ptp(expected)), 1.0)
        error = np.abs(blender_samples(fcurve, samples) - expected)
        worst = int(np.argmax(error))
        assert error[worst] <= 1e-5 * spread, f"{path} at frame {samples[worst]:.3f}: off by {error[worst]:.2e}"


def handle_slopes(keyrig, fcurve) -> tuple[np.ndarray, np.ndarray]:
    keys = keyrig.anim_data.read_keys(fcurve)
    incoming = (keys.co[:, 1] - keys.handle_left[:, 1]) / (keys.co[:, 0] - keys.handle_left[:, 0])
    outgoing = (keys.handle_right[:, 1] - keys.co[:, 1]) / (keys.handle_right[:, 0] - keys.co[:, 0])
    return incoming, outgoing


def test_catmull_rom_tangents_are_the_neighbours_chord(keyrig, scene) -> None:
    ball = key_ball(keyrig)
    bpy.ops.keyrig.interpolate(mode="CATMULL_ROM", scope="OBJECTS")
    incoming, outgoing = handle_slopes(keyrig, curves_of(keyrig, ball)[("location", 2)])
    # Math to illustrate: the tangent at key k is (P[k+1] − P[k−1]) / (t[k+1] − t[k−1]).
    chords = (HEIGHTS[2:] - HEIGHTS[:-2]) / (FRAMES[2:] - FRAMES[:-2])
    np.testing.assert_allclose(incoming[1:-1], chords, rtol=1e-5)
    np.testing.assert_allclose(outgoing[1:-1], chords, rtol=1e-5)


def _notes_natural_system(frames: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The notes' interpolating C2 spline: 4(n−1) power coefficients, segment s on local time
    u = t − t_s, from positions at both ends, C1 and C2 at each join, and x'(start) = x'(end) = 0."""
    n = len(frames)
    rows, rhs = [], []

    def row(segment: int, u: float, derivative: int) -> np.ndarray:
        entry = np.zeros(4 * (n - 1))
        for power in range(derivative, 4):
            entry[4 * segment + power] = math.perm(power, derivative) * u ** (power - derivative)
        return entry

    for segment in range(n - 1):
        duration = frames[segment + 1] - frames[segment]
        rows += [row(segment, 0.0, 0), row(segment, duration, 0)]
        rhs += [values[segment], values[segment + 1]]
        if segment < n - 2:
            for derivative in (1, 2):
                rows.append(row(segment, duration, derivative) - row(segment + 1, 0.0, derivative))
                rhs.append(0.0)
    rows += [row(0, 0.0, 1), row(n - 2, frames[-1] - frames[-2], 1)]
    rhs += [0.0, 0.0]
    return np.linalg.solve(np.array(rows), np.array(rhs)).reshape(n - 1, 4)


def test_natural_with_flat_ends_solves_the_notes_system(keyrig, scene) -> None:
    ball = key_ball(keyrig)
    bpy.ops.keyrig.interpolate(mode="NATURAL", natural_end="ZERO_SLOPE", scope="OBJECTS")
    fcurve = curves_of(keyrig, ball)[("location", 2)]
    coefficients = _notes_natural_system(FRAMES, HEIGHTS)
    samples = np.linspace(FRAMES[0], FRAMES[-1], 1000)
    segment = np.clip(np.searchsorted(FRAMES, samples, side="right") - 1, 0, len(FRAMES) - 2)
    u = samples - FRAMES[segment]
    expected = sum(coefficients[segment, power] * u**power for power in range(4))
    np.testing.assert_allclose(blender_samples(fcurve, samples), expected, atol=1e-5 * np.ptp(HEIGHTS))


def test_bspline_keeps_every_key_on_its_frame_and_plays_back_as_planned(keyrig, scene) -> None:
    ball = key_ball(keyrig)
    fcurve = curves_of(keyrig, ball)[("location", 2)]
    planned = keyrig.core.interpolation.plan("BSPLINE", keyrig.anim_data.read_keys(fcurve)).keys
    assert bpy.ops.keyrig.interpolate(mode="BSPLINE", scope="OBJECTS") == {"FINISHED"}
    keys = keyrig.anim_data.read_keys(fcurve)
    assert len(keys.co) == len(FRAMES) and np.array_equal(keys.co[:, 0], FRAMES)
    assert not np.allclose(keys.co[1:-1, 1], HEIGHTS[1:-1])  # approximating: inner values move
    samples = np.linspace(FRAMES[0], FRAMES[-1], 500)
    expected = keyrig.core.interpolation.evaluate(planned, samples)
    np.testing.assert_allclose(blender_samples(fcurve, samples), expected, atol=1e-5 * np.ptp(HEIGHTS))


def test_uniform_bspline_joints_are_the_one_four_one_average(keyrig, scene) -> None:
    ball = key_ball(keyrig)
    bpy.ops.keyrig.interpolate(mode="BSPLINE", bspline_knots="UNIFORM", scope="OBJECTS")
    keys = keyrig.anim_data.read_keys(curves_of(keyrig, ball)[("location", 2)])
    points = np.column_stack((FRAMES, HEIGHTS))
    # Math to illustrate: each interior joint is (P[k−1] + 4P[k] + P[k+1]) / 6, and the tripled end
    # knots add one joint near each end, (5P[0] + P[1]) / 6 and (P[n−2] + 5P[n−1]) / 6.
    interior = (points[:-2] + 4 * points[1:-1] + points[2:]) / 6
    expected = np.vstack((points[0], (5 * points[0] + points[1]) / 6, interior,
                          (points[-2] + 5 * points[-1]) / 6, points[-1]))
    np.testing.assert_allclose(keys.co, expected, rtol=1e-6, atol=1e-6)


def test_sine_ease_follows_blenders_formula(keyrig, scene) -> None:
    ball = key_ball(keyrig)
    bpy.ops.keyrig.interpolate(mode="EASE", ease="IN_OUT", ease_shape="SINE", scope="OBJECTS")
    fcurve = curves_of(keyrig, ball)[("location", 2)]
    for k in range(len(FRAMES) - 1):
        t0, t1, v0, v1 = FRAMES[k], FRAMES[k + 1], HEIGHTS[k], HEIGHTS[k + 1]
        samples = np.linspace(t0, t1, 50)
        expected = v0 - (v1 - v0) / 2 * (np.cos(np.pi * (samples - t0) / (t1 - t0)) - 1)
        np.testing.assert_allclose(blender_samples(fcurve, samples), expected, atol=1e-5 * np.ptp(HEIGHTS))


def test_on_twos_adds_a_stepped_modifier_and_keeps_the_keys(keyrig, scene) -> None:
    ball = key_ball(keyrig)
    before = snapshot(keyrig, ball)
    bpy.ops.keyrig.interpolate(mode="STEPPED", step="EVERY", step_every=2, scope="OBJECTS")
    after = snapshot(keyrig, ball)
    for path, fcurve in curves_of(keyrig, ball).items():
        assert {name: value for name, value in after[path].items() if name != "modifiers"} == {
            name: value for name, value in before[path].items() if name != "modifiers"
        }
        (modifier,) = fcurve.modifiers
        assert (modifier.type, modifier.frame_step, modifier.frame_offset) == ("STEPPED", 2, FRAMES[0])
    bpy.ops.keyrig.interpolate(mode="STEPPED", step="EVERY", step_every=1, scope="OBJECTS")
    assert all(not fcurve.modifiers for fcurve in curves_of(keyrig, ball).values())


def test_undo_restores_every_key_byte_for_byte(keyrig, scene) -> None:
    key_ball(keyrig)
    before = snapshot(keyrig, bpy.data.objects["Ball"])
    bpy.ops.ed.undo_push(message="base")
    bpy.ops.ed.undo_push(message="before interpolate")
    assert bpy.ops.keyrig.interpolate(mode="BSPLINE", scope="OBJECTS") == {"FINISHED"}
    assert snapshot(keyrig, bpy.data.objects["Ball"]) != before
    bpy.ops.ed.undo()
    # Undo frees every Python reference to Blender data: look the object up again by name.
    assert snapshot(keyrig, bpy.data.objects["Ball"]) == before


def test_redo_with_other_options_equals_a_fresh_run(keyrig, scene) -> None:
    key_ball(keyrig)
    bpy.ops.ed.undo_push(message="base")
    bpy.ops.ed.undo_push(message="before interpolate")
    bpy.ops.keyrig.interpolate(mode="CATMULL_ROM", tension=0.0, scope="OBJECTS")
    # What the redo panel does: undo the last run, execute again with the changed options.
    bpy.ops.ed.undo()
    bpy.ops.keyrig.interpolate(mode="CATMULL_ROM", tension=0.6, scope="OBJECTS")
    redone = snapshot(keyrig, bpy.data.objects["Ball"])

    bpy.ops.wm.read_homefile(use_empty=True)
    key_ball(keyrig)
    bpy.ops.keyrig.interpolate(mode="CATMULL_ROM", tension=0.6, scope="OBJECTS")
    assert redone == snapshot(keyrig, bpy.data.objects["Ball"])


def test_headless_script_names_its_objects(keyrig, scene) -> None:
    assert bpy.context.area is None
    key_ball(keyrig, "Left")
    right = key_ball(keyrig, "Right")
    untouched = snapshot(keyrig, bpy.data.objects["Left"])
    # A script selects the objects it names (key_ball left only "Right" selected) and calls the operator.
    assert bpy.ops.keyrig.interpolate(mode="LINEAR") == {"FINISHED"}
    assert snapshot(keyrig, bpy.data.objects["Left"]) == untouched
    for fcurve in curves_of(keyrig, right).values():
        assert {point.interpolation for point in fcurve.keyframe_points} == {"LINEAR"}


def test_lone_selected_keys_change_nothing_and_say_why(keyrig, scene, capfd) -> None:
    ball = key_ball(keyrig)
    curves = curves_of(keyrig, ball)
    for fcurve in curves.values():
        for index, point in enumerate(fcurve.keyframe_points):
            point.select_control_point = index in (1, 3)
    before = {path: keyrig.anim_data.read_keys(fcurve) for path, fcurve in curves.items()}
    with bpy.context.temp_override(**graph_editor()):
        assert bpy.ops.keyrig.interpolate(mode="CATMULL_ROM") == {"CANCELLED"}
    assert "a segment changes only when both its keys are selected" in capfd.readouterr().out
    for path, fcurve in curves.items():
        after = keyrig.anim_data.read_keys(fcurve)
        assert after.handle_right.tobytes() == before[path].handle_right.tobytes(), path


def test_graph_editor_scope_changes_only_the_selected_keys(keyrig, scene) -> None:
    ball = key_ball(keyrig)
    curves = curves_of(keyrig, ball)
    for fcurve in curves.values():
        for index, point in enumerate(fcurve.keyframe_points):
            point.select_control_point = index in (1, 2, 3)
    before = {path: keyrig.anim_data.read_keys(fcurve) for path, fcurve in curves.items()}
    with bpy.context.temp_override(**graph_editor()):
        assert bpy.ops.keyrig.interpolate(mode="LINEAR") == {"FINISHED"}
    for path, fcurve in curves.items():
        after = keyrig.anim_data.read_keys(fcurve)
        # The segments 1→2 and 2→3 are linear; 3→4 reaches an unselected key and stays.
        assert list(after.interpolation) == [2, 1, 1, 2, 2, 2], path
        for index in (0, 4, 5):
            assert after.handle_left[index].tobytes() == before[path].handle_left[index].tobytes()
            assert after.handle_right[index].tobytes() == before[path].handle_right[index].tobytes()
        assert after.handle_left[1].tobytes() == before[path].handle_left[1].tobytes()
        assert after.handle_right[3].tobytes() == before[path].handle_right[3].tobytes()
        assert list(after.select) == list(before[path].select)
