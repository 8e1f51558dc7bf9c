"""The GUI session of ``make test-blender``: KeyRig's sidebar tabs and redo panels in a real
Blender, photographed from outside it (Blender's own screenshot operator gives a black image under
Xvfb).  in_root.sh starts it under Xvfb, the window filling the screen, once the KeyRig zip is
installed and enabled as a user does:

    blender --window-geometry 0 0 W H --python tools/real_blender/gui_session.py -- OUT_DIR

For each shot of ``shots.SHOTS``: an empty file and the shot's scene, its editor maximized with the
sidebar open and dragged wider, the tab chosen with Ctrl+Wheel over the sidebar (4.3 cannot set
``Region.active_panel_category`` from Python), the shot's operator run as its button runs it, the
redo panel opened with a click, View All (Home) over the main region, then ``import -window root``
and a crop to the shot's regions, empty rows cut off its bottom: ``OUT_DIR/<name>.png``.  It
prints "keyrig-gui: done" at the end; an exception prints its traceback and quits Blender, and
in_root.sh fails on either a traceback or a missing "done".
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import traceback
import warnings
from collections.abc import Iterator
from pathlib import Path

import bpy
import numpy as np

# Blender's --python does not put the script's folder on sys.path.
sys.path.insert(0, str(Path(__file__).resolve().parent))
from shots import SHOTS, Shot  # noqa: E402 (needs the path above)

#: The sidebar's width in the pictures, in pixels: Blender's default, so the pictures show what a
#: user first sees, and a label cut short with an ellipsis shows up in them.
SIDEBAR_WIDTH = 291
#: Seconds for X events just sent to reach Blender and be handled, before waiting for a redraw.
EVENTS = 0.3
#: The longest wait for Blender to redraw an editor (software OpenGL on busy cores), in seconds.
REDRAW_TIMEOUT = 60.0
#: The regions whose redraw is waited for, when the editor has them.
WATCHED = ("WINDOW", "UI", "HUD")
#: The most tabs Ctrl+Wheel goes through looking for the shot's tab.
MAX_TABS = 12
#: Pixels kept below the lowest thing drawn when empty rows are cut off a picture's bottom.
MARGIN = 8
#: A collapsed redo panel is no taller than this many panel headers.
COLLAPSED_HEADERS = 1.5
#: A panel header's height at UI scale 1.
_HEADER_PIXELS = 26


def xdotool(*args: object) -> None:
    subprocess.run(["xdotool", *map(str, args)], check=True)


def window() -> bpy.types.Window:
    """Blender's one window (a timer's context has none right after a file is loaded)."""
    return bpy.context.window_manager.windows[0]


def editor_area(editor: str) -> bpy.types.Area:
    """The shot's area, looked up afresh (maximizing replaces the screen, redraws the regions)."""
    return next(area for area in window().screen.areas if area.type == editor)


def region_of(editor: str, kind: str) -> bpy.types.Region:
    found = [region for region in editor_area(editor).regions if region.type == kind and region.width > 1]
    if not found:
        raise RuntimeError(f"the {editor} has no {kind} region")
    return found[0]


def screen_box(region: bpy.types.Region) -> tuple[int, int, int, int]:
    """(left, top, right, bottom) of a region on the X screen.  Blender counts y from the window's
    bottom; the window fills the screen."""
    top = window().height - (region.y + region.height)
    return region.x, top, region.x + region.width, top + region.height


# The kinds of region drawn since redrawn() began waiting, noted by draw handlers of each editor
# type: (space type, handle, region kind), removed before Blender quits.
_drawn: set[str] = set()
_draw_handlers: list[tuple[type, object, str]] = []


def redrawn(editor: str) -> Iterator[float]:
    """Wait until Blender has handled the X events just sent and drawn the editor's regions again,
    so that a screenshot or a region's size is the new one, however busy the machine."""
    yield EVENTS
    area = editor_area(editor)
    space = type(area.spaces.active)
    for kind in WATCHED:
        if (space, kind) not in {(known, watched) for known, _, watched in _draw_handlers}:
            handle = space.draw_handler_add(_drawn.add, (kind,), kind, "POST_PIXEL")
            _draw_handlers.append((space, handle, kind))
    kinds = {region.type for region in area.regions if region.type in WATCHED and region.width > 1}
    _drawn.clear()
    area.tag_redraw()
    waited = 0.0
    while not kinds <= _drawn:
        if waited > REDRAW_TIMEOUT:
            raise RuntimeError(f"Blender drew only {sorted(_drawn)} of the {editor}'s {sorted(kinds)} in {waited:.0f} s")
        yield 0.1
        waited += 0.1


def header_pixels() -> int:
    return round(_HEADER_PIXELS * bpy.context.preferences.system.ui_scale)


def widen_sidebar(editor: str) -> Iterator[float]:
    """Drag the sidebar's left edge out to SIDEBAR_WIDTH, as a user does (its width is read-only)."""
    left, top, right, bottom = screen_box(region_of(editor, "UI"))
    y = (top + bottom) // 2
    target = right - SIDEBAR_WIDTH
    for command in (("mousemove", left, y), ("mousedown", 1), ("mousemove", (left + target) // 2, y),
                    ("mousemove", target, y), ("mouseup", 1)):
        xdotool(*command)
        yield 0.2
    yield from redrawn(editor)
    width = region_of(editor, "UI").width
    if abs(width - SIDEBAR_WIDTH) > 2:
        raise RuntimeError(f"the {editor} sidebar is {width} px wide after dragging its edge, not {SIDEBAR_WIDTH}")


def choose_tab(shot: Shot) -> Iterator[float]:
    """Ctrl+Wheel over the sidebar's tabs (at its right edge, away from any button) until the
    shot's tab shows."""
    seen = []
    for _ in range(MAX_TABS):
        sidebar = region_of(shot.editor, "UI")
        seen.append(sidebar.active_panel_category)
        if seen[-1] == shot.tab:
            return
        left, top, right, bottom = screen_box(sidebar)
        tabs = right - header_pixels() // 3
        xdotool("mousemove", tabs, (top + bottom) // 2, "keydown", "ctrl", "click", 5, "keyup", "ctrl")
        yield from redrawn(shot.editor)
    raise RuntimeError(f"no {shot.tab!r} tab in the {shot.editor} sidebar; Ctrl+Wheel showed {seen}")


def run_operator(shot: Shot) -> Iterator[float]:
    """The shot's operator in the editor's main region, as a button runs it: INVOKE_DEFAULT with an
    undo step, which registers it, so the redo panel appears; then that panel opened by a click."""
    module, name = shot.operator.split(".")
    area = editor_area(shot.editor)
    with bpy.context.temp_override(window=window(), area=area, region=region_of(shot.editor, "WINDOW")):
        result = getattr(getattr(bpy.ops, module), name)("INVOKE_DEFAULT", True, **shot.properties)
    if result != {"FINISHED"}:
        raise RuntimeError(f"{shot.operator}({shot.properties}) returned {result}")
    yield from redrawn(shot.editor)
    yield from open_redo_panel(shot.editor)


def open_redo_panel(editor: str) -> Iterator[float]:
    """Open the editor's redo panel with a click on its header, unless it is open."""
    redo = region_of(editor, "HUD")
    if redo.height <= COLLAPSED_HEADERS * header_pixels():
        left, top, right, bottom = screen_box(redo)
        xdotool("mousemove", (left + right) // 2, (top + bottom) // 2, "click", 1)
        yield from redrawn(editor)
        if region_of(editor, "HUD").height <= COLLAPSED_HEADERS * header_pixels():
            raise RuntimeError(f"the redo panel of {last_operator().bl_idname} did not open")


def open_shot(shot: Shot) -> Iterator[float]:
    """An empty file with the shot's scene, its editor maximized, the sidebar at SIDEBAR_WIDTH
    showing the shot's tab."""
    bpy.ops.wm.read_homefile(use_empty=True)
    yield EVENTS  # the timer's context has no window until the next tick
    shot.setup(bpy.context)
    # An undo step of its own, as a user's making of the scene would be: Ctrl+Z stops there.
    bpy.ops.ed.undo_push(message=f"Set up {shot.name}")
    area = max(window().screen.areas, key=lambda area: area.width * area.height)
    area.type = shot.editor
    area.spaces.active.show_region_ui = True
    with bpy.context.temp_override(window=window(), area=area):
        bpy.ops.screen.screen_full_area()
    yield from redrawn(shot.editor)
    yield from widen_sidebar(shot.editor)
    yield from choose_tab(shot)


def photograph(shot: Shot, out: Path) -> Iterator[float]:
    yield from open_shot(shot)
    if shot.operator:
        yield from run_operator(shot)
    # Frame what the operator made in the main region (View All), as a user does with Home over it.
    left, top, right, bottom = screen_box(region_of(shot.editor, "WINDOW"))
    xdotool("mousemove", (left + right) // 2, (top + bottom) // 2, "key", "Home")
    yield from redrawn(shot.editor)
    boxes = [screen_box(region_of(shot.editor, kind)) for kind in shot.regions]
    left, top = min(box[0] for box in boxes), min(box[1] for box in boxes)
    right, bottom = max(box[2] for box in boxes), max(box[3] for box in boxes)
    with tempfile.TemporaryDirectory() as folder:
        screen = Path(folder) / "screen.png"
        capture(screen)
        pixels = subprocess.run(["magick", screen, *crop(left, top, right, bottom), "-depth", "8", "RGB:-"],
                                check=True, capture_output=True).stdout
        height = drawn_height(np.frombuffer(pixels, np.uint8).reshape(bottom - top, right - left, 3))
        subprocess.run(["magick", screen, *crop(left, top, right, top + height), out / f"{shot.name}.png"],
                       check=True)
    print(f"keyrig-gui: {shot.name}.png, {right - left}x{height} px")


#: The key the session binds (in the add-on key map, for its own use) to Blender's "Copy Python
#: Command" of the button under the mouse: how it finds a button by what the button runs.
COPY_COMMAND = dict(type="F10", value="PRESS", ctrl=True, shift=True)
#: Pixels between probes when looking for buttons: less than a button's height (20 at scale 1).
PROBE_STEP = 15


def copied_under(x: int, y: int, key: str) -> Iterator[float]:
    """What ``key`` (a copy shortcut) copies with the mouse over (x, y): the Python command of an
    operator button (ctrl+shift+F10, COPY_COMMAND), or a field's value (ctrl+c); "" over nothing."""
    window_manager = bpy.context.window_manager
    window_manager.clipboard = ""
    xdotool("mousemove", x, y)
    yield 0.2
    xdotool("key", key)
    yield 0.2
    return window_manager.clipboard


def find_buttons(editor: str, kind: str, wanted, count: int, x: int | None = None) -> Iterator[float]:
    """Probe the region from its top until ``count`` operator buttons whose Python command
    ``wanted`` accepts are found: {command: (x, y)} in the order they are drawn."""
    left, top, right, bottom = screen_box(region_of(editor, kind))
    x = (left + right) // 2 if x is None else x
    found: dict[str, tuple[int, int]] = {}
    for y in range(top + PROBE_STEP // 2, bottom, PROBE_STEP):
        command = yield from copied_under(x, y, "ctrl+shift+F10")
        if wanted(command) and command not in found:
            found[command] = (x, y)
            if len(found) == count:
                return found
    raise RuntimeError(f"found {len(found)} of {count} buttons in the {editor}'s {kind}: {list(found)}")


def click(x: int, y: int) -> Iterator[float]:
    xdotool("mousemove", x, y)
    yield EVENTS
    xdotool("click", 1)
    yield EVENTS


def keyed_cube(context: bpy.types.Context) -> None:
    """The issue's scene: a cube keyed at frames 1, 25 and 49 in a 24 fps scene, keys selected."""
    bpy.ops.mesh.primitive_cube_add()
    cube = context.view_layer.objects.active
    cube.name = "Cube"
    for frame, x in ((1, 0.0), (25, 2.0), (49, 4.0)):
        cube.location.x = x
        cube.keyframe_insert("location", index=0, frame=frame)
    context.scene.render.fps, context.scene.render.fps_base = 24, 1.0


def key_frames() -> list[float]:
    """The cube's key frames, read afresh (undo replaces the data)."""
    return [key.co.x for key in bpy.data.objects["Cube"].animation_data.action.fcurves[0].keyframe_points]


def same_frames(frames: list[float], expected: list[float]) -> bool:
    return len(frames) == len(expected) and all(abs(a - b) < 1e-4 for a, b in zip(frames, expected))


def last_operator() -> bpy.types.Operator:
    return bpy.context.window_manager.operators[-1]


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
    for keys, frames in (("ctrl+z", before), ("ctrl+shift+z", expected)) if undo else ():
        xdotool("key", keys)
        yield 1.0
        if not same_frames(key_frames(), frames):
            raise RuntimeError(f"{label}, then {keys}: keys at {key_frames()}, expected {frames}")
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
    left, top, right, bottom = screen_box(region_of(editor, "HUD"))
    field = None
    for y in range(top + PROBE_STEP // 2, bottom, PROBE_STEP // 2):
        value = yield from copied_under((left + right) // 2, y, "ctrl+c")
        if value and abs(float(value) - last_operator().properties.fps_to) < 1e-3:
            field = ((left + right) // 2, y)
            break
    if field is None:
        raise RuntimeError("no To field in the frame-rate redo panel")
    before = list(frames)
    xdotool("mousemove", *field)
    yield EVENTS
    xdotool("click", "--repeat", 2, "--delay", 80, 1)
    yield EVENTS
    xdotool("key", "ctrl+a", "type", "29.97")
    xdotool("key", "Return")
    yield 1.5
    edited = last_operator().properties
    if abs(edited.fps_to - 29.97) > 1e-4:
        raise RuntimeError(f"the redo panel's To reads {edited.fps_to} after typing 29.97")
    frames = key_frames()
    print(f"keyrig-gui: redo panel: To edited to 29.97, keys at {[round(f, 3) for f in frames]}")
    if same_frames(frames, before):
        raise RuntimeError("editing To in the redo panel did not change the keys")
    yield from click(*buttons[second])
    frames = yield from checked_conversion(f"button {second!r} after the redo edit", rates[second]["fps_from"],
                                           rates[second]["fps_to"], frames)
    # The Key menu's KeyRig Retime entries (Scale Timing, then the conversions): the menu under the
    # mouse, an entry chosen with the keys.
    for index, name in enumerate(rates, start=1):
        left, top, right, bottom = screen_box(region_of(editor, "WINDOW"))
        xdotool("mousemove", (left + right) // 2, (top + bottom) // 2)
        yield EVENTS
        with bpy.context.temp_override(window=window(), area=editor_area(editor), region=region_of(editor, "WINDOW")):
            bpy.ops.wm.call_menu(name=retime_ui.KEYRIG_MT_retime.bl_idname)
        yield EVENTS
        # Blender opens a menu at the entry chosen last: Home goes to the first one.
        xdotool("key", "--delay", 50, "Home", *["Down"] * index, "Return")
        yield 1.0
        frames = yield from checked_conversion(f"Key menu entry {name!r}", rates[name]["fps_from"],
                                               rates[name]["fps_to"], frames)
    capture(out / "frame-rate-trial.png")


def crop(left: int, top: int, right: int, bottom: int) -> list[str]:
    """ImageMagick's arguments that crop a picture to this box."""
    return ["-crop", f"{right - left}x{bottom - top}+{left}+{top}", "+repage"]


def drawn_height(pixels: np.ndarray) -> int:
    """The picture's height without the empty rows at its bottom (the sidebar below its last panel),
    keeping a MARGIN: rows equal to the row MARGIN above the bottom, which is empty background
    (the rows under it may hold the area's border)."""
    body = pixels[:-MARGIN]
    drawn = np.flatnonzero(np.any(body != body[-1], axis=(1, 2)))
    return min(len(pixels), int(drawn[-1]) + 1 + MARGIN) if len(drawn) else len(pixels)


def quit_blender() -> Iterator[float]:
    """Quit in a tick of its own (quitting from the tick that had just loaded a file crashed 4.3)."""
    for space, handle, kind in reversed(_draw_handlers):
        space.draw_handler_remove(handle, kind)
    bpy.ops.wm.quit_blender()
    yield 0.0


def session(out: Path) -> Iterator[float]:
    # An opaque 3D Viewport sidebar, like the animation editors': its edge can be dragged at one
    # place, and the rows below its last panel are empty background that can be cut.
    bpy.context.preferences.system.use_region_overlap = False
    yield 2.0
    xdotool("key", "Escape")  # the splash screen
    for shot in SHOTS:
        yield from photograph(shot, out)
    keymap = bpy.context.window_manager.keyconfigs.addon.keymaps.new("User Interface")
    copy_command = keymap.keymap_items.new("ui.copy_python_command_button", **COPY_COMMAND)
    try:
        yield from frame_rate_trial(out)
    finally:
        keymap.keymap_items.remove(copy_command)
    print("keyrig-gui: done")
    yield 0.1
    yield from quit_blender()


def capture(path: Path) -> None:
    """The whole X screen as a PNG."""
    subprocess.run(["import", "-window", "root", path], check=True)


def main() -> None:
    out = Path(sys.argv[sys.argv.index("--") + 1])
    # Every warning shows, once per place, KeyRig's deprecations too; in_root.sh fails on KeyRig's.
    warnings.simplefilter("default")
    steps = session(out)

    def step() -> float | None:
        nonlocal steps
        try:
            return next(steps)
        except StopIteration:
            return None
        except Exception:
            traceback.print_exc()
            capture(out / "failure.png")
            print(f"keyrig-gui: FAILED, the screen is in {out / 'failure.png'}", file=sys.stderr)
            steps = quit_blender()
            return 0.1

    # Persistent: each shot loads a new file, which would otherwise remove the timer.
    bpy.app.timers.register(step, first_interval=1.0, persistent=True)


main()
