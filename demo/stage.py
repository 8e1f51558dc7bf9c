"""A photo stage for the demo's Cycles renders: a seamless backdrop (a floor curving up into a
wall, so no horizon shows), key, fill and rim area lights, a soft world, a camera, clay materials,
and the render settings (CPU, OpenImageDenoise)."""

from __future__ import annotations

from pathlib import Path

import bpy
import numpy as np

#: The render size and samples: enough for a clean picture once denoised (a few seconds a frame).
SIZE = (1280, 720)
SAMPLES = 48


def _use_nodes(data) -> None:
    """Give a new material or world its node tree: from 5.0 it has one already, and `use_nodes`
    is deprecated."""
    if data.node_tree is None:
        data.use_nodes = True


def material(name: str, color: tuple[float, float, float], roughness: float = 0.45) -> bpy.types.Material:
    """A Principled BSDF material of one colour."""
    found = bpy.data.materials.new(name)
    _use_nodes(found)
    shader = found.node_tree.nodes["Principled BSDF"]
    shader.inputs["Base Color"].default_value = (*color, 1.0)
    shader.inputs["Roughness"].default_value = roughness
    found.diffuse_color = (*color, 1.0)
    return found


def give(obj: bpy.types.Object, found: bpy.types.Material) -> bpy.types.Object:
    obj.data.materials.append(found)
    return obj


def _area(scene: bpy.types.Scene, name: str, location, rotation, energy: float, size: float) -> None:
    light = bpy.data.lights.new(name, "AREA")
    light.energy, light.size = energy, size
    holder = bpy.data.objects.new(name, light)
    holder.location, holder.rotation_euler = location, np.radians(rotation)
    scene.collection.objects.link(holder)


def _backdrop(height: float, radius: float = 5.0, wall: float = 7.0) -> bpy.types.Mesh:
    """A floor at `height` from y = −30 to y = wall, curving up (a quarter circle of `radius`)
    into a wall 25 high, 80 wide, smooth-shaded."""
    arc = np.linspace(0.0, np.pi / 2, 16)
    profile = np.concatenate([
        [[-30.0, 0.0]],
        np.stack([wall - radius + radius * np.sin(arc), radius - radius * np.cos(arc)], axis=1),
        [[wall, 25.0]],
    ])
    vertices = [(x, y, height + z) for x in (-40.0, 40.0) for y, z in profile]
    count = len(profile)
    faces = [(i, i + 1, count + i + 1, count + i) for i in range(count - 1)]
    mesh = bpy.data.meshes.new("Backdrop")
    mesh.from_pydata(vertices, [], faces)
    for polygon in mesh.polygons:
        polygon.use_smooth = True
    return mesh


def set_stage(scene: bpy.types.Scene, camera_location, camera_rotation, lens: float = 45.0,
              floor_height: float = 0.0) -> None:
    """Floor, lights, world and camera around the origin, looking along +y."""
    backdrop = bpy.data.objects.new("Backdrop", _backdrop(floor_height))
    scene.collection.objects.link(backdrop)
    give(backdrop, material("Backdrop", (0.42, 0.43, 0.45), roughness=0.8))
    _area(scene, "Key", (-4.0, -5.0, 6.0), (50.0, 0.0, -35.0), 900.0, 4.0)
    _area(scene, "Fill", (6.0, -4.0, 3.0), (70.0, 0.0, 55.0), 250.0, 6.0)
    _area(scene, "Rim", (0.0, 6.0, 5.0), (-60.0, 0.0, 180.0), 300.0, 3.0)
    world = bpy.data.worlds.new(scene.name)
    _use_nodes(world)
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.18, 0.19, 0.21, 1.0)
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.6
    scene.world = world
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location, camera.rotation_euler = camera_location, np.radians(camera_rotation)
    camera.data.lens = lens
    scene.camera = camera


def render(scene: bpy.types.Scene, path: Path) -> Path:
    """Cycles on the CPU at SIZE, SAMPLES samples, denoised with OpenImageDenoise."""
    scene.render.engine = "CYCLES"
    cycles = scene.cycles
    cycles.device = "CPU"
    cycles.samples = SAMPLES
    cycles.use_adaptive_sampling = True
    cycles.use_denoising = True
    cycles.denoiser = "OPENIMAGEDENOISE"
    scene.render.resolution_x, scene.render.resolution_y = SIZE
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True, scene=scene.name)
    return path
