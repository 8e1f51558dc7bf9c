"""Driving Blender's window from the GUI session as a user does, with X events from outside it
(xdotool) and checks on Blender's own data: finding an editor's regions on the X screen, waiting
for them to be redrawn, dragging the sidebar, choosing its tab, finding a button by the Python
command it runs, clicking, opening the redo panel, photographing the screen.

Generators yield the seconds to wait before they go on (the GUI session runs them from a timer).
"""

from __future__ import annotations

import subprocess
from collections.abc import Callable, Iterator
from pathlib import Path

import bpy

from shots import Shot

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
#: A collapsed redo panel is no taller than this many panel headers.
COLLAPSED_HEADERS = 1.5
#: A panel header's height at UI scale 1.
_HEADER_PIXELS = 26
#: How the session finds a button by what it runs: the Python command of the operator button under
#: the mouse, copied with a key. Blender 5.2's Ctrl+C copies it; 4.3's copies nothing there, so
#: the session binds Blender's "Copy Python Command" (which a key binding copies nothing with in
#: 5.2) to COPY_COMMAND, in the add-on key map for its own use.
COPY_COMMAND = dict(type="F10", value="PRESS", ctrl=True, shift=True)
COMMAND_KEY = "ctrl+c" if bpy.app.version >= (5, 2, 0) else "ctrl+shift+F10"
#: Pixels between probes when looking for buttons: less than a button's height (20 at scale 1).
PROBE_STEP = 15
#: Seconds for Blender to take the mouse over a button, then the copy key, while probing; a probe
#: down a column that misses a button probes again at twice the wait before it fails.
PROBE_WAIT = 0.06
#: The longest wait for keys just sent (Ctrl+Z, Ctrl+Shift+Z, a menu entry) to take effect, and
#: the time between looks, in seconds.
SETTLE_TIMEOUT = 10.0
SETTLE_STEP = 0.1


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


def remove_draw_handlers() -> None:
    """The draw handlers redrawn() added, removed (before Blender quits)."""
    for space, handle, kind in reversed(_draw_handlers):
        space.draw_handler_remove(handle, kind)
    _draw_handlers.clear()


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


def open_redo_panel(editor: str) -> Iterator[float]:
    """Open the editor's redo panel with a click on its header, unless it is open."""
    redo = region_of(editor, "HUD")
    if redo.height <= COLLAPSED_HEADERS * header_pixels():
        left, top, right, bottom = screen_box(redo)
        xdotool("mousemove", (left + right) // 2, (top + bottom) // 2, "click", 1)
        yield from redrawn(editor)
        if region_of(editor, "HUD").height <= COLLAPSED_HEADERS * header_pixels():
            raise RuntimeError(f"the redo panel of {last_operator().bl_idname} did not open")


def open_shot(shot: Shot, maximized: bool = True) -> Iterator[float]:
    """An empty file with the shot's scene, its editor in the largest area (maximized, unless
    not), the sidebar at SIDEBAR_WIDTH showing the shot's tab."""
    bpy.ops.wm.read_homefile(use_empty=True)
    yield EVENTS  # the timer's context has no window until the next tick
    shot.setup(bpy.context)
    # An undo step of its own, as a user's making of the scene would be: Ctrl+Z stops there.
    bpy.ops.ed.undo_push(message=f"Set up {shot.name}")
    area = max(window().screen.areas, key=lambda area: area.width * area.height)
    area.type = shot.editor
    area.spaces.active.show_region_ui = True
    if maximized:
        with bpy.context.temp_override(window=window(), area=area):
            bpy.ops.screen.screen_full_area()
    yield from redrawn(shot.editor)
    yield from widen_sidebar(shot.editor)
    yield from choose_tab(shot)
    if shot.select is not None:
        shot.select(bpy.context)
        yield from redrawn(shot.editor)


def copied_under(x: int, y: int, key: str, wait: float = 2 * PROBE_WAIT) -> Iterator[float]:
    """What ``key`` (a copy shortcut) copies with the mouse over (x, y): the Python command of an
    operator button (COMMAND_KEY), or a field's value (ctrl+c); "" over nothing."""
    window_manager = bpy.context.window_manager
    window_manager.clipboard = ""
    xdotool("mousemove", x, y)
    yield wait
    xdotool("key", key)
    yield wait
    return window_manager.clipboard


def find_buttons(editor: str, kind: str, wanted, count: int, x: int | None = None,
                 key: str = COMMAND_KEY) -> Iterator[float]:
    """Probe the region down a column (its middle unless ``x``) from its top until ``count``
    buttons are found whose copy (``key``: an operator's Python command, or with ctrl+c a field's
    value) ``wanted`` accepts: {copy: (x, y)} in the order they are drawn."""
    left, top, right, bottom = screen_box(region_of(editor, kind))
    x = (left + right) // 2 if x is None else x
    found = yield from _probe([(x, y) for y in range(top + PROBE_STEP // 2, bottom, PROBE_STEP)], wanted, count, key)
    if len(found) < count:
        raise RuntimeError(f"found {len(found)} of {count} buttons in the {editor}'s {kind}: {list(found)}")
    return found


def find_in_row(editor: str, kind: str, wanted, y: int, key: str = COMMAND_KEY) -> Iterator[float]:
    """Probe the region across at ``y`` from its left for the button whose copy (as find_buttons)
    ``wanted`` accepts: its (x, y)."""
    left, _, right, _ = screen_box(region_of(editor, kind))
    found = yield from _probe([(x, y) for x in range(left + PROBE_STEP // 2, right, PROBE_STEP)], wanted, 1, key)
    if not found:
        raise RuntimeError(f"no button found across the {editor}'s {kind} at y {y}")
    return next(iter(found.values()))


def _probe(places: list[tuple[int, int]], wanted, count: int, key: str) -> Iterator[float]:
    """The first ``count`` different copies ``wanted`` accepts at ``places``, in order: {copy: (x, y)};
    probed again at twice the wait if fewer are found, and then as many as there are."""
    for wait in (PROBE_WAIT, 2 * PROBE_WAIT):
        found: dict[str, tuple[int, int]] = {}
        for place in places:
            copy = yield from copied_under(*place, key, wait)
            if wanted(copy) and copy not in found:
                found[copy] = place
                if len(found) == count:
                    return found
    return found


def settled(check: Callable[[], bool]) -> Iterator[float]:
    """Wait until ``check()`` holds, as it does once Blender has handled the keys just sent:
    whether it did within SETTLE_TIMEOUT."""
    waited = 0.0
    while waited < SETTLE_TIMEOUT:
        yield SETTLE_STEP
        waited += SETTLE_STEP
        if check():
            return True
    return False


def columns(editor: str, kind: str) -> tuple[int, int]:
    """The x of the middle of a region's two halves: where a two-column row of buttons is probed."""
    left, _, right, _ = screen_box(region_of(editor, kind))
    return left + (right - left) // 4, left + 3 * (right - left) // 4


def click(x: int, y: int) -> Iterator[float]:
    xdotool("mousemove", x, y)
    yield EVENTS
    xdotool("click", 1)
    yield EVENTS


def type_into(x: int, y: int, text: str) -> Iterator[float]:
    """Type ``text`` into the number field at (x, y) as a user does: double-click it, select all,
    type, Return."""
    xdotool("mousemove", x, y)
    yield EVENTS
    xdotool("click", "--repeat", 2, "--delay", 80, 1)
    yield EVENTS
    xdotool("key", "ctrl+a", "type", text)
    xdotool("key", "Return")


def last_operator() -> bpy.types.Operator:
    return bpy.context.window_manager.operators[-1]


def capture(path: Path) -> None:
    """The whole X screen as a PNG."""
    subprocess.run(["import", "-window", "root", path], check=True)
