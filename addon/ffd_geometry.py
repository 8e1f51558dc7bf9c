"""What the FFD can deform, per object type, and how its points go in and out: the one place that
knows the geometry types and how they differ between Blender versions.

The FFD is a Geometry Nodes modifier, so it deforms whatever Geometry Nodes can: meshes, Curves
(hair), point clouds, legacy Curve and Text objects (Blender hands the modifier their evaluated
curves or mesh) and Grease Pencil from Blender 4.3 (v3). It moves points only, so each type is
fitted by its own points, read in bulk:

- mesh, Curves, point cloud: the ``position`` attribute;
- legacy Curve: each spline's control points, and a Bézier spline's handles;
- Text: its evaluated bounds (a text has no points of its own);
- Grease Pencil: every drawing's ``position`` attribute (in its layer's space, which Geometry
  Nodes deforms in).

Apply writes the evaluated points back, which only types whose original data holds exactly the
points the modifier moves can take (mesh, Curves, point cloud); Bake to Shape Key is for meshes.
"""

from __future__ import annotations

import bpy
import numpy as np

#: Types whose points the modifier moves, by object type.
DEFORMABLE = ("MESH", "CURVES", "POINTCLOUD", "CURVE", "FONT", "GREASEPENCIL")
#: Types whose original data is the points the modifier moves, so Apply can write them back.
APPLICABLE = ("MESH", "CURVES", "POINTCLOUD")

_NAMES = {"MESH": "mesh", "CURVES": "Curves object", "POINTCLOUD": "point cloud", "CURVE": "curve",
          "FONT": "text", "GREASEPENCIL": "Grease Pencil", "GPENCIL": "Grease Pencil (legacy)",
          "SURFACE": "surface"}


def kind(obj: bpy.types.Object) -> str:
    """The object's type in the user's words: "mesh", "point cloud", "text", ..."""
    return _NAMES.get(obj.type, obj.type.lower().replace("_", " "))


def problem(obj: bpy.types.Object) -> str | None:
    """Why the FFD cannot deform `obj` on this Blender, or None when it can."""
    if obj.type in DEFORMABLE:
        return None
    if obj.type == "GPENCIL":
        return (f"'{obj.name}' is a legacy Grease Pencil, which Geometry Nodes cannot deform in Blender "
                f"{bpy.app.version_string} (Blender 4.3 and later convert it to the new Grease Pencil, which it can)")
    if obj.type == "SURFACE":
        return f"'{obj.name}' is a surface, which Blender {bpy.app.version_string} cannot give a Geometry Nodes modifier"
    return (f"'{obj.name}' is a {kind(obj)}, which has no points to deform: the FFD deforms meshes, "
            "curves, text, point clouds and Grease Pencil")


def read_vectors(collection, attribute: str, count: int, width: int = 3) -> np.ndarray:
    """`count` vectors of `width` floats from a collection's `attribute`, (count, width) float64,
    in one ``foreach_get``."""
    values = np.empty(count * width, dtype=np.float32)
    if count:
        collection.foreach_get(attribute, values)
    return values.reshape(count, width).astype(np.float64)


def positions(data) -> np.ndarray:
    """An attribute-based geometry's (mesh, Curves, point cloud, drawing) point positions, (N, 3)
    float64, through the position attribute (the fast path: a mesh's ``vertices.foreach_get('co')``
    costs ~60× more at a million vertices). A mesh without vertices has no position attribute."""
    attribute = data.attributes.get("position")
    if attribute is None:
        return np.empty((0, 3))
    return read_vectors(attribute.data, "vector", len(attribute.data))


def write_positions(data, points: np.ndarray) -> None:
    """Write an attribute-based geometry's point positions, (N, 3), through its position
    attribute, and tell Blender they changed."""
    data.attributes["position"].data.foreach_set("vector", np.asarray(points, np.float32).ravel())
    if isinstance(data, bpy.types.Mesh):
        data.update()
    else:
        data.update_tag()


def drawings(grease_pencil) -> list:
    """Every drawing of a Grease Pencil's layers (a frame may reference another's drawing)."""
    found = {}
    for layer in grease_pencil.layers:
        for frame in layer.frames:
            drawing = getattr(frame, "drawing", None)
            if drawing is not None and hasattr(drawing, "attributes"):
                found[drawing.as_pointer()] = drawing
    return list(found.values())


def points(obj: bpy.types.Object) -> np.ndarray:
    """The points a cage is fitted around, (N, 3) in the object's space (see the module's text)."""
    data = obj.data
    if obj.type in APPLICABLE:
        return positions(data)
    if obj.type == "CURVE":
        parts = []
        for spline in data.splines:
            if spline.type == "BEZIER":
                count = len(spline.bezier_points)
                parts += [read_vectors(spline.bezier_points, name, count)
                          for name in ("co", "handle_left", "handle_right")]
            else:
                parts.append(read_vectors(spline.points, "co", len(spline.points), 4)[:, :3])
        return np.concatenate(parts) if parts else np.empty((0, 3))
    if obj.type == "FONT":
        return np.array(obj.bound_box, dtype=np.float64) if data.body else np.empty((0, 3))
    if obj.type == "GREASEPENCIL":
        parts = [positions(drawing) for drawing in drawings(data)]
        return np.concatenate(parts) if parts else np.empty((0, 3))
    raise ValueError(f"obj must be one of the types the FFD deforms, got {obj.type}")


def apply_problem(obj: bpy.types.Object) -> str | None:
    """Why Apply cannot bake the FFD into `obj`'s own data, or None when it can."""
    if obj.type in APPLICABLE:
        return None
    if obj.type == "GREASEPENCIL":
        return (f"Blender evaluates a Grease Pencil's modifiers on its current frame only, so applying would "
                f"bake one frame of '{obj.name}' and leave the others")
    return (f"Blender cannot apply a Geometry Nodes modifier to a {kind(obj)} ('{obj.name}') without "
            "converting it: convert it to a mesh (Object ▸ Convert) to keep the deformed shape")


def evaluated_points(context: bpy.types.Context, obj: bpy.types.Object) -> np.ndarray:
    """An applicable object's points as evaluated now."""
    return positions(obj.evaluated_get(context.evaluated_depsgraph_get()).data)
