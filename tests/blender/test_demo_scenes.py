"""The demo's FFD character scene, built as `make demo` builds it (without its render): one shared
cage over the character's five objects, squashed by the bone at the keyed frame, at rest before."""

from __future__ import annotations

import sys
from pathlib import Path

import bpy
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "demo"))

from ffd_character import SQUASH_FRAME, build_character_scene  # noqa: E402 (needs the path above)


def heights(obj: bpy.types.Object) -> np.ndarray:
    mesh = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    points = np.array([obj.matrix_world @ vertex.co for vertex in mesh.vertices])
    return points[:, 2]


def test_the_character_is_squashed_through_one_shared_cage_by_its_bone(keyrig, scene) -> None:
    character = build_character_scene(keyrig)
    bpy.context.window.scene = character
    squashed = [obj for obj in character.objects if obj.name.startswith("Squashed")]
    assert len(squashed) == 5
    cages = {keyrig.ffd_rig.cage_of(keyrig.ffd_rig.find_modifier(obj)) for obj in squashed}
    assert len(cages) == 1 and len(keyrig.ffd_rig.targets_of_cage(cages.pop())) == 5
    rest = {obj.name.split(" ", 1)[1]: obj for obj in character.objects if obj.name.startswith("Rest")}
    character.frame_set(1)
    for obj in squashed:  # sorted: the subdivision after the FFD may number its vertices otherwise
        twin = rest[obj.name.split(" ", 1)[1]]
        np.testing.assert_allclose(np.sort(heights(obj)), np.sort(heights(twin)), rtol=0, atol=1e-4)
    character.frame_set(SQUASH_FRAME)
    hat = bpy.data.objects["Squashed Hat"]
    assert heights(hat).max() < 0.8 * heights(rest["Hat"]).max()
    body = bpy.data.objects["Squashed Body"]
    assert heights(body).min() > -0.02  # the feet stay on the floor, within 2 cm (a Bernstein cage is global)


def test_the_wire_face_raises_its_brow_and_smiles_through_two_wires(keyrig, scene) -> None:
    from wire_face import PLACES, build_wire_scene

    faces = build_wire_scene(keyrig)
    bpy.context.window.scene = faces
    wired, rest = bpy.data.objects["Wired Head"], bpy.data.objects["Rest Head"]
    (modifier,) = keyrig.wire_rig.wire_modifiers(wired)
    assert [binding.curve.name for binding in keyrig.wire_rig.bindings(modifier)] == ["Brow Wire", "Lip Wire"]

    def points(obj):
        mesh = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
        return np.array([obj.matrix_world @ vertex.co for vertex in mesh.vertices])

    moved, still = points(wired), points(rest) + (PLACES["Wired"] - PLACES["Rest"], 0.0, 0.0)
    assert moved[:, 2].max() > still[:, 2].max() - 1e-4  # nothing sinks out of the top
    front = [points[points[:, 1] < -0.4] for points in (moved, still)]
    assert front[0][:, 2].mean() > front[1][:, 2].mean() + 0.002  # the brow and the mouth corners go up
    # The back of the head is beyond both wires. Compared as sets of points: before 4.5 the
    # subdivision under the wire numbers its vertices otherwise than the rest head's.
    back = [points[points[:, 1] > 0.0] for points in (moved, still)]
    back = [points[np.lexsort(np.round(points, 4).T[::-1])] for points in back]
    np.testing.assert_allclose(back[0], back[1], atol=1e-5)
