"""The GUI session's trials: what a user did in the window, step by step, each step checked on
Blender's data (keys, operators, settings), with Ctrl+Z and Ctrl+Shift+Z after each operator.
``TRIALS`` lists them; each takes a folder for its screenshots (the session's OUT/trials).
"""

from __future__ import annotations

import subprocess
from collections.abc import Callable, Iterator
from operator import eq
from pathlib import Path

import bpy
import numpy as np

from driving import (
    EVENTS, capture, click, columns, copied_under, editor_area, find_buttons, find_in_row, header_pixels,
    last_operator, open_redo_panel, open_shot, redrawn, region_of, screen_box, settled, type_into, window,
    xdotool,
)
from shots import Shot, face_and_brow, select_hand, suzanne, swinging_arm


def keyed_cube(context: bpy.types.Context) -> None:
    """The issue's scene: a cube keyed at frames 1, 25 and 49 in a 24 fps scene, keys selected."""
    bpy.ops.mesh.primitive_cube_add()
    cube = context.view_layer.objects.active
    cube.name = "Cube"
    for frame, x in ((1, 0.0), (25, 3.0), (49, 1.0)):
        cube.location.x = x
        cube.keyframe_insert("location", index=0, frame=frame)
    context.scene.render.fps, context.scene.render.fps_base = 24, 1.0


def cube_keys() -> bpy.types.FCurveKeyframePoints:
    """The keys of the cube's one F-curve, looked up afresh (undo replaces the data), through
    KeyRig's own lookup (Blender 4.4+ keeps F-curves in an action's slots)."""
    from bl_ext.user_default.keyrig import anim_data

    return anim_data.assigned_action(bpy.data.objects["Cube"])[1][0].keyframe_points


def key_frames() -> list[float]:
    return [key.co.x for key in cube_keys()]


def same_frames(frames: list[float], expected: list[float]) -> bool:
    return len(frames) == len(expected) and all(abs(a - b) < 1e-4 for a, b in zip(frames, expected))


def undone_and_redone(label: str, state: Callable[[], object], before: object, after: object,
                      same: Callable[[object, object], bool] = eq) -> Iterator[float]:
    """Ctrl+Z gives ``before`` back, Ctrl+Shift+Z ``after``: ``state()`` as ``same`` compares."""
    for keys, expected in (("ctrl+z", before), ("ctrl+shift+z", after)):
        xdotool("key", keys)
        if not (yield from settled(lambda: same(state(), expected))):
            raise RuntimeError(f"{label}, then {keys}: {state()}, expected {expected}")


def checked_conversion(label: str, fps_from: float, fps_to: float, before: list[float],
                       undo: bool = True) -> Iterator[float]:
    """After a click that should convert fps_from → fps_to: the operator that ran, the keys, then
    (if ``undo``) Ctrl+Z (the keys as before) and Ctrl+Shift+Z (converted again).  Returns the
    converted frames."""
    from bl_ext.user_default.keyrig.core import timing

    operator = last_operator()
    ran = (operator.bl_idname, round(operator.properties.fps_from, 3), round(operator.properties.fps_to, 3))
    if ran != ("KEYRIG_OT_retime_fps", round(fps_from, 3), round(fps_to, 3)):
        raise RuntimeError(f"{label} ran {ran}, not a {fps_from} → {fps_to} fps conversion")
    factor = float(timing.frame_rate(fps_to) / timing.frame_rate(fps_from))
    start = bpy.context.scene.frame_start
    expected = [start + (frame - start) * factor for frame in before]
    if not same_frames(key_frames(), expected):
        raise RuntimeError(f"{label}: keys at {key_frames()}, expected {expected}")
    if undo:
        yield from undone_and_redone(label, key_frames, before, expected, same_frames)
    print(f"keyrig-gui: {label}: {fps_from:g} → {fps_to:g} fps, keys at {[round(f, 3) for f in expected]}"
          + (", undone and redone" if undo else ""))
    return expected


def frame_rate_trial(out: Path) -> Iterator[float]:
    """The issue's trial: every frame-rate button in a row, a redo-panel edit, then another
    button, then the Key menu's entries, each checked on the keys, with Ctrl+Z and Ctrl+Shift+Z."""
    from bl_ext.user_default.keyrig import preset_library, retime_ui

    editor = "DOPESHEET_EDITOR"
    yield from open_shot(Shot("frame-rate-trial", editor, keyed_cube))
    rates = {name: preset_library.load("retime", name).values for name in retime_ui.fps_presets()}
    found = yield from find_buttons(editor, "UI", lambda command: "keyrig.retime_fps(preset=" in command, len(rates))
    buttons = {command.split('preset="')[1].split('"')[0]: place for command, place in found.items()}
    if list(buttons) != list(rates):
        raise RuntimeError(f"the frame-rate buttons are drawn as {list(buttons)}, not {list(rates)}")
    frames = key_frames()
    for name, values in rates.items():
        yield from click(*buttons[name])
        frames = yield from checked_conversion(f"button {name!r}", values["fps_from"], values["fps_to"], frames)
    # A button, its redo panel's To edited to 29.97, then another button: it does its own conversion.
    first, second = list(rates)[-1], list(rates)[0]
    yield from click(*buttons[first])
    frames = yield from checked_conversion(f"button {first!r}", rates[first]["fps_from"], rates[first]["fps_to"],
                                           frames, undo=False)
    yield from open_redo_panel(editor)
    shown_to = f"{last_operator().properties.fps_to:.1f}"
    found = yield from find_buttons(editor, "HUD", lambda value: value == shown_to, 1, key="ctrl+c")
    field = next(iter(found.values()))
    before = list(frames)
    yield from type_into(*field, "29.97")
    if not (yield from settled(lambda: abs(last_operator().properties.fps_to - 29.97) < 1e-4)):
        raise RuntimeError(f"the redo panel's To reads {last_operator().properties.fps_to} after typing 29.97")
    frames = key_frames()
    print(f"keyrig-gui: redo panel: To edited to 29.97, keys at {[round(f, 3) for f in frames]}")
    if same_frames(frames, before):
        raise RuntimeError("editing To in the redo panel did not change the keys")
    yield from click(*buttons[second])
    frames = yield from checked_conversion(f"button {second!r} after the redo edit", rates[second]["fps_from"],
                                           rates[second]["fps_to"], frames)
    # The Key menu's KeyRig Retime entries (Scale Timing, then the conversions): the menu under the
    # mouse, an entry chosen with the keys; the first, a middle and the last conversion (the menu
    # and the buttons set their preset alike, and every button was clicked above).
    names = list(rates)
    for index, name in [(names.index(name) + 1, name) for name in (names[0], names[len(names) // 2], names[-1])]:
        left, top, right, bottom = screen_box(region_of(editor, "WINDOW"))
        xdotool("mousemove", (left + right) // 2, (top + bottom) // 2)
        yield EVENTS
        with bpy.context.temp_override(window=window(), area=editor_area(editor), region=region_of(editor, "WINDOW")):
            bpy.ops.wm.call_menu(name=retime_ui.KEYRIG_MT_retime.bl_idname)
        yield EVENTS
        # Blender opens a menu at the entry chosen last: Home goes to the first one.
        xdotool("key", "--delay", 50, "Home", *["Down"] * index, "Return")
        yield from settled(lambda: not same_frames(key_frames(), frames))  # checked_conversion says what ran
        frames = yield from checked_conversion(f"Key menu entry {name!r}", rates[name]["fps_from"],
                                               rates[name]["fps_to"], frames)
    capture(out / "frame-rate-trial.png")


def keyed_cube_at_30(context: bpy.types.Context) -> None:
    """The cube in a 30 fps scene, as a motion-capture import leaves it, the Retime panel set to
    Whole Scene (whose Exclude field moves the boxes below it down)."""
    keyed_cube(context)
    context.scene.render.fps = 30
    context.scene.keyrig_retime.scope = "SCENE"


def scene_rate() -> float:
    from bl_ext.user_default.keyrig.retime import scene_rate

    return scene_rate(bpy.context.scene)


def from_state() -> tuple[float, bool]:
    """The Retime panel's From and whether it follows the scene (looked up afresh: undo replaces
    the data)."""
    settings = bpy.context.scene.keyrig_retime
    return settings.fps_from, settings.fps_from_scene


def pin_frames() -> list[float]:
    return [pin.old for pin in bpy.context.scene.keyrig_retime.pins]


def from_field(editor: str) -> Iterator[float]:
    """Where the Frame Rate box's From field is, found by the value it shows (the scene's rate)."""
    shown = f"{scene_rate():.1f}"
    found = yield from find_buttons(editor, "UI", lambda value: value == shown, 1, x=columns(editor, "UI")[0],
                                    key="ctrl+c")
    return next(iter(found.values()))


def retime_panel_trial(out: Path) -> Iterator[float]:
    """From follows the scene's rate (30 after a mocap import, 24 after a Whole Scene conversion,
    30 again after Ctrl+Z); a rate typed into it is undone on its own; + on a frame that has a pin
    adds none, and a new pin keeps the order."""
    editor = "DOPESHEET_EDITOR"
    yield from open_shot(Shot("retime-panel-trial", editor, keyed_cube_at_30))
    field = yield from from_field(editor)
    print(f"keyrig-gui: the From field shows {scene_rate():g}, the scene's rate")
    found = yield from find_buttons(editor, "UI", lambda command: 'preset="30 to Film 24"' in command, 1)
    yield from click(*next(iter(found.values())))
    if (bpy.context.scene.render.fps, last_operator().bl_idname) != (24, "KEYRIG_OT_retime_fps"):
        raise RuntimeError(f"the Whole Scene conversion left the scene at {scene_rate():g} fps")
    for label, keys, rate in (("after the conversion", None, 24.0), ("after Ctrl+Z", "ctrl+z", 30.0),
                              ("after Ctrl+Shift+Z", "ctrl+shift+z", 24.0)):
        if keys:
            xdotool("key", keys)
            yield from settled(lambda: abs(scene_rate() - rate) < 1e-9)  # checked below, with the field
        shown = yield from copied_under(*field, "ctrl+c")
        if shown != f"{rate:.1f}" or abs(scene_rate() - rate) > 1e-9:
            raise RuntimeError(f"{label} the scene runs at {scene_rate():g} fps and From shows {shown!r}")
        print(f"keyrig-gui: {label} the scene and the From field are at {rate:g} fps")
    # Scene Rate off, 25 typed into From: Ctrl+Z takes back the typing alone, then the toggle.
    toggle = yield from find_in_row(editor, "UI", lambda path: path == "keyrig_retime.fps_from_scene", field[1],
                                    key="ctrl+shift+c")
    yield from click(*toggle)
    if not (yield from settled(lambda: from_state() == (24.0, False))):
        raise RuntimeError(f"Scene Rate clicked off: From and following {from_state()}")
    yield from type_into(*field, "25")
    if not (yield from settled(lambda: from_state() == (25.0, False))):
        raise RuntimeError(f"typing 25 into From left From and following at {from_state()}")
    for expected in ((24.0, False), (24.0, True)):
        xdotool("key", "ctrl+z")
        if not (yield from settled(lambda: from_state() == expected)) or scene_rate() != 24.0:
            raise RuntimeError(f"Ctrl+Z after typing into From: From and following {from_state()}, expected "
                               f"{expected}; the scene at {scene_rate():g} fps")
    print("keyrig-gui: Scene Rate off, 25 typed into From; Ctrl+Z undid the typing, then the toggle")
    # + three times on frame 1, then once on frame 20: the pins box scrolled into view first.
    left, top, right, bottom = screen_box(region_of(editor, "UI"))
    xdotool("mousemove", (left + right) // 2, (top + bottom) // 2, "click", "--repeat", 12, "--delay", 30, 5)
    yield from redrawn(editor)
    # The list's + and − sit at the box's right edge, left of the tabs.
    found = yield from find_buttons(editor, "UI", lambda command: "keyrig.retime_pin_add(" in command, 1,
                                    x=right - 54)
    plus = next(iter(found.values()))
    for frame, presses, expected in ((1, 3, [1.0]), (20, 1, [1.0, 20.0])):
        bpy.context.scene.frame_set(frame)
        for _ in range(presses):
            yield from click(*plus)
        if pin_frames() != expected:
            raise RuntimeError(f"+ pressed {presses}× on frame {frame} left pins at {pin_frames()}, not {expected}")
    yield from undone_and_redone("the last +", pin_frames, [1.0], [1.0, 20.0])
    print(f"keyrig-gui: + three times on frame 1, once on 20: pins at {pin_frames()}, undone and redone")
    capture(out / "retime-panel-trial.png")


def hovered_tooltip(out: Path, name: str, place: tuple[int, int]) -> Iterator[float]:
    """Hover a button until its tooltip shows; the screen around it as OUT/tooltip-NAME.png.
    Fails if nothing new was drawn there (no tooltip)."""
    x, y = place
    # Blender draws a tooltip below the mouse, shifted left to stay on the screen.
    box = ["-crop", f"680x120+{max(0, x - 620)}+{y + 8}", "+repage"]
    xdotool("mousemove", x, y - 40)
    yield 0.5
    before = out / "tooltip-before.png"
    capture(before)
    xdotool("mousemove", x, y)
    yield 1.2
    after = out / f"tooltip-{name}.png"
    capture(after)
    pixels = []
    for picture in (before, after):
        raw = subprocess.run(["magick", picture, *box, "-depth", "8", "RGB:-"], check=True, capture_output=True).stdout
        pixels.append(np.frombuffer(raw, np.uint8))
    subprocess.run(["magick", after, *box, after], check=True)
    before.unlink()
    if np.count_nonzero(pixels[0] != pixels[1]) < 1000:
        raise RuntimeError(f"no tooltip showed over the {name} button")


def tooltips_trial(out: Path) -> Iterator[float]:
    """Each interpolator button shows its own tooltip (captured)."""
    from bl_ext.user_default.keyrig import interpolate

    editor = "GRAPH_EDITOR"
    yield from open_shot(Shot("tooltips-trial", editor, keyed_cube))
    # Two columns of buttons, row by row: the left one holds the odd one out.
    count = len(interpolate.MODES)
    buttons = {}
    for x, in_column in zip(columns(editor, "UI"), ((count + 1) // 2, count // 2)):
        found = yield from find_buttons(editor, "UI", lambda command: "keyrig.interpolate(" in command, in_column, x=x)
        buttons.update(found)
    modes = {command.split("mode='")[1].split("'")[0]: place for command, place in buttons.items()}
    for mode, *_ in interpolate.MODES:
        yield from hovered_tooltip(out, mode.lower(), modes[mode])
    print(f"keyrig-gui: tooltips of the {len(modes)} interpolator buttons in tooltip-*.png")


def shortcuts_trial(out: Path) -> Iterator[float]:
    """Shift+Ctrl+T and Shift+Ctrl+R over the Graph Editor open KeyRig's menus; an entry chosen
    with the keys runs, Ctrl+Z undoes it and Ctrl+Shift+Z redoes it."""
    from bl_ext.user_default.keyrig import interpolate

    editor = "GRAPH_EDITOR"
    yield from open_shot(Shot("shortcuts-trial", editor, keyed_cube))
    left, top, right, bottom = screen_box(region_of(editor, "WINDOW"))
    modes = [mode for mode, *_ in interpolate.MODES]
    for keys, index, check in (
            ("ctrl+shift+t", modes.index("NATURAL"), lambda op: op.bl_idname == "KEYRIG_OT_interpolate"
             and op.properties.mode == "NATURAL"),
            ("ctrl+shift+r", 1, lambda op: op.bl_idname == "KEYRIG_OT_retime_fps"
             and round(op.properties.fps_to, 3) == 25.0)):
        before = key_frames(), handles()
        xdotool("mousemove", (left + right) // 2, (top + bottom) // 2)
        yield EVENTS
        xdotool("key", keys)
        yield EVENTS
        xdotool("key", "--delay", 50, "Home", *["Down"] * index, "Return")
        yield from settled(lambda: (key_frames(), handles()) != before)  # checked below, with what ran
        ran = last_operator()
        if not check(ran) or (key_frames(), handles()) == before:
            raise RuntimeError(f"{keys} then entry {index} ran {ran.bl_idname}, changing "
                               f"{'nothing' if (key_frames(), handles()) == before else 'the keys'}")
        label = ran.bl_label
        yield from undone_and_redone(keys, lambda: (key_frames(), handles()), before, (key_frames(), handles()))
        print(f"keyrig-gui: {keys}: {label} from the menu, undone and redone")


def handles() -> list[float]:
    points = cube_keys()
    return [value for point in points for value in (*point.handle_left, *point.handle_right)]


def subdivided_suzanne(context: bpy.types.Context) -> None:
    """Suzanne with a Subdivision modifier and a vertex group "Left" (her left half, x > 0), the
    only selected object."""
    bpy.ops.mesh.primitive_monkey_add()
    monkey = context.view_layer.objects.active
    monkey.name = "Suzanne"
    monkey.modifiers.new("Subdivision", "SUBSURF")
    left = [vertex.index for vertex in monkey.data.vertices if vertex.co.x > 0]
    monkey.vertex_groups.new(name="Left").add(left, 1.0, "REPLACE")


def suzanne_state() -> tuple:
    """What the FFD operators and panel change: Suzanne's modifiers, its shape keys, whether the
    cage exists, where the cage's points are, the middle of Suzanne as shown, and the vertex group
    the FFD panel shows."""
    from bl_ext.user_default.keyrig.ffd_rig import vertex_group

    monkey = bpy.data.objects["Suzanne"]
    cage = bpy.data.objects.get("Suzanne FFD Cage")
    points = () if cage is None else tuple(round(value, 5) for vertex in cage.data.vertices for value in vertex.co)
    shapes = () if monkey.data.shape_keys is None else tuple(key.name for key in monkey.data.shape_keys.key_blocks)
    shown = monkey.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    middle = tuple(round(sum(vertex.co[axis] for vertex in shown.vertices) / len(shown.vertices), 4) for axis in range(3))
    group = "" if "KeyRig FFD" not in monkey.modifiers else vertex_group(monkey.modifiers["KeyRig FFD"])
    return tuple(modifier.name for modifier in monkey.modifiers), shapes, cage is not None, points, middle, group


def confirm_dialog(x: int, y: int) -> Iterator[float]:
    """Confirm a dialog that opened with the mouse at (x, y), over its first row's field: Return
    over that row's label (about seven panel headers to the left, at any UI scale), where it
    starts no text editing."""
    xdotool("mousemove", x - 7 * header_pixels(), y)
    yield EVENTS
    xdotool("key", "Return")


def one_more_point(x: int, y: int) -> Iterator[float]:
    """In the Set Resolution dialog, which opens with the mouse (at x, y) over its last Resolution
    field: Ctrl+Wheel adds a point on that axis, then the dialog is confirmed."""
    yield 0.5
    xdotool("keydown", "ctrl", "click", 4, "keyup", "ctrl")
    yield EVENTS
    yield from confirm_dialog(x, y)


#: The user preset the presets trial saves and removes.
TRIAL_PRESET = "Trial Squash"


def presets_trial(out: Path) -> Iterator[float]:
    """The FFD panel's + saves its settings as a user preset through the "Save FFD Preset" dialog
    (a name typed, then confirmed), and − removes it after a confirmation that names it; each
    dialog captured (preset-save-dialog.png, preset-remove-dialog.png)."""
    from bl_ext.user_default.keyrig import preset_library

    editor = "VIEW_3D"
    yield from open_shot(Shot("presets-trial", editor, suzanne), maximized=False)
    # + and − sit at the right of the panel's header, left of the tabs: + about 3¼ headers in.
    right = screen_box(region_of(editor, "UI"))[2]
    found = yield from find_buttons(editor, "UI", lambda command: 'preset_add(family="ffd")' in command, 1,
                                    x=right - round(3.25 * header_pixels()))
    x, y = next(iter(found.values()))
    yield from click(x, y)
    yield 0.5
    capture(out / "preset-save-dialog.png")
    # The dialog opens with the mouse over its first field, Name: a click edits it.
    xdotool("click", 1)
    yield EVENTS
    xdotool("type", "--delay", 30, TRIAL_PRESET)
    xdotool("key", "Return")
    yield EVENTS
    yield from confirm_dialog(x, y)
    if not (yield from settled(lambda: TRIAL_PRESET in preset_library.names("ffd"))):
        raise RuntimeError(f"the Save FFD Preset dialog saved no {TRIAL_PRESET!r}: {preset_library.names('ffd')}")
    saved = preset_library.library("ffd").find(TRIAL_PRESET)
    if saved.shipped:
        raise RuntimeError(f"{TRIAL_PRESET!r} was saved among the shipped presets")
    remove = yield from find_in_row(editor, "UI", lambda command: f'preset_remove(family="ffd", name="{TRIAL_PRESET}")'
                                    in command, y)
    yield from click(*remove)
    yield 0.5
    capture(out / "preset-remove-dialog.png")
    xdotool("key", "Return")
    if not (yield from settled(lambda: TRIAL_PRESET not in preset_library.names("ffd"))):
        raise RuntimeError(f"confirming the removal left {TRIAL_PRESET!r} among {preset_library.names('ffd')}")
    print(f"keyrig-gui: + saved the FFD settings as {TRIAL_PRESET!r} through its dialog; − removed it after "
          "its confirmation (preset-*-dialog.png)")


def menu_search(editor: str, text: str) -> Iterator[float]:
    """F3's menu search, invoked as its key map item does (under Xvfb 5.2 did not always take the
    F3 key itself), then typed into and confirmed as a user does."""
    with bpy.context.temp_override(window=window(), area=editor_area(editor), region=region_of(editor, "WINDOW")):
        bpy.ops.wm.search_menu("INVOKE_DEFAULT")
    yield 1.0
    xdotool("type", "--delay", 40, text)
    yield 1.0
    xdotool("key", "Return")


def ffd_trial(out: Path) -> Iterator[float]:
    """F3 finds Add FFD, which goes before the Subdivision; Tab into the cage and G moves the mesh;
    the Vertex Group menu masks it; each FFD button (Set Resolution… through its dialog) then runs,
    undoes and redoes, and Apply, Bake and Remove leave Suzanne active with the Properties editor
    where it was."""
    editor = "VIEW_3D"
    yield from open_shot(Shot("ffd-trial", editor, subdivided_suzanne), maximized=False)
    properties = next(area for area in window().screen.areas if area.type == "PROPERTIES").spaces.active
    properties.context = "MODIFIER"
    left, top, right, bottom = screen_box(region_of(editor, "WINDOW"))
    middle = ((left + right) // 2, (top + bottom) // 2)
    rest = suzanne_state()
    xdotool("mousemove", *middle)
    yield EVENTS
    yield from menu_search(editor, "add ffd")
    yield from settled(lambda: suzanne_state()[0] != rest[0])  # checked below, with what ran
    added = suzanne_state()
    if last_operator().bl_idname != "KEYRIG_OT_ffd_add" or added[0] != ("KeyRig FFD", "Subdivision"):
        raise RuntimeError(f"F3 \"add ffd\" ran {last_operator().bl_idname}, leaving the modifiers {added[0]}")
    yield from undone_and_redone("Add FFD from F3", suzanne_state, rest, added)
    print("keyrig-gui: F3 found Add FFD; it went before the Subdivision; undone and redone")
    # Tab into the cage (the active object), select every point, G with the mouse, click, Tab out.
    xdotool("mousemove", *middle)
    yield EVENTS
    for keys in ("Tab", "a", "g"):
        xdotool("key", keys)
        yield EVENTS
    for step in range(1, 7):
        xdotool("mousemove", middle[0] + 15 * step, middle[1])
        yield 0.1
    xdotool("click", 1)
    yield EVENTS
    xdotool("key", "Tab")
    yield from settled(lambda: bpy.data.objects["Suzanne FFD Cage"].mode == "OBJECT")
    moved = suzanne_state()
    if moved[3] == added[3] or moved[4] == added[4]:
        raise RuntimeError(f"grabbing the cage's points moved the cage {moved[3] != added[3]}, the mesh "
                           f"{moved[4] != added[4]} (middle {added[4]} → {moved[4]})")
    print(f"keyrig-gui: G on the cage in Edit Mode moved Suzanne's middle from {added[4]} to {moved[4]}")
    # The panel's one Vertex Group field, between Strength and Extrapolate (found by the data paths
    # Ctrl+Shift+C copies), chosen from its menu by typing, as a user does: then only Suzanne's left
    # half follows the cage.
    from bl_ext.user_default.keyrig import node_inputs

    ids = node_inputs.identifiers(bpy.data.objects["Suzanne"].modifiers["KeyRig FFD"].node_group)
    inputs = (ids["Strength"], ids["Extrapolate"])
    found = yield from find_buttons(editor, "UI", lambda path: any(name in path for name in inputs), 2,
                                    x=columns(editor, "UI")[1], key="ctrl+shift+c")
    (x, above), (_, below) = found.values()
    yield from click(x, (above + below) // 2)
    yield 0.5
    xdotool("type", "--delay", 40, "Left")
    yield EVENTS
    xdotool("key", "Return")
    yield from settled(lambda: suzanne_state()[5] != moved[5])  # checked below, with what ran
    masked = suzanne_state()
    if masked[5] != "Left" or masked[4] == moved[4] or last_operator().bl_idname != "KEYRIG_OT_ffd_vertex_group":
        raise RuntimeError(f"choosing 'Left' in the Vertex Group menu ran {last_operator().bl_idname}, giving "
                           f"{masked[5]!r}, the middle {masked[4]}")
    yield from undone_and_redone("picking a vertex group", suzanne_state, moved, masked)
    print(f"keyrig-gui: the Vertex Group menu masked the FFD by 'Left' (middle {moved[4]} → {masked[4]}); "
          "undone and redone")
    buttons = {}
    # Set Resolution… spans the box, below the two-column rows.
    for x, wanted in zip(columns(editor, "UI"), (("ffd_reset(", "ffd_apply(", "ffd_set_resolution("),
                                                 ("ffd_remove(", "ffd_bake"))):
        found = yield from find_buttons(editor, "UI", lambda command: command.startswith(tuple(
            f"bpy.ops.keyrig.{name}" for name in wanted)), len(wanted), x=x)
        buttons.update({command.split("(")[0].removeprefix("bpy.ops.keyrig."): place for command, place in found.items()})
    for name in ("ffd_reset", "ffd_set_resolution", "ffd_bake_shape_key", "ffd_apply", "ffd_remove"):
        before = suzanne_state()
        yield from click(*buttons[name])
        if name == "ffd_set_resolution":
            yield from one_more_point(*buttons[name])
        yield from settled(lambda: suzanne_state() != before)  # checked below, with what ran
        after = suzanne_state()
        monkey = bpy.data.objects["Suzanne"]
        if after == before or last_operator().bl_idname != f"KEYRIG_OT_{name}":
            raise RuntimeError(f"the {name} button ran {last_operator().bl_idname}, changing {after != before}")
        keeps_the_ffd = name in ("ffd_reset", "ffd_set_resolution")
        if not keeps_the_ffd and (bpy.context.view_layer.objects.active != monkey or not monkey.select_get()
                                    or properties.context != "MODIFIER"):
            raise RuntimeError(f"after {name} the active object is {bpy.context.view_layer.objects.active} and "
                               f"the Properties editor shows {properties.context}")
        yield from undone_and_redone(f"the {name} button", suzanne_state, before, after)
        if not keeps_the_ffd:
            xdotool("key", "ctrl+z")  # the FFD back for the next button
            if not (yield from settled(lambda: suzanne_state() == before)):
                raise RuntimeError(f"Ctrl+Z after {name} did not bring the FFD back")
        print(f"keyrig-gui: {name}: ran from its button{' and dialog' if name == 'ffd_set_resolution' else ''}, "
              "undone and redone")
    capture(out / "ffd-trial.png")


def three_suzannes(context: bpy.types.Context) -> None:
    """Suzannes "Part0" to "Part2" side by side, all selected, "Part0" active."""
    for index in range(3):
        bpy.ops.mesh.primitive_monkey_add(location=(2.5 * (index - 1), 0.0, 0.0))
        context.view_layer.objects.active.name = f"Part{index}"
    for obj in context.view_layer.objects:
        obj.select_set(True)
    context.view_layer.objects.active = bpy.data.objects["Part0"]


def shared_state() -> tuple:
    """The KeyRig FFDs of the three Suzannes: for each, the name of its cage (or None)."""
    from bl_ext.user_default.keyrig import ffd_rig

    cages = []
    for index in range(3):
        modifier = ffd_rig.find_modifier(bpy.data.objects[f"Part{index}"])
        cage = None if modifier is None else ffd_rig.cage_of(modifier)
        cages.append(None if cage is None else cage.name)
    return tuple(cages)


def shared_cage_trial(out: Path) -> Iterator[float]:
    """With three Suzannes selected, the panel's Add FFD makes one shared cage (its button says
    shared=True); the cage's panel lists them, and one's own Remove button takes that one off the
    cage alone; Set Box… runs through its dialog, which starts at the cage's box."""
    editor = "VIEW_3D"
    yield from open_shot(Shot("shared-cage-trial", editor, three_suzannes), maximized=False)
    rest = shared_state()
    found = yield from find_buttons(editor, "UI", lambda command: command.startswith("bpy.ops.keyrig.ffd_add("), 1)
    ((command, place),) = found.items()
    if "shared=True" not in command:
        raise RuntimeError(f"with three meshes selected the panel's Add FFD button runs {command}")
    yield from click(*place)
    yield from settled(lambda: shared_state() != rest)
    added = shared_state()
    if len(set(added)) != 1 or None in added:
        raise RuntimeError(f"the panel's Add FFD gave the Suzannes the cages {added}")
    yield from undone_and_redone("Add FFD on one shared cage", shared_state, rest, added)
    print(f"keyrig-gui: Add FFD from the panel put Part0-2 on one cage, '{added[0]}'; undone and redone")
    capture(out / "shared-cage.png")
    # The cage is active: its panel lists the three, each with its own Apply and Remove icons at
    # the right of its row, Remove last, left of the sidebar's tabs (each about a header wide).
    right = screen_box(region_of(editor, "UI"))[2]
    found = yield from find_buttons(editor, "UI", lambda command: 'ffd_remove(target="Part1")' in command, 1,
                                    x=right - 2 * header_pixels())
    yield from click(*next(iter(found.values())))
    yield from settled(lambda: shared_state() != added)
    removed = shared_state()
    if removed != (added[0], None, added[2]) or last_operator().bl_idname != "KEYRIG_OT_ffd_remove":
        raise RuntimeError(f"Part1's Remove button ran {last_operator().bl_idname}, leaving the cages {removed}")
    yield from undone_and_redone("Part1's own Remove", shared_state, added, removed)
    print("keyrig-gui: Part1's own Remove button took it off the shared cage, the others kept it; undone and redone")
    from bl_ext.user_default.keyrig import ffd_rig

    def box() -> tuple:
        rig = ffd_rig.Rig.of(bpy.data.objects["Part0"], ffd_rig.find_modifier(bpy.data.objects["Part0"]))
        return tuple(round(value, 4) for value in rig.lattice.axes.ravel())

    # Remove left Part1 active, as Apply and Remove do: the cage active again, as a click on it in
    # the Outliner makes it.
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj.name == added[0])
    bpy.context.view_layer.objects.active = bpy.data.objects[added[0]]
    yield from redrawn(editor)
    before = box()
    found = yield from find_buttons(editor, "UI", lambda command: command.startswith("bpy.ops.keyrig.ffd_set_box("), 1)
    x, y = next(iter(found.values()))
    yield from click(x, y)
    yield 0.5
    capture(out / "set-box-dialog.png")
    # The dialog opens with the mouse over its first field, Origin X; its Size X field is the
    # fourth row: Ctrl+Wheel adds to it, as on any number field, then confirm.
    xdotool("mousemove", x, y + 3 * header_pixels())
    yield EVENTS
    xdotool("keydown", "ctrl", "click", 4, "keyup", "ctrl")
    yield EVENTS
    yield from confirm_dialog(x, y)
    yield from settled(lambda: box() != before)
    after = box()
    if after == before or last_operator().bl_idname != "KEYRIG_OT_ffd_set_box":
        raise RuntimeError(f"the Set Box… dialog ran {last_operator().bl_idname}, the box {before} → {after}")
    yield from undone_and_redone("Set Box…", box, before, after)
    print(f"keyrig-gui: Set Box… opened at the cage's box and widened it ({before[0]} → {after[0]}); undone and redone")


def wire_state() -> tuple:
    """The Face's modifiers, how far its evaluated vertices are from its own (rounded), and the
    Brow curve's mode."""
    face = bpy.data.objects["Face"]
    mesh = face.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    shown = np.array([vertex.co for vertex in mesh.vertices])
    own = np.array([vertex.co for vertex in face.data.vertices])
    return (tuple(modifier.name for modifier in face.modifiers), round(float(np.abs(shown - own).max()), 4),
            bpy.data.objects["Brow"].mode)


def wire_trial(out: Path) -> Iterator[float]:
    """F3 finds Add Wire, which binds the active curve to the selected Face; Tab into the curve and
    G moves its points, and the Face follows live; the Wire panel's Reset rebinds it (the Face at
    rest again), and Remove takes the wire off, each undone and redone."""
    editor = "VIEW_3D"
    yield from open_shot(Shot("wire-trial", editor, face_and_brow), maximized=False)
    left, top, right, bottom = screen_box(region_of(editor, "WINDOW"))
    middle = ((left + right) // 2, (top + bottom) // 2)
    rest = wire_state()
    xdotool("mousemove", *middle)
    yield EVENTS
    yield from menu_search(editor, "add wire")
    yield from settled(lambda: wire_state()[0] != rest[0])
    added = wire_state()
    if last_operator().bl_idname != "KEYRIG_OT_wire_add" or added[:2] != (("KeyRig Wire",), 0.0):
        raise RuntimeError(f"F3 \"add wire\" ran {last_operator().bl_idname}, leaving {added}")
    if bpy.context.view_layer.objects.active != bpy.data.objects["Face"]:
        raise RuntimeError(f"after Add Wire the active object is {bpy.context.view_layer.objects.active}")
    yield from undone_and_redone("Add Wire from F3", wire_state, rest, added)
    print("keyrig-gui: F3 found Add Wire; the Face has a KeyRig Wire and is active; undone and redone")
    # The curve active (as a click in the Outliner makes it), Tab, select every point, G, click, Tab.
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj.name == "Brow")
    bpy.context.view_layer.objects.active = bpy.data.objects["Brow"]
    xdotool("mousemove", *middle)
    yield EVENTS
    for keys in ("Tab", "a", "g"):
        xdotool("key", keys)
        yield EVENTS
    for step in range(1, 7):
        xdotool("mousemove", middle[0], middle[1] - 12 * step)
        yield 0.1
    xdotool("click", 1)
    yield EVENTS
    xdotool("key", "Tab")
    yield from settled(lambda: wire_state()[2] == "OBJECT" and wire_state()[1] > 0.0)
    moved = wire_state()
    if moved[1] == 0.0:
        raise RuntimeError(f"grabbing the curve's points left the Face at rest ({moved})")
    print(f"keyrig-gui: G on the curve in Edit Mode moved the Face by up to {moved[1]}")
    capture(out / "wire-trial.png")
    face = bpy.data.objects["Face"]
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj == face)
    bpy.context.view_layer.objects.active = face
    yield from redrawn(editor)
    # The modifier's own Reset and Remove, side by side below its wires (a wire's row has its own,
    # with wire=1, as icons at its right).
    for x, name, wanted in zip(columns(editor, "UI"), ("wire_reset", "wire_remove"),
                               (lambda state: state[1] == 0.0 and state[0] == ("KeyRig Wire",),
                                lambda state: state[0] == ())):
        before = wire_state()
        found = yield from find_buttons(editor, "UI", lambda command: command.startswith(
            f"bpy.ops.keyrig.{name}(") and "wire=1" not in command, 1, x=x)
        yield from click(*next(iter(found.values())))
        yield from settled(lambda: wire_state() != before)
        after = wire_state()
        if not wanted(after) or last_operator().bl_idname != f"KEYRIG_OT_{name}":
            raise RuntimeError(f"the panel's {name} button ran {last_operator().bl_idname}, leaving {after}")
        yield from undone_and_redone(f"the panel's {name}", wire_state, before, after)
        print(f"keyrig-gui: the Wire panel's {name} button ran ({before} → {after}); undone and redone")


def hand_keys() -> list[bytes]:
    """The bytes of every key and handle of the Hand's location channels, looked up afresh."""
    from bl_ext.user_default.keyrig import anim_data

    found = []
    for fcurve in anim_data.assigned_action(bpy.data.objects["Arm"])[1]:
        if fcurve.data_path == 'pose.bones["Hand"].location':
            for name in ("co", "handle_left", "handle_right"):
                values = np.empty(2 * len(fcurve.keyframe_points), dtype=np.float32)
                fcurve.keyframe_points.foreach_get(name, values)
                found.append(values.tobytes())
    return found


def hand_key_frames() -> list[float]:
    """The frames of the Hand's location X keys."""
    from bl_ext.user_default.keyrig import anim_data

    fcurve = next(fcurve for fcurve in anim_data.assigned_action(bpy.data.objects["Arm"])[1]
                  if fcurve.data_path == 'pose.bones["Hand"].location')
    return [round(key.co.x, 3) for key in fcurve.keyframe_points]


def hand_at(frame: int) -> np.ndarray:
    """The Hand's head in world space at ``frame`` (the scene's frame left as it was)."""
    from bl_ext.user_default.keyrig import trails

    scene = bpy.context.scene
    current = scene.frame_current
    scene.frame_set(frame)
    position = trails.world_position(bpy.data.objects["Arm"], "Hand", bpy.context.evaluated_depsgraph_get())
    scene.frame_set(current)
    return position


def trail_point(editor: str, frame: int) -> tuple[int, int]:
    """Where the Hand's trail point at ``frame`` is on the X screen."""
    from bpy_extras.view3d_utils import location_3d_to_region_2d

    region = region_of(editor, "WINDOW")
    place = location_3d_to_region_2d(region, region.data, hand_at(frame))
    left, _, _, bottom = screen_box(region)
    return left + round(place.x), bottom - round(place.y)


def dragged(start: tuple[int, int], step: tuple[int, int], then: str, alt: bool = False) -> Iterator[float]:
    """Hover a trail key point, press (with Alt), drag in six steps, then "release" or press a key."""
    xdotool("mousemove", *start)
    yield EVENTS
    if alt:
        xdotool("keydown", "alt")
        yield EVENTS
    xdotool("mousedown", 1)
    if alt:
        yield EVENTS
        xdotool("keyup", "alt")
    yield EVENTS
    for count in range(1, 7):
        xdotool("mousemove", start[0] + step[0] * count, start[1] + step[1] * count)
        yield 0.1
    yield EVENTS
    if then == "release":
        xdotool("mouseup", 1)
    else:
        xdotool("key", then)
        xdotool("mouseup", 1)
    yield EVENTS


def pixels_differing(first: Path, second: Path, box: tuple[int, int, int, int]) -> int:
    """How many pixels differ between two screenshots inside box (left, top, right, bottom)."""
    left, top, right, bottom = box
    crop = f"{right - left}x{bottom - top}+{left}+{top}"
    result = subprocess.run(["compare", "-metric", "AE", "(", first, "-crop", crop, ")", "(", second, "-crop", crop,
                             ")", "null:"], capture_output=True, text=True)
    return int(float(result.stderr.split()[0]))


def draw_times(editor: str, rebuild: bool, count: int = 30) -> Iterator[float]:
    """The median time of the trail draw handler over ``count`` redraws of the viewport, with its
    batches cached, or rebuilt every time."""
    import time

    from bl_ext.user_default.keyrig import trail_overlay

    samples: list[float] = []

    def timed() -> None:
        if rebuild:
            trail_overlay._batches.clear()
        start = time.perf_counter()
        trail_overlay.draw_view()
        samples.append(time.perf_counter() - start)

    handle = bpy.types.SpaceView3D.draw_handler_add(timed, (), "WINDOW", "POST_VIEW")
    try:
        while len(samples) < count:
            editor_area(editor).tag_redraw()
            yield 0.05
    finally:
        bpy.types.SpaceView3D.draw_handler_remove(handle, "WINDOW")
    return float(np.median(samples))


def trail_trial(out: Path) -> Iterator[float]:
    """The Hand's motion trail is drawn (Shift+Ctrl+T hides and shows it, a shortcut Blender's own
    key map leaves free); the Trail panel's Edit Trail, then a drag of the Hand's key point at
    frame 24 moves its location keys there and nowhere else, Ctrl+Z and Ctrl+Shift+Z undo and redo
    it; Shift+Ctrl+E, a drag and Esc leave every key as it was; Alt+drag along the trail slides a
    key to a later frame. Then the draw handler is timed with 10 trails of 250 frames."""
    editor = "VIEW_3D"
    yield from open_shot(Shot("trail-trial", editor, swinging_arm, select=select_hand), maximized=False)
    default = bpy.context.window_manager.keyconfigs.default
    for name in ("3D View", "3D View Generic", "Object Mode", "Pose", "Object Non-modal", "Window", "Screen", "Frames"):
        taken = [(item.idname, item.type) for item in default.keymaps[name].keymap_items
                 if item.type in "TE" and item.ctrl and item.shift and not item.alt and not item.oskey]
        if taken:
            raise RuntimeError(f"Shift+Ctrl+T/E is taken in Blender's {name} key map: {taken}")
    viewport = screen_box(region_of(editor, "WINDOW"))
    xdotool("mousemove", (viewport[0] + viewport[2]) // 2, (viewport[1] + viewport[3]) // 2)
    yield from redrawn(editor)
    capture(out / "trail-shown.png")
    xdotool("key", "shift+ctrl+t")
    if not (yield from settled(lambda: not bpy.context.scene.keyrig_trail.show)):
        raise RuntimeError("Shift+Ctrl+T did not hide the trail")
    yield from redrawn(editor)
    capture(out / "trail-hidden.png")
    drawn = pixels_differing(out / "trail-shown.png", out / "trail-hidden.png", viewport)
    if drawn < 200:
        raise RuntimeError(f"the trail changes only {drawn} pixels of the viewport")
    xdotool("key", "shift+ctrl+t")
    if not (yield from settled(lambda: bpy.context.scene.keyrig_trail.show)):
        raise RuntimeError("Shift+Ctrl+T did not show the trail again")
    print(f"keyrig-gui: the Hand's trail is drawn ({drawn} pixels); Shift+Ctrl+T hides and shows it")
    before_keys, before_hand = hand_keys(), hand_at(24)
    found = yield from find_buttons(editor, "UI", lambda command: command.startswith("bpy.ops.keyrig.trail_edit("), 1)
    yield from click(*next(iter(found.values())))
    yield from dragged(trail_point(editor, 24), (-10, -8), "release")
    if not (yield from settled(lambda: hand_keys() != before_keys)):
        raise RuntimeError("dragging the trail's key point at frame 24 changed no key")
    moved_keys, moved_hand = hand_keys(), hand_at(24)
    if last_operator().bl_idname != "KEYRIG_OT_trail_edit" or np.linalg.norm(moved_hand - before_hand) < 0.05:
        raise RuntimeError(f"{last_operator().bl_idname} moved the Hand at frame 24 by {moved_hand - before_hand}")
    others = [hand_at(frame) for frame in (12, 36)]
    capture(out / "trail-dragged.png")
    yield from undone_and_redone("a drag of the trail", hand_keys, before_keys, moved_keys)
    print(f"keyrig-gui: the panel's Edit Trail and a drag moved the Hand at frame 24 by "
          f"{np.round(moved_hand - before_hand, 3)} (frames 12 and 36 at {np.round(others, 3).tolist()}); "
          "undone and redone")
    xdotool("mousemove", (viewport[0] + viewport[2]) // 2, (viewport[1] + viewport[3]) // 2)
    yield EVENTS
    xdotool("key", "shift+ctrl+e")
    yield EVENTS
    yield from dragged(trail_point(editor, 36), (12, 6), "Escape")
    yield from redrawn(editor)
    if hand_keys() != moved_keys:
        raise RuntimeError("Esc during a drag left the keys changed")
    print("keyrig-gui: Shift+Ctrl+E, a drag and Esc left every key byte for byte")
    # Alt+drag from the key at 36 towards the trail's point at 42 slides the key in time.
    target = trail_point(editor, 42)
    start = trail_point(editor, 36)
    xdotool("key", "shift+ctrl+e")
    yield EVENTS
    yield from dragged(start, ((target[0] - start[0]) // 6, (target[1] - start[1]) // 6), "release", alt=True)
    if not (yield from settled(lambda: hand_key_frames() != [1.0, 12.0, 24.0, 36.0, 48.0])):
        raise RuntimeError("Alt+dragging the key point at frame 36 along the trail moved no key in time")
    slid = hand_key_frames()
    if last_operator().bl_idname != "KEYRIG_OT_trail_edit" or slid[:3] != [1.0, 12.0, 24.0] or not 36 < slid[3] < 48:
        raise RuntimeError(f"{last_operator().bl_idname}: Alt+drag left the Hand's keys at {slid}")
    yield from undone_and_redone("an Alt+drag along the trail", hand_key_frames, [1.0, 12.0, 24.0, 36.0, 48.0], slid)
    print(f"keyrig-gui: Alt+drag along the trail slid the Hand's key from frame 36 to {slid[3]:g}; undone and redone")
    # Alt+B around the Hand's point at frame 24: the trail keeps what is inside the box only.
    from bl_ext.user_default.keyrig import trail_overlay

    region = region_of(editor, "WINDOW")
    left, top, _, bottom = screen_box(region)
    x, y = trail_point(editor, 24)
    box = dict(xmin=x - left - 30, xmax=x - left + 30, ymin=bottom - y - 30, ymax=bottom - y + 30)
    with bpy.context.temp_override(window=window(), area=editor_area(editor), region=region):
        bpy.ops.view3d.clip_border(**box)
    kept = trail_overlay._inside(np.array([hand_at(24), hand_at(1)]), region.data)
    with bpy.context.temp_override(window=window(), area=editor_area(editor), region=region):
        bpy.ops.view3d.clip_border()  # Alt+B again: clipping off
    if kept is None or kept.tolist() != [True, False]:
        raise RuntimeError(f"clipping around the frame 24 point kept {kept} of (frame 24, frame 1)")
    print("keyrig-gui: Alt+B around the trail's frame 24 point keeps it and clips frame 1's")
    # Ten trails of 250 frames, to time the draw handler.
    bpy.ops.object.mode_set(mode="OBJECT")
    rng = np.random.default_rng(2)
    for index in range(10):
        flyer = bpy.data.objects.new(f"Flyer{index}", None)
        bpy.context.scene.collection.objects.link(flyer)
        for frame in range(1, 251, 25):
            flyer.location = rng.normal(size=3) * 2
            flyer.keyframe_insert("location", frame=frame)
    for obj in bpy.context.scene.objects:
        obj.select_set(obj.name.startswith("Flyer"))
    settings = bpy.context.scene.keyrig_trail
    settings.before, settings.after = 125, 124
    bpy.context.scene.frame_set(125)
    yield from redrawn(editor)
    from bl_ext.user_default.keyrig import trail_overlay

    shown = sorted((item.name, len(item.frames)) for item in trail_overlay.cached())
    if shown != [(f"Flyer{index}", 250) for index in range(10)]:
        raise RuntimeError(f"10 selected flyers show the trails {shown}")
    cached = yield from draw_times(editor, rebuild=False)
    rebuilt = yield from draw_times(editor, rebuild=True)
    print(f"keyrig-gui: the trail draw handler with 10 trails of 250 frames: {cached * 1e3:.2f} ms with its "
          f"batches cached, {rebuilt * 1e3:.2f} ms rebuilding them (target <= 2 ms: "
          f"{'met' if cached <= 0.002 else 'MISSED'} cached, {'met' if rebuilt <= 0.002 else 'MISSED'} rebuilt)")


TRIALS = (frame_rate_trial, retime_panel_trial, tooltips_trial, shortcuts_trial, presets_trial, ffd_trial,
          shared_cage_trial, wire_trial, trail_trial)
