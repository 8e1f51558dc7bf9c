"""What the last KeyRig key tool did, for scripts: ``bpy.ops`` returns only ``{'FINISHED'}``.

The batch CLI (``pipeline``) reads it after each operator it runs::

    bpy.ops.keyrig.retime_fps(scope="SCENE", fps_from=24, fps_to=25)
    outcome.last().deviation        # the largest deviation measured, or None
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Outcome:
    """One finished run of a key tool."""

    #: The operator, e.g. "keyrig.retime_fps".
    operator: str
    #: Its report, as the status bar shows it.
    message: str
    #: The largest deviation from the exact retimed motion it measured (None: not measured).
    deviation: float | None = None
    #: ``(curve_label, reason)`` for every F-curve in scope it left alone.
    skipped: list[tuple[str, str]] = field(default_factory=list)


_last: Outcome | None = None


def record(result: Outcome | None) -> None:
    global _last
    _last = result


def last() -> Outcome | None:
    """The outcome of the last key tool that finished in this session (None before any)."""
    return _last


def clear() -> None:
    record(None)
