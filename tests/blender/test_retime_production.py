"""Retiming production scenes: one-key channels, discrete channels, shots at 1001, NLA strips and
tweak mode, and Whole Scene retimes that either fit Blender entirely or change nothing."""

from __future__ import annotations

import math

import bpy
import numpy as np
import pytest
from test_interpolate import FRAMES, HEIGHTS, curves_of, graph_editor, key_ball, snapshot


def _scene_state(scene: bpy.types.Scene) -> tuple:
    """Everything a Whole Scene retime writes besides keys."""
    strips = [(obj.name, strip.name, strip.frame_start, strip.frame_end, strip.scale, strip.repeat,
               strip.blend_in, strip.blend_out, strip.action_frame_start, strip.action_frame_end)
              for obj in scene.objects if obj.animation_data
              for track in obj.animation_data.nla_tracks for strip in track.strips]
    return ([(marker.name, marker.frame) for marker in scene.timeline_markers], scene.frame_start, scene.frame_end,
            scene.use_preview_range, scene.frame_preview_start, scene.frame_preview_end,
            scene.render.fps, scene.render.fps_base, strips)


def _key_frames(keyrig, animated, path: str, index: int = 0) -> list[float]:
    return keyrig.anim_data.read_keys(curves_of(keyrig, animated)[(path, index)]).co[:, 0].tolist()


# --- one-key channels -------------------------------------------------------------------------


RETIMES = {
    "scale": ("retime_scale", dict(factor=2.0, pivot=1.0), lambda t: 1.0 + 2.0 * (t - 1.0)),
    "fps": ("retime_fps", dict(fps_from=24.0, fps_to=30.0), lambda t: 1.0 + (t - 1.0) * 1.25),
    "pins": ("retime_pins", dict(pins=[{"name": "", "old": 1.0, "new": 1.0}, {"name": "", "old": 20.0, "new": 30.0}]),
             None),
}


@pytest.mark.parametrize("operator, options, expected", RETIMES.values(), ids=RETIMES.keys())
def test_a_lone_key_moves_with_the_time_map(keyrig, scene, run, operator, options, expected) -> None:
    ball = key_ball(keyrig)
    ball.scale = (2.0, 2.0, 2.0)
    ball.keyframe_insert("scale", frame=9.0)
    result, message = run(operator, scope="OBJECTS", **options)
    assert result == {"FINISHED"}, message
    assert "Retimed 15 keys on 5 F-curves" in message and "max deviation" in message
    if expected is None:
        time_map = keyrig.core.timing.PinMap([(1.0, 1.0), (20.0, 30.0)])
        expected = time_map
    for index in range(3):
        (frame,) = _key_frames(keyrig, ball, "scale", index)
        assert frame == pytest.approx(float(expected(9.0)), abs=1e-4)
    np.testing.assert_allclose(_key_frames(keyrig, ball, "location", 2), np.asarray(expected(FRAMES), float), atol=1e-4)


# --- discrete channels ------------------------------------------------------------------------


def _discrete_ball(keyrig):
    """A ball with visibility, a constraint toggle and a custom int property keyed at 1, 5 and 12."""
    ball = key_ball(keyrig)
    ball["gear"] = 0
    constraint = ball.constraints.new("COPY_LOCATION")
    for frame, value in ((1, False), (5, True), (12, False)):
        ball.hide_render = value
        ball.keyframe_insert("hide_render", frame=frame)
        ball["gear"] = int(frame)
        ball.keyframe_insert('["gear"]', frame=frame)
        constraint.enabled = not value
        constraint.keyframe_insert("enabled", frame=frame)
    return ball


DISCRETE = (("hide_render", 0), ('["gear"]', 0), ('constraints["Copy Location"].enabled', 0))


def test_discrete_channels_move_with_everything_else(keyrig, scene, run) -> None:
    ball = _discrete_ball(keyrig)
    before = {path: keyrig.anim_data.read_keys(curves_of(keyrig, ball)[path]) for path in DISCRETE}
    result, message = run("retime_scale", factor=2.0, pivot=1.0, scope="OBJECTS")
    assert result == {"FINISHED"} and "discrete" not in message, message
    for path in DISCRETE:
        after = keyrig.anim_data.read_keys(curves_of(keyrig, ball)[path])
        np.testing.assert_array_equal(after.co[:, 0], [1.0, 9.0, 23.0])
        np.testing.assert_array_equal(after.co[:, 1], before[path].co[:, 1])
        np.testing.assert_array_equal(after.interpolation, before[path].interpolation)
    # And they still play in step with the motion: visible from the retimed frame 9 on.
    scene.frame_set(8)
    assert ball.hide_render is False
    scene.frame_set(9)
    assert ball.hide_render is True and ball["gear"] == 5


def test_interpolators_still_leave_discrete_channels_alone(keyrig, scene, run) -> None:
    ball = _discrete_ball(keyrig)
    before = {path: keyrig.anim_data.read_keys(curves_of(keyrig, ball)[path]).co.tobytes() for path in DISCRETE}
    result, message = run("interpolate", mode="CATMULL_ROM", scope="OBJECTS")
    assert result == {"FINISHED"} and "3 discrete (bool/int/enum) F-curves" in message
    for path in DISCRETE:
        assert keyrig.anim_data.read_keys(curves_of(keyrig, ball)[path]).co.tobytes() == before[path]


# --- frame-rate conversion pivots on the scene's start ------------------------------------------


@pytest.mark.parametrize("start, rates", [(1001, (24, 30)), (1, (30, 24))], ids=["shot_at_1001", "mocap_30_to_24"])
def test_frame_rate_conversion_keeps_the_scene_start(keyrig, scene, run, start, rates) -> None:
    ball = key_ball(keyrig)
    for fcurve in curves_of(keyrig, ball).values():
        points = fcurve.keyframe_points
        points.foreach_set("co", np.column_stack((start + np.arange(len(points)) * 24.0, HEIGHTS)).astype(np.float32).ravel())
        fcurve.update()
    scene.frame_start, scene.frame_end = start, start + 120
    scene.render.fps = rates[0]
    result, message = run("retime_fps", fps_from=rates[0], fps_to=rates[1], scope="SCENE")
    assert result == {"FINISHED"}, message
    factor = rates[1] / rates[0]
    assert scene.frame_start == start and scene.frame_end == start + round(120 * factor)
    np.testing.assert_allclose(_key_frames(keyrig, ball, "location", 2), start + np.arange(len(FRAMES)) * 24.0 * factor)
    assert _key_frames(keyrig, ball, "location", 2)[0] == start


def test_the_frame_rate_pivot_is_an_option(keyrig, scene, run) -> None:
    ball = key_ball(keyrig)
    result, _ = run("retime_fps", fps_from=24, fps_to=30, pivot_from="FRAME", pivot=5.5, scope="OBJECTS")
    assert result == {"FINISHED"}
    np.testing.assert_allclose(_key_frames(keyrig, ball, "location", 2), 5.5 + (FRAMES - 5.5) * 1.25, rtol=1e-6)


# --- Whole Scene: plan everything, check everything, then write -------------------------------


def test_whole_scene_refuses_markers_beyond_blender_and_moves_nothing(keyrig, scene, run) -> None:
    ball = key_ball(keyrig)
    for fcurve in curves_of(keyrig, ball).values():
        # Keys at the pivot only: they can go anywhere, the markers cannot.
        fcurve.keyframe_points.foreach_set("co", np.column_stack((np.linspace(0, 1e-3, len(FRAMES)), HEIGHTS))
                                           .astype(np.float32).ravel())
        fcurve.update()
    scene.frame_start, scene.frame_end = 0, 0
    scene.timeline_markers.new("Early", frame=0)
    scene.timeline_markers.new("Late", frame=1000)
    keys, state = snapshot(keyrig, ball), _scene_state(scene)
    result, message = run("retime_scale", factor=1e9, pivot=0.0, scope="SCENE")
    assert result == {"CANCELLED"} and 'Marker "Late"' in message and message.endswith("nothing was changed"), message
    assert snapshot(keyrig, ball) == keys and _scene_state(scene) == state


def test_whole_scene_refuses_a_range_blender_would_clamp(keyrig, scene, run) -> None:
    ball = key_ball(keyrig)
    scene.frame_start, scene.frame_end = 1, 250
    scene.timeline_markers.new("Hit", frame=100)
    keys, state = snapshot(keyrig, ball), _scene_state(scene)
    result, message = run("retime_scale", factor=5000.0, pivot=1.0, scope="SCENE")
    # Math to illustrate: 1 + 5000·(250 − 1) = 1245001, past Blender's last frame, 1048574.
    assert result == {"CANCELLED"} and "The scene's end" in message and "1245001" in message, message
    assert "1048574" in message
    assert snapshot(keyrig, ball) == keys and _scene_state(scene) == state


def test_whole_scene_refuses_a_start_before_frame_zero(keyrig, scene, run) -> None:
    key_ball(keyrig)
    scene.frame_start, scene.frame_end = 1, 100
    state = _scene_state(scene)
    result, message = run("retime_scale", factor=2.0, pivot=50.0, scope="SCENE")
    assert result == {"CANCELLED"} and "The scene's start would move to frame -48" in message, message
    assert _scene_state(scene) == state


def test_whole_scene_refuses_a_frame_rate_blender_cannot_hold(keyrig, scene, run) -> None:
    # No keys, which could not be squeezed that far either: the rate alone cannot be held.
    scene.frame_start = scene.frame_end = 0
    state = _scene_state(scene)
    result, message = run("retime_fps", fps_from=24, fps_to=1e-7, scope="SCENE")
    assert result == {"CANCELLED"} and "frame rate base" in message, message
    assert _scene_state(scene) == state


def test_whole_scene_refuses_nla_tweak_mode(keyrig, scene, run) -> None:
    ball = _nla_ball(keyrig, 101.0)
    _tweak(ball)
    state = _scene_state(scene)
    result, message = run("retime_scale", factor=2.0, pivot=1.0, scope="SCENE")
    assert result == {"CANCELLED"} and '"Ball" is in NLA tweak mode' in message
    assert _scene_state(scene) == state


def test_whole_scene_retimes_every_animated_id_of_the_scene(keyrig, scene, run) -> None:
    """A camera's lens, a light's power, shape keys (through an NLA strip too), a material's node
    value, the world's colour and the scene's own gravity all stay in step with the objects."""
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Lens"))
    lamp = bpy.data.objects.new("Lamp", bpy.data.lights.new("Power", "POINT"))
    mesh = bpy.data.meshes.new("Face")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    face = bpy.data.objects.new("Face", mesh)
    for obj in (camera, lamp, face):
        scene.collection.objects.link(obj)
    face.shape_key_add(name="Basis")
    smile = face.shape_key_add(name="Smile")
    material = bpy.data.materials.new("Skin")
    if material.node_tree is None:  # Blender 5.0 gives every new material nodes and deprecates use_nodes
        material.use_nodes = True
    mesh.materials.append(material)
    scene.world = bpy.data.worlds.new("Sky")
    if scene.world.node_tree is None:
        scene.world.use_nodes = True
    keyed = [(camera.data, "lens"), (lamp.data, "energy"), (smile, "value"), (scene, "gravity"),
             (material.node_tree.nodes["Principled BSDF"].inputs["Roughness"], "default_value"),
             (scene.world.node_tree.nodes["Background"].inputs["Strength"], "default_value")]
    for owner, name in keyed:
        owner.keyframe_insert(name, frame=5)
        owner.keyframe_insert(name, frame=9)
    shape_keys = mesh.shape_keys
    action = shape_keys.animation_data.action
    strip = shape_keys.animation_data.nla_tracks.new().strips.new("Blink", 20, action)
    animated = keyrig.anim_data.scene_ids(scene)
    for owner in (scene, scene.world.node_tree, camera.data, lamp.data, shape_keys, material.node_tree):
        assert any(each == owner for each in animated), owner
    result, message = run("retime_scale", factor=2.0, pivot=1.0, scope="SCENE")
    assert result == {"FINISHED"}, message
    for owner in (scene, scene.world.node_tree, camera.data, lamp.data, shape_keys, material.node_tree):
        fcurves = keyrig.anim_data.assigned_action(owner)[1]
        assert fcurves and all([point.co.x for point in fcurve.keyframe_points] == pytest.approx([9.0, 17.0])
                               for fcurve in fcurves), owner
    # The shape keys' own action is retimed, so the strip playing it keeps its scale and plays
    # the moved keys: its start 20 goes to 39.
    assert (strip.frame_start, strip.scale) == pytest.approx((39.0, 1.0))
    assert (strip.action_frame_start, strip.action_frame_end) == pytest.approx((9.0, 17.0))


# --- NLA -------------------------------------------------------------------------------------


def _nla_ball(keyrig, start: float, scale: float = 1.0, name: str = "Ball"):
    """A ball whose only motion is an NLA strip at ``start`` playing z keyed at 1, 11 and 21."""
    ball = bpy.data.objects.new(name, None)
    bpy.context.scene.collection.objects.link(ball)
    keyrig.anim_data.insert_keys(ball, "location", 2, np.array([1.0, 11.0, 21.0]), np.array([0.0, 10.0, 0.0]))
    animation = ball.animation_data
    track = animation.nla_tracks.new()
    strip = track.strips.new("Hop", int(start), animation.action)
    strip.frame_start = start  # strips.new takes a whole frame
    strip.scale = scale
    animation.action = None
    for other in bpy.context.selected_objects:
        other.select_set(False)
    ball.select_set(True)
    return ball


def _tweak(ball) -> None:
    animation = ball.animation_data
    animation.nla_tracks.active = animation.nla_tracks[0]
    animation.nla_tracks[0].strips[0].select = True
    animation.use_tweak_mode = True
    assert animation.use_tweak_mode


def _shown_frames(keyrig, ball) -> list[float]:
    """The scene frames where the tweaked strip shows the ball's z keys."""
    animation = ball.animation_data
    return [animation.nla_tweak_strip_time_to_scene(frame) for frame in _key_frames(keyrig, ball, "location", 2)]


@pytest.mark.parametrize("strip_scale", [1.0, 2.0])
def test_tweak_mode_pivots_are_scene_frames(keyrig, scene, run, strip_scale) -> None:
    ball = _nla_ball(keyrig, 101.0, strip_scale)
    _tweak(ball)
    shown = _shown_frames(keyrig, ball)
    assert shown == pytest.approx([101.0, 101.0 + 10 * strip_scale, 101.0 + 20 * strip_scale])
    result, message = run("retime_scale", factor=2.0, pivot=101.0, scope="OBJECTS")
    assert result == {"FINISHED"}, message
    after = _shown_frames(keyrig, ball)
    # Math to illustrate: scene frames 101 + 10s·k go to 101 + 2·10s·k: 101, 101 + 20s, 101 + 40s.
    assert after == pytest.approx([101.0, 101.0 + 20 * strip_scale, 101.0 + 40 * strip_scale], abs=1e-4)


def test_tweak_mode_selected_keys_in_the_graph_editor_pivot_in_scene_frames(keyrig, scene, run) -> None:
    ball = _nla_ball(keyrig, 101.0, 2.0)
    _tweak(ball)
    fcurve = curves_of(keyrig, ball)[("location", 2)]
    for point, selected in zip(fcurve.keyframe_points, (False, True, True)):
        point.select_control_point = selected
    with bpy.context.temp_override(**graph_editor()):
        result, message = run("retime_scale", factor=2.0, pivot=121.0, scope="SELECTED_KEYS")
    assert result == {"FINISHED"}, message
    after = _shown_frames(keyrig, ball)
    # The unselected key stays at 101; 121 is the pivot; 141 goes to 121 + 2·20.
    assert after == pytest.approx([101.0, 121.0, 161.0], abs=1e-4)


def test_tweak_mode_snaps_to_whole_scene_frames(keyrig, scene, run) -> None:
    ball = _nla_ball(keyrig, 100.5, 1.5)
    _tweak(ball)
    result, message = run("retime_scale", factor=1.3, pivot=100.0, subframes="SNAP", scope="OBJECTS")
    assert result == {"FINISHED"}, message
    shown = _shown_frames(keyrig, ball)
    # Math to illustrate: the keys showed at 100.5, 115.5 and 130.5; ×1.3 about 100 puts them at
    # 100.65, 120.15 and 139.65, which snap to 101, 120 and 140 in the scene.
    assert shown == pytest.approx([101.0, 120.0, 140.0], abs=1e-4)


def test_tweak_mode_pins_are_scene_frames(keyrig, scene, run) -> None:
    ball = _nla_ball(keyrig, 101.0, 2.0)
    _tweak(ball)
    pins = [{"name": "", "old": 101.0, "new": 101.0}, {"name": "", "old": 121.0, "new": 131.0},
            {"name": "", "old": 141.0, "new": 151.0}]
    assert run("retime_pins", pins=pins, scope="OBJECTS")[0] == {"FINISHED"}
    after = _shown_frames(keyrig, ball)
    assert after == pytest.approx([101.0, 131.0, 151.0], abs=1e-4)


def _motion(objects, frames: np.ndarray) -> np.ndarray:
    """Each object's evaluated world z at each (fractional) frame, through the depsgraph."""
    scene = bpy.context.scene
    rows = []
    for frame in frames:
        whole = math.floor(frame)
        scene.frame_set(whole, subframe=float(frame - whole))
        depsgraph = bpy.context.evaluated_depsgraph_get()
        rows.append([obj.evaluated_get(depsgraph).matrix_world.translation.z for obj in objects])
    return np.array(rows)


def _nla_scene(keyrig) -> list:
    """Balls moved only through NLA: several tracks, repeats, scaled and blended strips, a hold, an
    animated strip time and influence, and a strip that plays the object's own (retimed) action."""
    plain = _nla_ball(keyrig, 11.0, name="Plain")
    repeated = _nla_ball(keyrig, 5.0, 1.5, name="Repeated")
    strip = repeated.animation_data.nla_tracks[0].strips[0]
    strip.repeat = 2.5
    strip.blend_in, strip.blend_out = 4.0, 6.0
    strip.extrapolation = "HOLD"
    layered = _nla_ball(keyrig, 1.0, name="Layered")
    top = layered.animation_data.nla_tracks.new()
    second = top.strips.new("Lift", 30, bpy.data.actions[plain.animation_data.nla_tracks[0].strips[0].action.name])
    second.blend_type = "ADD"
    second.scale = 0.5
    second.use_animated_influence = True
    second.influence = 0.2
    second.keyframe_insert("influence", frame=30)
    second.influence = 1.0
    second.keyframe_insert("influence", frame=36)
    timed = _nla_ball(keyrig, 20.0, name="Timed")
    strip = timed.animation_data.nla_tracks[0].strips[0]
    strip.use_animated_time = True
    for frame, value in ((20, 1.0), (35, 18.0), (40, 6.0)):
        strip.strip_time = value
        strip.keyframe_insert("strip_time", frame=frame)
    own = key_ball(keyrig, "Own")
    track = own.animation_data.nla_tracks.new()
    track.strips.new("Again", 40, own.animation_data.action)
    return [plain, repeated, layered, timed, own, _two_strip_ball(keyrig, "Meta", "meta_add"),
            _two_strip_ball(keyrig, "Fade", "transition_add")]


def _two_strip_ball(keyrig, name: str, operator: str):
    """A ball with two strips of one hop, at 3 and 31, turned into a meta strip or joined by a
    transition by Blender's own NLA operator."""
    ball = _nla_ball(keyrig, 3.0, name=name)
    track = ball.animation_data.nla_tracks[0]
    track.strips.new("Again", 31, track.strips[0].action)
    for obj in bpy.context.scene.objects:
        obj.select_set(obj == ball)
        for each in obj.animation_data.nla_tracks if obj.animation_data else []:
            for strip in each.strips:
                strip.select = obj == ball
    bpy.context.view_layer.objects.active = ball
    area = bpy.context.window.screen.areas[0]
    area.type = "NLA_EDITOR"
    region = next(each for each in area.regions if each.type == "WINDOW")
    with bpy.context.temp_override(area=area, region=region):
        assert getattr(bpy.ops.nla, operator)() == {"FINISHED"}
    assert {strip.type for strip in track.strips} >= {"META" if operator == "meta_add" else "TRANSITION"}
    return ball


WHOLE_SCENE = {
    "24_to_48": ("retime_fps", dict(fps_from=24, fps_to=48), 2.0),
    "24_to_30": ("retime_fps", dict(fps_from=24, fps_to=30), 1.25),
    "30_to_24": ("retime_fps", dict(fps_from=30, fps_to=24), 0.8),
    "scale_3": ("retime_scale", dict(factor=3.0, pivot=1.0), 3.0),
}


@pytest.mark.parametrize("operator, options, factor", WHOLE_SCENE.values(), ids=WHOLE_SCENE.keys())
def test_whole_scene_keeps_every_nla_motion_in_seconds(keyrig, scene, run, operator, options, factor) -> None:
    objects = _nla_scene(keyrig)
    scene.frame_start, scene.frame_end = 1, 80
    scene.render.fps = int(options.get("fps_from", 24))
    old_frames = np.linspace(1.0, 80.0, 317)
    before = _motion(objects, old_frames)
    result, message = run(operator, scope="SCENE", **options)
    assert result == {"FINISHED"} and "NLA strips" in message, message
    # Math to illustrate: both conversions keep frame 1 and scale the time after it by the factor.
    after = _motion(objects, 1.0 + factor * (old_frames - 1.0))
    np.testing.assert_allclose(after, before, rtol=0, atol=2e-5 * np.ptp(before))


# --- F-modifiers and easings --------------------------------------------------------------------


def _configure(modifier) -> None:
    """Settings in frames for each kind of F-modifier, away from their defaults."""
    kind = modifier.type
    if kind == "NOISE":
        modifier.scale, modifier.offset, modifier.strength, modifier.phase = 3.0, 2.5, 2.0, 0.7
    elif kind == "STEPPED":
        modifier.frame_step, modifier.frame_offset = 2.0, 1.0
    elif kind == "GENERATOR":
        modifier.use_additive = True
        modifier.poly_order = 2
        modifier.coefficients = (0.5, -0.2, 0.03)
    elif kind == "FNGENERATOR":
        modifier.use_additive = True
        modifier.phase_multiplier, modifier.phase_offset, modifier.amplitude = 0.7, 0.4, 0.5
    elif kind == "LIMITS":
        modifier.use_min_x = modifier.use_max_x = True
        modifier.min_x, modifier.max_x = 3.0, 15.0
    elif kind == "ENVELOPE":
        points = ((2.0, -1.0, 1.0), (9.0, -0.5, 2.0), (16.0, 0.0, 1.0))
        for frame, _, _ in points:
            modifier.control_points.add(frame)
        # In bulk: setting a control point's min or max one by one runs Blender's update for the
        # modifier on the point, which reads past it and crashes now and then (retime_modifiers.write).
        for column, name in ((1, "min"), (2, "max")):
            modifier.control_points.foreach_set(name, np.array([point[column] for point in points], dtype=np.float32))


MODIFIERS = ["NOISE", "STEPPED", "GENERATOR", "FACTORISED", "FNGENERATOR", "LIMITS", "ENVELOPE", "RANGE"]


@pytest.mark.parametrize("kind", MODIFIERS)
def test_modifiers_keep_their_timing_through_a_retime(keyrig, scene, run, kind) -> None:
    ball = key_ball(keyrig)
    fcurve = curves_of(keyrig, ball)[("location", 2)]
    modifier = fcurve.modifiers.new({"FACTORISED": "GENERATOR", "RANGE": "NOISE"}.get(kind, kind))
    _configure(modifier)
    if kind == "FACTORISED":
        modifier.mode, modifier.poly_order = "POLYNOMIAL_FACTORISED", 2
        modifier.coefficients = (0.1, 1.0, -0.05, 2.0)
    if kind == "RANGE":
        modifier.use_restricted_range = True
        modifier.frame_start, modifier.frame_end, modifier.blend_in, modifier.blend_out = 4.0, 14.0, 2.0, 3.0
    old_frames = np.linspace(0.0, 22.0, 443)
    before = np.array([fcurve.evaluate(frame) for frame in old_frames])
    result, message = run("retime_scale", factor=1.5, pivot=3.0, scope="OBJECTS")
    assert result == {"FINISHED"} and "retimed the modifiers of 1 F-curve" in message, message
    # Math to illustrate: the whole evaluated curve, modifier included, at 3 + 1.5 (t − 3) is what
    # it was at t.
    after = np.array([fcurve.evaluate(frame) for frame in 3.0 + 1.5 * (old_frames - 3.0)])
    if keyrig.retime_modifiers.legacy_noise(modifier):
        # Blender 4.2's only noise divides a constant by the scale too: the speed is kept (scale
        # and offset follow the keys), not the exact pattern.
        assert "legacy Noise keeps its speed" in message
        assert (modifier.scale, modifier.offset) == pytest.approx((4.5, 2.25))
        return
    if kind == "STEPPED":
        # A step's edge can fall either side of a sample after float32 rounding: compare away from edges.
        keep = np.abs(((old_frames - 1.0) / 2.0) - np.round((old_frames - 1.0) / 2.0)) > 0.01
        before, after = before[keep], after[keep]
    np.testing.assert_allclose(after, before, rtol=0, atol=2e-5 * np.ptp(before))


def test_pins_retime_modifiers_linearly_and_say_so(keyrig, scene, run) -> None:
    ball = key_ball(keyrig)
    fcurve = curves_of(keyrig, ball)[("location", 2)]
    _configure(fcurve.modifiers.new("NOISE"))
    pins = [{"name": "", "old": 1.0, "new": 1.0}, {"name": "", "old": 8.0, "new": 14.0}, {"name": "", "old": 20.0, "new": 26.0}]
    result, message = run("retime_pins", pins=pins, scope="OBJECTS")
    assert result == {"FINISHED"} and "retimed the modifiers of 1 F-curve, linearly between its keys" in message
    # The line through f at the first and last keys: slope (26 − 1)/(20 − 1).
    assert fcurve.modifiers[0].scale == pytest.approx(3.0 * 25 / 19, rel=1e-6)


def test_a_modifier_setting_blender_cannot_hold_refuses_the_retime(keyrig, scene, run) -> None:
    ball = key_ball(keyrig)
    fcurve = curves_of(keyrig, ball)[("location", 2)]
    modifier = fcurve.modifiers.new("STEPPED")
    modifier.frame_step = 2.0
    keys = snapshot(keyrig, ball)
    result, message = run("retime_scale", factor=1e-4, pivot=1.0, scope="OBJECTS", measure=False)
    # Keys 1.5 frames apart would also collide at ×1e-4: the message is about whichever comes first.
    assert result == {"CANCELLED"} and 'location[2] in "' in message, message
    assert snapshot(keyrig, ball) == keys and modifier.frame_step == 2.0


@pytest.mark.parametrize("easing", ["BACK", "ELASTIC"])
def test_pins_across_eased_segments_say_where_the_deviation_is_not_measured(keyrig, scene, run, easing) -> None:
    ball = key_ball(keyrig)
    for point in curves_of(keyrig, ball)[("location", 2)].keyframe_points:
        point.interpolation = easing
    pins = [{"name": "", "old": 1.0, "new": 1.0}, {"name": "", "old": 8.0, "new": 12.0}, {"name": "", "old": 20.0, "new": 22.0}]
    result, message = run("retime_pins", pins=pins, scope="OBJECTS")
    # Between pins the timing curve is a cubic, which bends time inside each of the 5 eased
    # segments: Blender's easing only stretches linearly, and KeyRig cannot evaluate it to say by
    # how much. The Bézier curve (location x) is still measured.
    assert result == {"FINISHED"} and "(not measured on 5 segments eased by Back, Bounce, Elastic" in message, message
    assert float(message.split("max deviation ")[1].split(" ")[0]) > 0
