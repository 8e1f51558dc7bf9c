"""Long key operations show progress: Blender's progress cursor and a status-bar line."""

from __future__ import annotations

import bpy
import numpy as np
import pytest


class Recorder:
    """Stands in for the window manager and the workspace, recording what progress shows."""

    def __init__(self) -> None:
        self.calls: list[tuple] = []

    def progress_begin(self, low, high):
        self.calls.append(("begin", low, high))

    def progress_update(self, value):
        self.calls.append(("update", value))

    def progress_end(self):
        self.calls.append(("end",))

    def status_text_set(self, text):
        self.calls.append(("status", text))


def keyed(keyrig, curves: int, keys: int) -> bpy.types.Object:
    holder = bpy.data.objects.new("Shot", None)
    bpy.context.scene.collection.objects.link(holder)
    frames = np.arange(1.0, keys + 1.0)
    for index in range(curves):
        holder[f"c{index}"] = 0.0
        keyrig.anim_data.insert_keys(holder, f'["c{index}"]', -1, frames, np.sin(frames + index))
    bpy.context.view_layer.update()
    holder.select_set(True)
    bpy.context.view_layer.objects.active = holder
    return holder


def recorded(keyrig, monkeypatch, threshold: int | None) -> Recorder:
    """Progress shown from now on goes to a Recorder; ``threshold`` replaces PROGRESS_KEYS."""
    recorder = Recorder()
    real = keyrig.progress.shown
    context = type("Context", (), {"window_manager": recorder, "workspace": recorder})()
    monkeypatch.setattr(keyrig.progress, "shown", lambda _, text, keys, steps: real(context, text, keys, steps))
    if threshold is not None:
        monkeypatch.setattr(keyrig.progress, "PROGRESS_KEYS", threshold)
    return recorder


@pytest.mark.parametrize("operator, options", [
    ("interpolate", {"mode": "NATURAL"}),
    ("retime_scale", {"factor": 2.0, "pivot": 1.0}),
])
def test_a_long_operation_shows_progress_and_clears_it(keyrig, scene, monkeypatch, operator, options) -> None:
    keyed(keyrig, 3, 50)
    recorder = recorded(keyrig, monkeypatch, 100)
    assert getattr(bpy.ops.keyrig, operator)(scope="OBJECTS", **options) == {"FINISHED"}
    kinds = [call[0] for call in recorder.calls]
    assert kinds[:2] == ["begin", "status"] and kinds[-2:] == ["end", "status"]
    assert recorder.calls[-1] == ("status", None)
    (text,) = [call[1] for call in recorder.calls[:2] if call[0] == "status"]
    assert "150 keys on 3 F-curves" in text and text.startswith("KeyRig: ")
    updates = [call[1] for call in recorder.calls if call[0] == "update"]
    assert updates and updates == sorted(updates) and updates[-1] <= recorder.calls[0][2]


def test_a_small_operation_shows_nothing(keyrig, scene, monkeypatch) -> None:
    keyed(keyrig, 3, 50)
    recorder = recorded(keyrig, monkeypatch, None)
    assert bpy.ops.keyrig.interpolate(scope="OBJECTS", mode="NATURAL") == {"FINISHED"}
    assert recorder.calls == []


def test_progress_is_cleared_when_the_operation_is_refused(keyrig, scene, monkeypatch) -> None:
    holder = keyed(keyrig, 2, 50)
    # A key out of order: the plan is refused after progress began.
    _, fcurves, _ = keyrig.anim_data.assigned_action(holder)
    fcurves[1].keyframe_points[10].co.x = 3.0
    recorder = recorded(keyrig, monkeypatch, 10)
    with pytest.raises(RuntimeError, match="frames must be strictly increasing"):
        bpy.ops.keyrig.interpolate(scope="OBJECTS", mode="NATURAL")
    assert recorder.calls[-2:] == [("end",), ("status", None)]
