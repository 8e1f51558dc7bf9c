"""Progress for the key tools' long runs: Blender's progress cursor and a status-bar line.

An operation on many keys (a whole shot, a rig's every channel) takes long enough to look hung;
Blender's own long operators turn the cursor into a progress counter
(``window_manager.progress_begin/update/end``) and say what they do in the status bar.  Small
operations show nothing: the cursor would only flicker.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager

import bpy

#: Operations on at least this many keys show progress (KeyRig moves about a million keys a second).
PROGRESS_KEYS = 300_000


@contextmanager
def shown(context: bpy.types.Context, text: str, keys: int, steps: int) -> Iterator[Callable[[int], None]]:
    """While the block runs on ``keys`` keys, show ``text`` in the status bar and a progress cursor
    of ``steps`` steps; yields ``update(step)``.  Below PROGRESS_KEYS nothing is shown."""
    window_manager = context.window_manager
    if keys < PROGRESS_KEYS or window_manager is None:
        yield lambda step: None
        return
    workspace = getattr(context, "workspace", None)
    window_manager.progress_begin(0, steps)
    if workspace is not None:
        workspace.status_text_set(text)
    try:
        yield window_manager.progress_update
    finally:
        window_manager.progress_end()
        if workspace is not None:
            workspace.status_text_set(None)
