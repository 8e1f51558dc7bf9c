"""The FFD operators: add a live Bernstein lattice to meshes, and reset, re-resolve, apply, bake
and remove it.

A lattice's size is its *resolution*, control points per axis, as Blender's own Lattice counts
them; the core counts degrees, one less.  ``divisions``, the degrees scripts once passed, is still
taken (and said to be deprecated) until scripts have moved on.

Every operator finds its work first and checks all of it (the objects, their modes, libraries,
cages and meshes) before it changes anything, so a refusal leaves the file as it was. They act on
the object named by ``target`` (for scripts) or, when that is empty, on the selected objects; a
selected cage stands for the object it deforms.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import bpy
import numpy as np
from bpy.props import (
    BoolProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntVectorProperty,
    StringProperty,
)

from . import ffd_geometry, ffd_nodes, ffd_rig, preset_library
from .deform_operators import (
    Refusal,
    ReportingOperator,
    ShapeKeyOptions,
    check_data_editable,
    check_editable,
    keep_targets_active,
    own_data,
    plural,
    selected,
    write_shape_key,
)
from .core import ffd, presets

BASES = (
    ("BERNSTEIN", "Bernstein", "Sederberg–Parry: one Bernstein polynomial per axis, of the axis' "
     "degree; smooth and global, every control point moves the whole mesh"),
    ("BSPLINE", "B-Spline", "Uniform cubic B-spline per axis: smooth (C2) and local, each control "
     "point moves only its neighbourhood (Bernstein below 4 points on an axis)"),
    ("LINEAR", "Linear", "Trilinear between neighbouring control points: local, with creases"),
)
ORIENTATIONS = (
    ("LOCAL", "Local Axes", "Fit the cage along the object's own axes (a shared cage: the active "
     "object's); a custom box is in that object's space"),
    ("WORLD", "World Axes", "Fit the cage along the world axes (sheared in the object's space "
     "when it is rotated and non-uniformly scaled); a custom box is in world space"),
)
FITS = (
    ("BOUNDS", "Bounds", "Fit the box around the vertices, with the padding"),
    ("CUSTOM", "Custom Box", "The box given by its origin corner, size and rotation, in the space "
     "Fit Along names"),
)
OUTSIDE = (
    ("CLAMP", "Clamp", "Outside the cage, hold the deformation of the cage's boundary (as Blender's "
     "Lattice does)"),
    ("EXTRAPOLATE", "Extrapolate", "Outside the cage, continue the Bernstein polynomials "
     "(B-spline and linear always clamp)"),
    ("UNTOUCHED", "Untouched", "Leave points outside the cage where they are"),
    ("FALLOFF", "Falloff", "Fade the deformation out smoothly over the Falloff distance outside the "
     "cage"),
)

#: The most control points per axis (the core's highest degree, plus one).
MAX_RESOLUTION = ffd.MAX_DEGREE + 1
#: The most a script may ask for, the old Divisions' 64 in points: a larger resolution is refused
#: with a reason, where a property's hard maximum at MAX_RESOLUTION would clamp it without a word.
_MAX_ASKED = 65
#: What an operator called with the deprecated ``divisions`` adds to its report.
DIVISIONS_DEPRECATED = "divisions is deprecated: pass resolution, control points per axis"
#: Above this many control points the modifier costs more than Blender's own Lattice (measured:
#: benchmarks/bench_ffd.py); the operator says so.
COSTLY_POINTS = 6**3
#: The farthest a cage may reach from the object's origin: Geometry Nodes computes in single
#: precision, and its sums of squares overflow past about 1e19 (measured: NaN from there).
MAX_COORDINATE = 1e15
#: A flat selection gets this fraction of its largest extent as thickness (1e-3 for a point).
_MIN_THICKNESS = 0.01


def _degrees(resolution: Iterable[int]) -> tuple[int, int, int]:
    """The core's degrees per axis for ``resolution``, control points per axis: one less each."""
    points = tuple(int(item) for item in resolution)
    if max(points) > MAX_RESOLUTION:
        raise Refusal(
            f"Resolution {points} is refused: at most {MAX_RESOLUTION} control points per axis. The "
            f"modifier's cost grows with the control points: {MAX_RESOLUTION ** 3} at {MAX_RESOLUTION}³ "
            "already evaluate about 10× slower than Blender's Lattice"
        )
    return tuple(count - 1 for count in points)


def _resolution(more: str = "") -> IntVectorProperty:
    """A ``resolution`` property: control points per axis, 3×3×3 unless given; ``more`` ends its
    tooltip."""
    return IntVectorProperty(
        name="Resolution", size=3, default=(3, 3, 3), min=1, max=_MAX_ASKED, soft_max=MAX_RESOLUTION,
        description="Control points per axis (u, v, w), as Blender's Lattice counts them: 2 is "
        f"trilinear, 3 quadratic, 4 cubic; 1 gives a single layer on that axis. At most {MAX_RESOLUTION}"
        + more,
    )


#: The box's properties, with the short labels a sidebar has room for ("Box Rotation X" has not).
BOX_FIELDS = (("box_origin", "Origin"), ("box_size", "Size"), ("box_rotation", "Rotation"))


def box_values(options) -> tuple:
    """(box_origin, box_size, box_rotation) of an operator or settings, as plain tuples."""
    return tuple(tuple(getattr(options, name)) for name, _ in BOX_FIELDS)


def draw_box_fields(layout: bpy.types.UILayout, options) -> None:
    for name, text in BOX_FIELDS:
        layout.prop(options, name, text=text)


def _box_origin(space: str) -> FloatVectorProperty:
    return FloatVectorProperty(name="Box Origin", size=3, subtype="TRANSLATION",
                               description=f"The box's lower corner P0, {space}")


def _box_size() -> FloatVectorProperty:
    # No hard minimum: a zero or negative size from a script is refused with a reason.
    return FloatVectorProperty(name="Box Size", size=3, default=(2.0, 2.0, 2.0), soft_min=0.0,
                               subtype="XYZ_LENGTH", description="The box's edge lengths along its own axes (each > 0)")


def _box_rotation() -> FloatVectorProperty:
    return FloatVectorProperty(name="Box Rotation", size=3, subtype="EULER",
                               description="The box's rotation about its origin corner, XYZ Euler")


class LatticeProperties:
    """The options of a new FFD, shared by ``keyrig.ffd_add`` and the panel's settings."""

    resolution: _resolution()
    basis: EnumProperty(name="Basis", items=BASES, default="BERNSTEIN",
                        description="The basis functions along each axis")
    orientation: EnumProperty(name="Fit Along", items=ORIENTATIONS, default="LOCAL",
                              description="The axes the cage is fitted along")
    padding: FloatProperty(
        name="Padding", default=0.05, min=0.0, soft_max=1.0, subtype="FACTOR",
        description="Room around the mesh on each side, as a fraction of its size along each axis",
    )
    fit: EnumProperty(name="Fit", items=FITS, default="BOUNDS", description="How the box is chosen")
    box_origin: _box_origin("in the space Fit Along names")
    box_size: _box_size()
    box_rotation: _box_rotation()
    outside: EnumProperty(name="Outside", items=OUTSIDE, default="CLAMP",
                          description="How points outside the cage deform")
    # No hard minimum: a negative distance from a script is refused with a reason, not clamped.
    falloff: FloatProperty(
        name="Falloff", default=0.5, soft_min=0.0, soft_max=10.0, subtype="DISTANCE",
        description="With Outside set to Falloff: the distance beyond the cage, in the cage's space, "
        "over which the deformation fades out smoothly",
    )


def _vertex_group() -> StringProperty:
    """A ``vertex_group`` property: the FFD modifier's Mask, as Add FFD and the panel set it."""
    return StringProperty(name="Vertex Group",
                          description="Deform only by this vertex group's weights (empty: all vertices)")


def _draw_vertex_group(layout: bpy.types.UILayout, operator: bpy.types.Operator,
                       obj: bpy.types.Object | None) -> None:
    """The operator's ``vertex_group``, searched among the groups of ``obj`` (a cage stands for
    the object it deforms)."""
    targets = [] if obj is None else ffd_rig.targets_of_cage(obj)
    if targets:
        obj = targets[0][0]
    if obj is not None and obj.type == "MESH":
        layout.prop_search(operator, "vertex_group", obj, "vertex_groups")
    else:
        layout.prop(operator, "vertex_group")


PRESETS = preset_library.Family(
    "ffd", "FFD", settings="keyrig_ffd", keys=("resolution", "basis", "orientation", "padding", "outside"),
    # Presets saved before FFD sizes were control points hold divisions, degrees per axis.
    renamed=(presets.Renamed("divisions", "resolution", offset=1),),
)


def _positions(obj: bpy.types.Object) -> np.ndarray:
    """The points a cage is fitted around (ffd_geometry.points), refused when the FFD cannot
    deform the object, it has none, or one is not finite."""
    reason = ffd_geometry.problem(obj)
    if reason is not None:
        raise Refusal(reason)
    positions = ffd_geometry.points(obj)
    word, one = ("vertices", "vertex") if obj.type == "MESH" else ("points", "point")
    if not len(positions):
        raise Refusal(f"'{obj.name}' has no {word}: there is nothing to fit a cage to")
    bad = np.flatnonzero(~np.isfinite(positions).all(axis=1))
    if len(bad):
        raise Refusal(f"'{obj.name}' has {len(bad)} {word} at non-finite positions ({one} {bad[0]} is at "
                      f"{tuple(positions[bad[0]])}): fix them first")
    return positions


def _vertices(obj: bpy.types.Object) -> np.ndarray:
    """A target's vertices, refused when its space cannot hold a cage (a zero scale)."""
    positions = _positions(obj)
    if ffd_rig.zero_scale(obj):
        raise Refusal(f"'{obj.name}' has a zero scale on some axis (its own or a parent's), where "
                      "Blender cannot map a cage into its space: give it a scale first")
    return positions


def _fitted(positions: np.ndarray, degrees: tuple[int, int, int], basis: str, padding: float,
            orientation: np.ndarray | None, label: str) -> ffd.Lattice:
    """The box around positions (along the rows of orientation); a flat set gets a thickness of
    1% of its size."""
    extent = float(np.ptp(positions, axis=0).max())
    thickness = _MIN_THICKNESS * extent if extent > 0 else 1e-3
    try:
        return ffd.fit_lattice(positions, degrees, basis, padding, orientation, min_thickness=thickness)
    except ValueError as error:  # a padding so large the box overflows
        raise Refusal(f"No cage fits {label}: {error}") from None


def custom_box(box: tuple, degrees: tuple[int, int, int], basis: str) -> ffd.Lattice:
    """The lattice of a custom box (box_origin, box_size, box_rotation), refused in the user's
    words when it is flat, inverted or not finite."""
    try:
        return ffd.box_lattice(*box, degrees, basis)
    except ValueError as error:
        raise Refusal(f"The custom box cannot be used: {error}") from None


def into(matrix: np.ndarray, lattice: ffd.Lattice) -> ffd.Lattice:
    """`lattice` taken through the 4×4 `matrix` (its frame P0 ↦ M·P0, S ↦ M·S, ...)."""
    return ffd.Lattice(matrix[:3, :3] @ lattice.origin + matrix[:3, 3], lattice.axes @ matrix[:3, :3].T,
                       lattice.degrees, lattice.basis)


def _check_reach(lattice: ffd.Lattice, label: str) -> None:
    reach = float(np.abs(lattice.rest_points()).max())
    if not reach <= MAX_COORDINATE:
        raise Refusal(f"The cage around {label} would reach {reach:.3g}, beyond "
                      f"±{MAX_COORDINATE:.0e}: the modifier computes in single precision, which "
                      "overflows there; scale the mesh down (or pad it less) first")


def fit(obj: bpy.types.Object, degrees: tuple[int, int, int], basis: str, padding: float,
        orientation: str, box: tuple | None = None) -> ffd.Lattice:
    """The lattice of `obj`'s own cage, in its local space: around its vertices, fitted along
    its own axes or the world's, or the custom `box` (box_origin, box_size, box_rotation) in its
    space or the world's."""
    positions = _vertices(obj)
    transform = np.array(obj.matrix_world, dtype=np.float64)
    if box is not None:
        lattice = custom_box(box, degrees, basis)
        if orientation == "WORLD":
            lattice = into(np.linalg.inv(transform), lattice)
    elif orientation == "WORLD":
        world = positions @ transform[:3, :3].T + transform[:3, 3]
        lattice = into(np.linalg.inv(transform), _fitted(world, degrees, basis, padding, None, f"'{obj.name}'"))
    else:
        lattice = _fitted(positions, degrees, basis, padding, None, f"'{obj.name}'")
    _check_reach(lattice, f"'{obj.name}'")
    return lattice


def _rotation_of(matrix: np.ndarray) -> np.ndarray:
    """The nearest rotation to a 3×3 matrix's linear part (its polar factor, a mirror undone)."""
    u, _, vt = np.linalg.svd(matrix[:3, :3])
    rotation = u @ vt
    if np.linalg.det(rotation) < 0:
        rotation = u @ np.diag([1.0, 1.0, -1.0]) @ vt
    return rotation


def fit_shared(objects: list[bpy.types.Object], active: bpy.types.Object, degrees: tuple[int, int, int],
               basis: str, padding: float, orientation: str,
               box: tuple | None = None) -> tuple[np.ndarray, ffd.Lattice]:
    """(the shared cage object's world matrix, its lattice in the cage's space) for one cage over
    `objects`: the box around all their vertices in world space, along the world axes or the
    `active` object's rotation, or the custom box in the active object's space or the world's. The
    cage object sits at the box's centre, turned as the box is, so moving, turning or scaling it
    does so about the box's centre."""
    space = np.array(active.matrix_world, dtype=np.float64) if orientation == "LOCAL" else np.eye(4)
    vertices = [(_vertices(obj), np.array(obj.matrix_world)) for obj in objects]  # each target checked
    if box is not None:
        lattice = into(space, custom_box(box, degrees, basis))
        rotation = _rotation_of(lattice.axes.T)
    else:
        world = np.concatenate([positions @ matrix[:3, :3].T + matrix[:3, 3] for positions, matrix in vertices])
        rotation = _rotation_of(space)
        names = ", ".join(f"'{obj.name}'" for obj in objects[:3]) + (", ..." if len(objects) > 3 else "")
        lattice = _fitted(world, degrees, basis, padding, rotation.T, names)
    matrix = np.eye(4)
    matrix[:3, :3] = rotation
    matrix[:3, 3] = lattice.origin + lattice.axes.sum(axis=0) / 2
    local = into(np.linalg.inv(matrix), lattice)
    _check_reach(local, "the selection")
    return matrix, local


def draw_resolution(layout: bpy.types.UILayout, data, name: str, text: str) -> None:
    """A (u, v, w) property as one row of three fields under a split label, as Blender draws a
    vector's components in a narrow sidebar (a column of three wastes the height)."""
    split = layout.split(factor=0.4, align=True)
    split.use_property_split = False  # inherited, it would stack the three fields again
    split.alignment = "RIGHT"
    split.label(text=text)
    split.row(align=True).prop(data, name, text="")


def new_targets(context: bpy.types.Context, target: str) -> tuple[list[bpy.types.Object], list[bpy.types.Object]]:
    """(candidates, deformable) for Add FFD: the named or selected objects but cages (a selected
    cage is there because its FFD was just added), and those of them the FFD can deform."""
    objects = selected(context, target)
    deformable = [obj for obj in objects if ffd_geometry.problem(obj) is None]
    if not deformable:
        return objects, []
    used = ffd_rig.cages()
    return [obj for obj in objects if obj not in used], [obj for obj in deformable if obj not in used]


def rigs(context: bpy.types.Context, target: str, modifier: str = "", whole_cages: bool = False) -> list[ffd_rig.Rig]:
    """The FFD rigs an operator acts on: the named or selected objects' KeyRig FFD modifiers, a
    cage standing for its targets; with `whole_cages`, every FFD on the cages of those (an
    operator that changes a shared cage changes it for all). Refuses when there is none."""
    found: list[ffd_rig.Rig] = []
    objects = selected(context, target)
    pairs = [pair for obj in objects for pair in ffd_rig.ffds_of(obj, modifier)]
    if whole_cages:
        cages = {ffd_rig.cage_of(item) for _, item in pairs} - {None}
        pairs += [pair for cage in cages for pair in ffd_rig.targets_of_cage(cage)]
    for owner, item in pairs:
        if all(rig.modifier != item for rig in found):
            try:
                found.append(ffd_rig.Rig.of(owner, item))
            except ValueError as error:
                raise Refusal(f"The KeyRig FFD of '{owner.name}' cannot be used: {error}") from None
    if not found:
        names = ", ".join(f"'{obj.name}'" for obj in objects) or "nothing is selected"
        raise Refusal(f"No KeyRig FFD to work on ({names}): select an object with a KeyRig FFD "
                      "modifier, or its cage")
    return found


class _ResolutionOperator(ReportingOperator):
    """An FFD operator sized by ``resolution``, which also takes ``divisions``, its deprecated name
    in degrees, from scripts written before it."""

    divisions: IntVectorProperty(
        name="Divisions (Deprecated)", size=3, default=(2, 2, 2), min=0, max=_MAX_ASKED - 1,
        options={"HIDDEN", "SKIP_SAVE"},
        description="Deprecated: degrees per axis, each the resolution less 1. Pass resolution, "
        "control points per axis, instead",
    )

    def execute(self, context: bpy.types.Context) -> set[str]:
        notes = self.take_divisions()
        return {"CANCELLED"} if notes is None else self.run_and_report(context, notes)

    def take_divisions(self) -> list[str] | None:
        """Move a script's ``divisions`` into ``resolution`` (one more point per axis than each
        degree) and unset it, so the redo panel shows and re-runs the resolution.  Returns the
        report's notes, or None (having reported why) when both were given."""
        properties = self.properties
        if not properties.is_property_set("divisions"):
            return []
        if properties.is_property_set("resolution"):
            self.report({"ERROR"}, "Pass resolution (control points per axis) or the deprecated divisions "
                        "(degrees), not both; nothing was changed")
            return None
        self.resolution = [degree + 1 for degree in self.divisions]
        properties.property_unset("divisions")
        return [DIVISIONS_DEPRECATED]


class KEYRIG_OT_ffd_add(LatticeProperties, preset_library.PresetOperator, _ResolutionOperator, bpy.types.Operator):
    """Add a live Bernstein lattice (free-form deformation) to the selected objects: a cage of
    control points (one for all of them, or one each) and a Geometry Nodes modifier that works
    without KeyRig"""

    bl_idname = "keyrig.ffd_add"
    bl_label = "Add FFD"
    preset_family = PRESETS

    strength: FloatProperty(name="Strength", default=1.0, min=0.0, max=1.0, subtype="FACTOR",
                            description="How much of the deformation to apply")
    vertex_group: _vertex_group()
    shared: BoolProperty(
        name="Shared Cage", options={"SKIP_SAVE"},
        description="One cage around all the selected objects, in world space, each with its own FFD "
        "modifier on it (from the panel or menu: on when several are selected)")

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        layout.use_property_split = True
        draw_lattice_options(layout, self)
        layout.prop(self, "strength")
        layout.prop(self, "shared")
        _draw_vertex_group(layout, self, context.active_object)  # the new cage is active

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        if not self.properties.is_property_set("shared"):
            self.shared = len(new_targets(context, self.target)[1]) > 1
        return self.execute(context)

    def execute(self, context: bpy.types.Context) -> set[str]:
        # A script's divisions are its explicit resolution, which the preset must not replace.
        notes = self.take_divisions()
        if notes is None or not self.apply_preset():
            return {"CANCELLED"}
        return self.run_and_report(context, notes)

    def check_options(self) -> tuple | None:
        """Refuse options no cage can have; the custom box (or None when fitting to bounds)."""
        for name in ("padding", "strength", "falloff"):
            if not math.isfinite(getattr(self, name)):
                raise Refusal(f"{name.capitalize()} must be a finite number, got {getattr(self, name)}")
        if self.falloff < 0:
            raise Refusal(f"Falloff must be a distance >= 0, got {self.falloff:g}")
        if self.outside == "FALLOFF" and self.falloff == 0:
            raise Refusal("Falloff must be > 0 to fade the deformation out (Outside: Untouched leaves "
                          "points outside the cage alone)")
        return box_values(self) if self.fit == "CUSTOM" else None

    def run(self, context: bpy.types.Context) -> str:
        degrees = _degrees(self.resolution)
        box = self.check_options()
        targets, meshes = new_targets(context, self.target)
        if not targets:
            raise Refusal("Select a mesh object to add an FFD to")
        if not meshes:
            raise Refusal(ffd_geometry.problem(targets[0]))
        for obj in meshes:
            check_editable(obj)
            if self.vertex_group and self.vertex_group not in obj.vertex_groups:
                raise Refusal(f"'{obj.name}' has no vertex group '{self.vertex_group}'")
        if self.shared:
            scene = context.scene
            elsewhere = [obj for obj in meshes if scene.objects.get(obj.name) != obj]
            if elsewhere:
                raise Refusal(f"'{elsewhere[0].name}' is not in the scene '{scene.name}': a shared cage "
                              "deforms objects of one scene")
            active = context.active_object if context.active_object in meshes else meshes[-1]
            placement, lattice = fit_shared(meshes, active, degrees, self.basis, self.padding,
                                            self.orientation, box)
            plans = [(obj, lattice) for obj in meshes]
        else:
            plans = [(obj, fit(obj, degrees, self.basis, self.padding, self.orientation, box))
                     for obj in meshes]
        # Before any group is reused: FFDs on a broken group move to a sound one (notes say which).
        notes = ffd_rig.repair_trees()
        if self.shared:
            cages = [ffd_rig.add_shared_cage(context, active, lattice, placement)] * len(plans)
        else:
            cages = [ffd_rig.add_cage(context, obj, lattice) for obj, lattice in plans]
        for (obj, lattice), cage in zip(plans, cages):
            modifier = ffd_rig.add_modifier(obj, lattice, cage, self.strength, self.outside,
                                            self.falloff, self.vertex_group)
            index = list(obj.modifiers).index(modifier)
            if index + 1 < len(obj.modifiers):
                notes.append(f"on '{obj.name}' it goes before '{obj.modifiers[index + 1].name}', so it deforms "
                             "the mesh itself, not what that modifier makes of it")
        for obj in context.view_layer.objects:
            obj.select_set(False)
        for cage in cages:
            cage.select_set(True)
        context.view_layer.objects.active = cage = cages[-1]
        label = ffd_rig.lattice_label(plans[0][1])
        skipped = len(targets) - len(meshes)
        if skipped:
            notes.append(f"skipped {plural(skipped, 'object')} the FFD cannot deform")
        points = int(np.prod([degree + 1 for degree in degrees]))
        if points > COSTLY_POINTS:
            notes.append(f"{points} control points evaluate slower than Blender's own Lattice")
        if self.shared:
            where = f"{plural(len(plans), 'object')} on the shared cage '{cage.name}'"
        elif len(plans) == 1:
            where = f"'{plans[0][0].name}' (cage '{cage.name}')"
        else:
            where = plural(len(plans), "object")
        return f"Added a {label} FFD to {where}" + "".join(f"; {note}" for note in notes)


def draw_lattice_options(layout: bpy.types.UILayout, options) -> None:
    """The options of a new lattice (Add FFD's redo panel, the panel's New FFD): the box's
    fields only for a custom box, the falloff only where it is used."""
    draw_resolution(layout, options, "resolution", "Resolution")
    layout.prop(options, "basis")
    layout.prop(options, "fit")
    layout.prop(options, "orientation")
    if options.fit == "CUSTOM":
        draw_box_fields(layout, options)
    else:
        layout.prop(options, "padding")
    layout.prop(options, "outside")
    if options.outside == "FALLOFF":
        layout.prop(options, "falloff")


class KEYRIG_OT_ffd_reset(ReportingOperator, bpy.types.Operator):
    """Move every control point of the cage back to its rest position"""

    bl_idname = "keyrig.ffd_reset"
    bl_label = "Reset Cage"

    def run(self, context: bpy.types.Context) -> str:
        work = rigs(context, self.target)
        for rig in work:
            _check_cage(rig)
            if rig.cage.data.shape_keys is not None:
                raise Refusal(f"Cage '{rig.cage.name}' has shape keys, which would put its points "
                              "back: reset or remove them in its Shape Keys instead")
        cages = list({rig.cage.name: rig.cage for rig in work}.values())
        for cage in cages:
            if cage.mode == "EDIT":
                _reset_edit_mesh(cage)
            else:
                ffd_geometry.write_positions(cage.data, ffd_rig.cage_points(cage)[1])
        return f"Reset {plural(len(cages), 'cage')} to rest"


class KEYRIG_OT_ffd_vertex_group(ReportingOperator, bpy.types.Operator):
    """Deform only by a vertex group's weights, or every vertex: the FFD modifier's Mask input"""

    bl_idname = "keyrig.ffd_vertex_group"
    bl_label = "Set FFD Vertex Group"

    vertex_group: _vertex_group()

    def draw(self, context: bpy.types.Context) -> None:
        self.layout.use_property_split = True
        _draw_vertex_group(self.layout, self, bpy.data.objects.get(self.target) or context.active_object)

    def run(self, context: bpy.types.Context) -> str:
        work = rigs(context, self.target)
        for rig in work:
            check_editable(rig.obj)
            if self.vertex_group and self.vertex_group not in rig.obj.vertex_groups:
                raise Refusal(f"'{rig.obj.name}' has no vertex group '{self.vertex_group}'")
        for rig in work:
            ffd_rig.set_vertex_group(rig.modifier, self.vertex_group)
            rig.obj.update_tag()
        names = ", ".join(f"'{rig.obj.name}'" for rig in work)
        if self.vertex_group:
            return f"The FFD of {names} deforms by the weights of vertex group '{self.vertex_group}'"
        return f"The FFD of {names} deforms every vertex"


def _check_cage(rig: ffd_rig.Rig) -> None:
    problem = rig.cage_problem()
    if problem is not None:
        raise Refusal(f"The FFD of '{rig.obj.name}' cannot be used: {problem}")


def _reset_edit_mesh(cage: bpy.types.Object) -> None:
    import bmesh  # only here: Edit Mode data lives in a BMesh

    mesh = bmesh.from_edit_mesh(cage.data)
    layer = mesh.verts.layers.float_vector.get(ffd_nodes.REST_ATTRIBUTE)
    for vertex in mesh.verts:
        vertex.co = vertex[layer]
    bmesh.update_edit_mesh(cage.data)


def start_at_current_size(operator: bpy.types.Operator, context: bpy.types.Context) -> list[ffd_rig.Rig]:
    """The rigs ``keyrig.ffd_set_resolution`` will change, its ``resolution`` set to the first
    one's current control points unless the caller gave a resolution (or the deprecated
    divisions); empty if there is none (execute then says why)."""
    try:
        work = rigs(context, operator.target, whole_cages=True)
    except Refusal:
        return []
    properties = operator.properties
    # A value Blender brings back from the last run is a ghost, not set (is_property_set's
    # default): the dialog starts at this rig's size, not at the size the last one was given.
    if not (properties.is_property_set("resolution") or properties.is_property_set("divisions")):
        operator.resolution = [degree + 1 for degree in work[0].lattice.degrees]
    return work


class KEYRIG_OT_ffd_set_resolution(_ResolutionOperator, bpy.types.Operator):
    """Change the cage's number of control points, keeping the deformation: exactly, by Bernstein
    degree elevation, when no axis gets fewer points; otherwise by a least-squares refit"""

    bl_idname = "keyrig.ffd_set_resolution"
    bl_label = "Set FFD Resolution"

    resolution: _resolution("; adding points to a Bernstein cage keeps its deformation exactly")

    def draw(self, context: bpy.types.Context) -> None:
        self.layout.use_property_split = True
        draw_resolution(self.layout, self, "resolution", "Resolution")

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        work = start_at_current_size(self, context)
        if not work:
            return self.execute(context)
        where = f"'{work[0].obj.name}'" if len(work) == 1 else plural(len(work), "object")
        return context.window_manager.invoke_props_dialog(
            self, title=f"Set the FFD Resolution of {where}", confirm_text="Set Resolution")

    def run(self, context: bpy.types.Context) -> str:
        degrees = _degrees(self.resolution)
        work = rigs(context, self.target, whole_cages=True)
        plans = []
        for rig in work:
            _check_cage(rig)
            check_editable(rig.cage)
            points_problem = rig.points_problem()
            if points_problem is not None:
                raise Refusal(f"The FFD of '{rig.obj.name}' cannot be refitted: {points_problem}")
            if rig.cage.data.shape_keys is not None or len(rig.cage.modifiers):
                raise Refusal(f"Cage '{rig.cage.name}' has shape keys or modifiers (hooks), which "
                              "a new set of control points would lose")
            old_points = points = ffd_rig.control_points(rig)
            exact = rig.lattice.basis == "BERNSTEIN" and all(
                new >= old for new, old in zip(degrees, rig.lattice.degrees))
            if exact:
                lattice = rig.lattice
                for axis, degree in enumerate(degrees):
                    lattice, points = ffd.elevate(lattice, points, axis, degree - lattice.degrees[axis])
            else:
                lattice = ffd.Lattice(rig.lattice.origin, rig.lattice.axes, degrees, rig.lattice.basis)
                points = ffd.refit(rig.lattice, points, degrees)
            plans.append((rig, old_points, lattice, points, exact))
        deviations = []
        for rig, old_points, lattice, points, exact in plans:
            if not exact:
                deviations.append(_refit_deviation(rig, old_points, lattice, points))
            old_mesh = rig.cage.data
            rig.cage.data = ffd_rig.new_cage_mesh(old_mesh.name, lattice, points)
            if old_mesh.users == 0:
                bpy.data.meshes.remove(old_mesh)
            ffd_rig.switch_tree(rig.modifier, lattice)
        label = ffd_rig.lattice_label(plans[0][2])
        where = f"'{work[0].obj.name}'" if len(work) == 1 else plural(len(work), "object")
        if not deviations:
            return f"Set the FFD of {where} to {label} by exact degree elevation"
        worst = max(deviations)
        self.report({"WARNING"}, f"Fewer control points (or a B-spline or linear basis) can only "
                    f"approximate the old deformation: the mesh moved by up to {worst:.4g}")
        return f"Set the FFD of {where} to {label} by a least-squares refit"


class KEYRIG_OT_ffd_set_box(ReportingOperator, bpy.types.Operator):
    """Move and resize the FFD's box, in the cage's space: the rest cage is fitted to the new box
    and every control point keeps its displacement from rest"""

    bl_idname = "keyrig.ffd_set_box"
    bl_label = "Set FFD Box"

    box_origin: _box_origin("in the cage object's space")
    box_size: _box_size()
    box_rotation: _box_rotation()

    def draw(self, context: bpy.types.Context) -> None:
        self.layout.use_property_split = True
        draw_box_fields(self.layout, self)

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        try:
            work = rigs(context, self.target, whole_cages=True)
        except Refusal:
            return self.execute(context)
        box = ffd.box_of(work[0].lattice)
        if box is not None:
            for (name, _), value in zip(BOX_FIELDS, box):
                if not self.properties.is_property_set(name):
                    setattr(self, name, value.tolist())
        return context.window_manager.invoke_props_dialog(
            self, title=f"Set the Box of '{work[0].cage.name if work[0].cage else work[0].obj.name}'",
            confirm_text="Set Box")

    def run(self, context: bpy.types.Context) -> str:
        work = rigs(context, self.target, whole_cages=True)
        box = box_values(self)
        plans = {}
        for rig in work:
            _check_cage(rig)
            check_editable(rig.cage)
            if rig.cage.data.shape_keys is not None:
                raise Refusal(f"Cage '{rig.cage.name}' has shape keys, whose points would stay in the old "
                              "box: remove them first")
            problem = rig.points_problem()
            if problem is not None:
                raise Refusal(f"The FFD of '{rig.obj.name}' cannot be moved: {problem}")
            lattice = custom_box(box, rig.lattice.degrees, rig.lattice.basis)
            _check_reach(lattice, f"'{rig.obj.name}'")
            if rig.cage.name not in plans:
                positions, rest = ffd_rig.cage_points(rig.cage)
                plans[rig.cage.name] = (rig.cage, lattice, lattice.rest_points() + (positions - rest))
        for cage, lattice, points in plans.values():
            ffd_rig.set_rest(cage.data, lattice, points)
        for rig in work:
            ffd_rig.set_frame(rig.modifier, plans[rig.cage.name][1])
            rig.obj.update_tag()
        names = ", ".join(f"'{name}'" for name in plans)
        return f"Moved the box of {names} ({plural(len(work), 'object')}), keeping its control points' moves"


def _refit_deviation(rig: ffd_rig.Rig, old_points: np.ndarray, lattice: ffd.Lattice,
                     points: np.ndarray) -> float:
    """How far the refit moves the target's points (at most 100,000 of them, evenly picked)."""
    positions = ffd_geometry.points(rig.obj)
    positions = positions[np.isfinite(positions).all(axis=1)]  # a vertex at NaN has no deviation
    positions = positions[:: max(1, len(positions) // 100_000)]
    before = ffd.deform(rig.lattice, old_points, positions)
    after = ffd.deform(lattice, points, positions)
    return float(np.abs(after - before).max()) if len(positions) else 0.0


class _BakeOperator(ReportingOperator):
    def baked(self, context: bpy.types.Context, shape_key: bool) -> list[tuple[ffd_rig.Rig, np.ndarray]]:
        """Each rig with its target's points as the FFD alone deforms them, all read before
        anything is written; for a new shape key (meshes only) or to apply."""
        work = rigs(context, self.target)
        counts = {}
        for rig in work:
            check_data_editable(rig.obj)
            problem = ffd_geometry.apply_problem(rig.obj)
            if problem is None and shape_key and rig.obj.type != "MESH":
                problem = f"a {ffd_geometry.kind(rig.obj)} ('{rig.obj.name}') has no shape keys: use Apply instead"
            if problem is not None:
                raise Refusal(problem)
            if rig.cage is None:
                raise Refusal(f"The FFD of '{rig.obj.name}' has no cage, so there is no deformation "
                              "to bake: use Remove instead")
            _check_cage(rig)
            for problem in (rig.tree_problem(), rig.points_problem(), rig.space_problem()):
                if problem is not None:
                    raise Refusal(f"The FFD of '{rig.obj.name}' cannot be baked: {problem}")
            counts[rig.obj.name] = len(_positions(rig.obj))  # a vertex at NaN would be baked into a new key
            if not shape_key and getattr(rig.obj.data, "shape_keys", None) is not None:
                raise Refusal(f"'{rig.obj.name}' has shape keys, which applying would flatten: use "
                              "Bake to Shape Key instead")
        results = []
        for rig in work:
            with ffd_rig.only_modifier(rig.obj, rig.modifier):
                positions = ffd_geometry.evaluated_points(context, rig.obj)
            if len(positions) != counts[rig.obj.name]:
                raise Refusal(f"'{rig.obj.name}' evaluates to a different number of points")
            results.append((rig, positions))
        return results

class KEYRIG_OT_ffd_apply(_BakeOperator, bpy.types.Operator):
    """Bake the FFD's deformation into the mesh (or Curves or point cloud), then remove the
    modifier and its cage"""

    bl_idname = "keyrig.ffd_apply"
    bl_label = "Apply FFD"

    def run(self, context: bpy.types.Context) -> str:
        results = self.baked(context, shape_key=False)
        notes = ""
        for rig, positions in results:
            notes += own_data(rig.obj)
            ffd_geometry.write_positions(rig.obj.data, positions)
            ffd_rig.remove_rig(rig)
        keep_targets_active(context, [rig.obj for rig, _ in results])
        names = ", ".join(f"'{rig.obj.name}'" for rig, _ in results)
        return f"Applied the FFD to {names}{notes}"


class KEYRIG_OT_ffd_bake_shape_key(ShapeKeyOptions, _BakeOperator, bpy.types.Operator):
    """Bake the FFD's deformation into a new shape key (on the basis shape)"""

    bl_idname = "keyrig.ffd_bake_shape_key"
    bl_label = "Bake FFD to Shape Key"

    name: StringProperty(name="Name", default="KeyRig FFD", description="The new shape key's name")

    def run(self, context: bpy.types.Context) -> str:
        self.check_name()
        results = self.baked(context, shape_key=True)
        notes = ""
        for rig, positions in results:
            notes += write_shape_key(rig.obj, self.name, positions, self.keep_modifier)
            if not self.keep_modifier:
                ffd_rig.remove_rig(rig)
        if not self.keep_modifier:
            keep_targets_active(context, [rig.obj for rig, _ in results])
        names = ", ".join(f"'{rig.obj.name}'" for rig, _ in results)
        return f"Baked the FFD of {names} to the shape key '{self.name}'{notes}"


class KEYRIG_OT_ffd_remove(ReportingOperator, bpy.types.Operator):
    """Remove the FFD modifier and its cage, leaving the mesh as it is without them"""

    bl_idname = "keyrig.ffd_remove"
    bl_label = "Remove FFD"

    keep_cage: BoolProperty(name="Keep Cage", default=False,
                            description="Keep the cage object (to reuse its shape)")

    def run(self, context: bpy.types.Context) -> str:
        work = rigs(context, self.target)
        for rig in work:
            check_editable(rig.obj)
        removed = [ffd_rig.remove_rig(rig, self.keep_cage) for rig in work]
        keep_targets_active(context, [rig.obj for rig in work])
        cages = [name for name in removed if name]
        names = ", ".join(f"'{rig.obj.name}'" for rig in work)
        return f"Removed the FFD from {names}" + (f" and its cage {', '.join(cages)}" if cages else "")


CLASSES = (
    KEYRIG_OT_ffd_add,
    KEYRIG_OT_ffd_reset,
    KEYRIG_OT_ffd_vertex_group,
    KEYRIG_OT_ffd_set_resolution,
    KEYRIG_OT_ffd_set_box,
    KEYRIG_OT_ffd_apply,
    KEYRIG_OT_ffd_bake_shape_key,
    KEYRIG_OT_ffd_remove,
)
register, unregister = bpy.utils.register_classes_factory(CLASSES)
