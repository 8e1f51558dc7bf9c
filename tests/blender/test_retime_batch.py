"""The retimes' pass over many curves at once against retiming them one by one, byte for byte.

Two objects are keyed identically (test_interpolate_batch.keyed: random curves of mixed lengths,
handle types, interpolations and easings), a few curves given what keeps them out of the pass (a
modifier, an Elastic key); one object is retimed as the operator does it, the other with the pass
switched off, and every attribute of every key must match, as must the report.
"""

from __future__ import annotations

import bpy
import pytest

from test_interpolate import snapshot
from test_interpolate_batch import keyed, only

RETIMES = {
    "pins": ("retime_pins", {"pins": [{"name": "", "old": 1.0, "new": 1.0}, {"name": "", "old": 30.0, "new": 41.0},
                                      {"name": "", "old": 200.0, "new": 230.0}]}),
    "pins_unmeasured": ("retime_pins", {"measure": False, "pins": [{"name": "", "old": 1.0, "new": 1.0},
                                                                   {"name": "", "old": 60.0, "new": 50.0}]}),
    "fps": ("retime_fps", {"fps_from": 24.0, "fps_to": 25.0}),
    "scale": ("retime_scale", {"factor": 1.5, "pivot": 10.0}),
}


def prepared(keyrig, name: str) -> bpy.types.Object:
    holder = keyed(keyrig, name, seed=11, selections=False)
    _, fcurves, _ = keyrig.anim_data.assigned_action(holder)
    fcurves[5].modifiers.new("NOISE")
    fcurves[7].keyframe_points[2].interpolation = "ELASTIC"
    return holder


@pytest.mark.parametrize("retime", RETIMES.values(), ids=RETIMES.keys())
def test_retiming_together_writes_what_retiming_one_by_one_writes(keyrig, scene, run, monkeypatch, retime) -> None:
    operator, options = retime
    together, alone = prepared(keyrig, "Together"), prepared(keyrig, "Alone")
    untouched = snapshot(keyrig, together)
    assert untouched == snapshot(keyrig, alone)
    planned = []
    real = keyrig.retime._RetimeOperator._plan_together

    def spy(self, work, curves, *rest):
        left = real(self, work, curves, *rest)
        planned.append(len(work.together))
        return left

    monkeypatch.setattr(keyrig.retime._RetimeOperator, "_plan_together", spy)
    only(together)
    result, report = run(operator, scope="OBJECTS", **options)
    assert result == {"FINISHED"}
    # Every curve of two keys or more but the two kept out went together.
    assert planned == [sum(1 for count in (len(f.keyframe_points) for f in
                                           keyrig.anim_data.assigned_action(together)[1]) if count) - 2]
    monkeypatch.setattr(keyrig.retime._RetimeOperator, "_plan_together",
                        lambda self, work, curves, *rest: list(curves.fcurves))
    only(alone)
    assert run(operator, scope="OBJECTS", **options) == (result, report)
    written, expected = snapshot(keyrig, together), snapshot(keyrig, alone)
    for path in expected:
        for name in expected[path]:
            assert written[path][name] == expected[path][name], (path, name)
    assert written != untouched
