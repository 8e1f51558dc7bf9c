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

Then the trials of ``trials.TRIALS`` (what a user did, clicked and checked step by step), their
pictures in OUT_DIR/trials/, with a shortcut bound for the session's own use: it finds buttons by
the Python command they run.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
import traceback
import warnings
from collections.abc import Iterator
from pathlib import Path

import bpy
import numpy as np

# Blender's --python does not put the script's folder on sys.path.
sys.path.insert(0, str(Path(__file__).resolve().parent))
from driving import (  # noqa: E402 (needs the path above, as the two below)
    COPY_COMMAND, capture, editor_area, open_redo_panel, open_shot, redrawn, region_of, remove_draw_handlers,
    screen_box, window, xdotool,
)
from shots import SHOTS, Shot  # noqa: E402
from trials import TRIALS  # noqa: E402

#: Pixels kept below the lowest thing drawn when empty rows are cut off a picture's bottom.
MARGIN = 8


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
    remove_draw_handlers()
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
    trials = out / "trials"
    trials.mkdir(exist_ok=True)
    try:
        for trial in TRIALS:
            start = time.monotonic()
            yield from trial(trials)
            print(f"keyrig-gui: {trial.__name__} passed in {time.monotonic() - start:.0f} s")
    finally:
        keymap.keymap_items.remove(copy_command)
    print("keyrig-gui: done")
    yield 0.1
    yield from quit_blender()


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
