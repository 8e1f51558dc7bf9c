"""Run in a fresh interpreter by test_native_output.py: every interpolator's keys (a 3D path and
quaternions flipped the short way among them), meshes under moved FFD cages (shared, custom boxes,
Untouched and Falloff among them) and every other geometry type under one, saved, must evaluate
identically once KeyRig is uninstalled and the file is opened again, as must meshes and a point
cloud under moved wires; a mesh whose moved cage lost its rest positions stays exactly as it is.

Usage: python native_output_check.py KEYRIG_ZIP BLEND_PATH
"""

from __future__ import annotations

import sys

import bpy
import numpy as np

from installed import user_repository
from test_ffd_geometry import MAKERS, evaluated_points
from test_ffd_modifier import cloud, evaluated, mesh_object, move_cage, original
from test_interpolate import CASES, FRAMES, key_ball
from test_wire import ANCHORS, BEND, curve_object, move_points, select, sheet

MODULE = "bl_ext.user_default.keyrig"

SAMPLES = np.linspace(FRAMES[0] - 2, FRAMES[-1] + 2, 500)


def evaluations() -> dict[str, list[float]]:
    """Every F-curve of every object, evaluated by Blender (modifiers included)."""
    result = {}
    for action in bpy.data.actions:
        for layer_fcurves in _fcurves(action):
            for fcurve in layer_fcurves:
                key = f"{action.name}:{fcurve.data_path}[{fcurve.array_index}]"
                result[key] = [fcurve.evaluate(float(frame)) for frame in SAMPLES]
    return result


def _fcurves(action):
    # KeyRig's own compatibility layer is gone after uninstalling, so walk both layouts here.
    if "layers" in bpy.types.Action.bl_rna.properties:
        return [bag.fcurves for layer in action.layers for strip in layer.strips for bag in strip.channelbags]
    return [action.fcurves]


def main(zip_path: str, blend_path: str) -> None:
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
    keyrig = sys.modules[MODULE]
    for name, case in CASES.items():
        key_ball(keyrig, name)
        assert bpy.ops.keyrig.interpolate(scope="OBJECTS", **case) == {"FINISHED"}, name
    # A location group along its roving 3D path, and a quaternion rotation flipped the short way.
    flyer = key_ball(keyrig, "Flyer")
    keyrig.anim_data.insert_keys(flyer, "location", 1, FRAMES, np.sin(FRAMES))
    keyrig.anim_data.insert_keys(flyer, "rotation_quaternion", 0, FRAMES, np.cos(FRAMES / 4))
    for index in (1, 2, 3):
        keyrig.anim_data.insert_keys(flyer, "rotation_quaternion", index, FRAMES, np.sin(FRAMES / 4) / 3)
    assert bpy.ops.keyrig.interpolate(scope="OBJECTS", mode="CATMULL_ROM", path="CENTRIPETAL",
                                      path_timing="ROVE") == {"FINISHED"}
    done = keyrig.outcome.last().message
    assert "1 location group along the centripetal path" in done and "quaternion keys flipped first" in done, done
    written = evaluations()
    names = [f"Deformed {basis}" for basis in ("BERNSTEIN", "BSPLINE", "LINEAR")]
    for name in names:
        mesh_object(name, cloud())
        assert bpy.ops.keyrig.ffd_add(resolution=(3, 4, 5), basis=name.split()[1]) == {"FINISHED"}
        move_cage(bpy.context.active_object, seed=len(name))
    # One shared cage, moved and turned, fading out past a custom box; and a box leaving its
    # outside untouched.
    shared = [f"Shared {index}" for index in range(2)]
    for index, name in enumerate(shared):
        mesh_object(name, cloud()).location = (2.5 * index, 0.0, 0.0)
    for name in shared:
        bpy.data.objects[name].select_set(True)
    assert bpy.ops.keyrig.ffd_add(resolution=(3, 2, 3), shared=True, fit="CUSTOM", orientation="WORLD",
                                  box_origin=(-0.5, -1.5, 0.5), box_size=(3.0, 2.0, 0.6),
                                  box_rotation=(0.0, 0.2, 0.3), outside="FALLOFF", falloff=0.4) == {"FINISHED"}
    cage = bpy.context.active_object
    move_cage(cage, seed=2, scale=0.3)
    cage.location.x += 0.2
    cage.rotation_euler.z = 0.1
    mesh_object("Untouched", cloud())
    assert bpy.ops.keyrig.ffd_add(resolution=(2, 3, 2), fit="CUSTOM", box_origin=(-0.5, -1.0, 0.4),
                                  box_size=(1.0, 1.5, 0.5), outside="UNTOUCHED") == {"FINISHED"}
    move_cage(bpy.context.active_object, seed=3)
    names += shared + ["Untouched"]
    meshes = {name: evaluated(bpy.data.objects[name]) for name in names}
    # Every other geometry type this Blender has (Grease Pencil v3 from 4.3), under a moved cage.
    others = {}
    for kind, make in MAKERS.items():
        obj = make()
        assert bpy.ops.keyrig.ffd_add(resolution=(3, 3, 2)) == {"FINISHED"}, kind
        move_cage(bpy.context.active_object, seed=4, scale=0.2)
        others[obj.name] = evaluated_points(obj)
    mesh_object("Unusable Cage", cloud())
    assert bpy.ops.keyrig.ffd_add(resolution=(3, 3, 3)) == {"FINISHED"}
    cage = bpy.context.active_object
    move_cage(cage, seed=1)
    cage.data.attributes.remove(cage.data.attributes["keyrig_rest"])
    # Two wires blending on a sheet (a Bézier brow scaled, a closed lip), and one on a point cloud.
    wired = sheet("Wired")
    brow = curve_object("Brow", kind="BEZIER")
    lip = curve_object("Lip", cyclic=True, anchors=[(x * 0.5, y * 0.5 - 0.6, z) for x, y, z in ANCHORS])
    for curve, options in ((brow, {"radius": 0.8, "scale": 1.3}), (lip, {"radius": 0.5, "locality": 2.0})):
        select(wired, curve)
        assert bpy.ops.keyrig.wire_add(**options) == {"FINISHED"}
        move_points(curve, BEND)
    meshes["Wired"] = evaluated(wired)
    spread = MAKERS["POINTCLOUD"]()
    strand = curve_object("Strand", anchors=[(x * 0.3, y * 0.3, z) for x, y, z in ANCHORS])
    select(spread, strand)
    assert bpy.ops.keyrig.wire_add(radius=0.5) == {"FINISHED"}
    move_points(strand, BEND)
    others[f"{spread.name} (wire)"] = evaluated_points(spread)
    bpy.ops.wm.save_as_mainfile(filepath=blend_path)
    bpy.ops.extensions.package_uninstall(repo_directory=user_repository().directory, pkg_id="keyrig")
    assert MODULE not in bpy.context.preferences.addons and not hasattr(bpy.types, "KEYRIG_OT_interpolate")
    bpy.ops.wm.open_mainfile(filepath=blend_path)
    reopened = evaluations()
    assert reopened.keys() == written.keys() and len(written) == 2 * len(CASES) + 7, sorted(reopened)
    for key, values in written.items():
        assert reopened[key] == values, key
    for name, positions in meshes.items():
        again = evaluated(bpy.data.objects[name])
        assert (again == positions).all() and abs(again - original(bpy.data.objects[name])).max() > 1e-3, name
    for name, points in others.items():
        again = evaluated_points(bpy.data.objects[name.removesuffix(" (wire)")])
        assert again.tobytes() == points.tobytes(), name
    unusable = bpy.data.objects["Unusable Cage"]
    assert (evaluated(unusable) == original(unusable)).all()
    print(f"native output: {len(written)} F-curves, {len(meshes)} FFD and wire meshes and {len(others)} other "
          "deformed geometries evaluate identically without KeyRig")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
