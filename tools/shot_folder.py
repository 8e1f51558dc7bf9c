"""A folder of generated shot files, for the batch CLI's tests and benchmark (needs bpy, and
KeyRig enabled for the shot with an FFD).

    shots(root, count=20)   root/shots/seq010/sh0010.blend ..., and what they link to
    animation(path)         a file's keys, frame rate, ranges, markers and NLA strips, by name

The tree: ``root/shots/seqNNN/[alt/]shNNNN.blend`` (folders nested two and three deep), every third
shot linking the Crate from ``root/assets/props.blend`` and holding the image ``root/textures/wood.png``,
both by relative path; every fourth with its ball on an NLA strip; the fourth with a KeyRig FFD; every
other one compressed; and, with ``corrupt``, the last one cut in half.
"""

from __future__ import annotations

from pathlib import Path

import bpy
import numpy as np

FPS = 24
START = 1001


def _keys(obj: bpy.types.Object, data_path: str, index: int, frames: np.ndarray, values: np.ndarray) -> None:
    """Keys on one channel: the first through keyframe_insert (which makes the action, slot and
    F-curve each Blender's way), the rest in bulk."""
    obj.keyframe_insert(data_path, index=index, frame=float(frames[0]))
    fcurve = next(fcurve for fcurve in fcurves_of(obj.animation_data.action)
                  if fcurve.data_path == data_path and fcurve.array_index == max(index, 0))
    points = fcurve.keyframe_points
    points.add(len(frames) - 1)
    points.foreach_set("co", np.column_stack([frames, values]).astype(np.float32).ravel())
    fcurve.update()


def _animate(obj: bpy.types.Object, rng: np.random.Generator, keys: int, channels: int) -> None:
    """``keys`` keys over ``channels`` channels of location and rotation, on uneven sub-frames."""
    obj.animation_data_create()
    per_channel = max(2, keys // channels)
    for channel in range(channels):
        data_path, index = ("location", "rotation_euler")[channel // 3 % 2], channel % 3
        frames = START + np.cumsum(rng.uniform(0.5, 3.0, per_channel))
        values = rng.uniform(-2.0, 2.0, per_channel)
        if channel >= 6:  # past location and rotation: a custom property each
            data_path, index = f'["extra_{channel}"]', -1
            obj[f"extra_{channel}"] = 0.0
        _keys(obj, data_path, index, frames, values)


def _assets(root: Path) -> tuple[Path, Path]:
    texture = root / "textures" / "wood.png"
    texture.parent.mkdir(parents=True, exist_ok=True)
    image = bpy.data.images.new("wood", 4, 4)
    image.filepath_raw = str(texture)
    image.file_format = "PNG"
    image.save()
    bpy.data.images.remove(image)
    library = root / "assets" / "props.blend"
    library.parent.mkdir(parents=True, exist_ok=True)
    bpy.ops.wm.read_homefile(use_empty=True)
    crate = bpy.data.objects.new("Crate", bpy.data.meshes.new("Crate"))
    bpy.context.scene.collection.objects.link(crate)
    bpy.ops.wm.save_as_mainfile(filepath=str(library), compress=False)
    return library, texture


def _link(path: Path, library: Path, texture: Path) -> None:
    """The Crate linked from ``library`` and the image ``texture``, both by relative path
    (the file is saved first, so that Blender can make them relative to it)."""
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    with bpy.data.libraries.load(str(library), link=True, relative=True) as (_, linked):
        linked.objects = ["Crate"]
    bpy.context.scene.collection.objects.link(linked.objects[0])
    image = bpy.data.images.load(str(texture))
    image.filepath = bpy.path.relpath(str(texture))
    image.use_fake_user = True  # kept in the file with no material using it


def _on_strip(obj: bpy.types.Object) -> None:
    animation = obj.animation_data
    strip = animation.nla_tracks.new().strips.new("Take", START, animation.action)
    strip.scale = 1.5
    animation.action = None


def _with_ffd(rng: np.random.Generator) -> None:
    mesh = bpy.data.meshes.new("Blob")
    mesh.from_pydata(rng.uniform(-1.0, 1.0, (40, 3)).tolist(), [], [])
    blob = bpy.data.objects.new("Blob", mesh)
    bpy.context.scene.collection.objects.link(blob)
    bpy.context.view_layer.update()
    for other in bpy.context.selected_objects:
        other.select_set(False)
    blob.select_set(True)
    bpy.context.view_layer.objects.active = blob
    assert bpy.ops.keyrig.ffd_add(resolution=(3, 3, 3)) == {"FINISHED"}


def shots(root: Path, count: int = 20, keys: int = 60, channels: int = 6, corrupt: bool = True,
          seed: int = 0) -> list[Path]:
    """``count`` shot files under ``root/shots`` (see the module's docstring), each with about
    ``keys`` keys on ``channels`` channels; returns their paths, the corrupt one last."""
    rng = np.random.default_rng(seed)
    library, texture = _assets(root)
    paths = []
    for number in range(count):
        sequence = f"seq{10 * (number % 3 + 1):03d}"
        folder = root / "shots" / sequence / ("alt" if number % 5 == 4 else "")
        path = folder / f"sh{10 * (number + 1):04d}.blend"
        folder.mkdir(parents=True, exist_ok=True)
        bpy.ops.wm.read_homefile(use_empty=True)
        scene = bpy.context.scene
        scene.render.fps, scene.render.fps_base = FPS, 1.0
        scene.frame_start, scene.frame_end = START, START + 99
        scene.timeline_markers.new("Hit", frame=START + 9)
        ball = bpy.data.objects.new("Ball", None)
        scene.collection.objects.link(ball)
        _animate(ball, rng, keys, channels)
        if number % 3 == 2:
            _link(path, library, texture)
        if number % 4 == 1:
            _on_strip(ball)
        if number == 3:
            _with_ffd(rng)
        bpy.ops.wm.save_as_mainfile(filepath=str(path), compress=number % 2 == 1)
        paths.append(path)
    if corrupt and paths:
        data = paths[-1].read_bytes()
        paths[-1].write_bytes(data[:len(data) // 2])
    return paths


def fcurves_of(action: bpy.types.Action) -> list[bpy.types.FCurve]:
    """Every F-curve of ``action``, in every slot (Blender 4.4+ nests them in layers)."""
    if not hasattr(action, "layers"):
        return list(action.fcurves)
    return [fcurve for layer in action.layers for strip in layer.strips
            for channelbag in strip.channelbags for fcurve in channelbag.fcurves]


def animation(path: Path | None = None) -> dict:
    """The open file's (or, given ``path``, that file's) timing, by name: each local F-curve's keys
    (frame, value and both handles), the scene's rate and ranges, markers and NLA strips."""
    if path is not None:
        bpy.ops.wm.open_mainfile(filepath=str(path), use_scripts=False)
    scene = bpy.context.scene
    found: dict = {
        "fps": (scene.render.fps, scene.render.fps_base),
        "range": (scene.frame_start, scene.frame_end, scene.frame_preview_start, scene.frame_preview_end),
        "markers": sorted((marker.name, marker.frame) for marker in scene.timeline_markers),
        "strips": sorted((obj.name, strip.name, strip.frame_start, strip.frame_end, strip.scale)
                         for obj in scene.objects if obj.animation_data
                         for track in obj.animation_data.nla_tracks for strip in track.strips),
    }
    for action in bpy.data.actions:
        if action.library is not None:
            continue
        for fcurve in fcurves_of(action):
            points = fcurve.keyframe_points
            rows = np.empty((len(points), 6), dtype=np.float32)
            for column, name in enumerate(("co", "handle_left", "handle_right")):
                values = np.empty(2 * len(points), dtype=np.float32)
                points.foreach_get(name, values)
                rows[:, 2 * column:2 * column + 2] = values.reshape(-1, 2)
            found[(action.name, fcurve.data_path, fcurve.array_index)] = rows
    return found


def same(one: dict, other: dict) -> list[str]:
    """What differs between two ``animation`` results ([] when nothing does, key by key, exactly)."""
    differences = [f"{name} only in one" for name in set(one) ^ set(other)]
    for name in set(one) & set(other):
        a, b = one[name], other[name]
        equal = np.array_equal(a, b) if isinstance(a, np.ndarray) else a == b
        if not equal:
            differences.append(f"{name}: {a!r} != {b!r}" if not isinstance(a, np.ndarray) else f"{name} keys differ")
    return sorted(differences)
