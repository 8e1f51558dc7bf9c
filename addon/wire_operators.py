"""The wire operators: bind a curve as a wire to the selected objects, and reset, apply, bake and
remove wires.

Add Wire takes the curve by name (``curve``) or from the selection: the active object when it is a
curve, else the one curve selected; the other selected objects are the targets. Each target gets a
"KeyRig Wire" modifier (or its existing one gains a wire) and the curve a rest object
(``wire_rig``). The other operators act on the object named by ``target`` or the selected ones,
on their KeyRig Wire modifier (``modifier``: by name, else the active or first), and on one wire
(``wire``: its number) or all of them (0). As with the FFD, each does all of its work or none, in
one undo step, and leaves the target active.
"""

from __future__ import annotations

import math

import bpy
import numpy as np
from bpy.props import FloatProperty, IntProperty, StringProperty

from . import ffd_geometry, ffd_rig, wire_nodes, wire_rig
from .deform_operators import (
    Refusal,
    ReportingOperator,
    ShapeKeyOptions,
    check_data_editable,
    check_editable,
    keep_targets_active,
    object_named,
    own_data,
    plural,
    selected,
    write_shape_key,
)

#: Object types that can drive a wire: legacy curves and Curves (hair).
DRIVERS = ("CURVE", "CURVES")
#: The default radius, as a share of the curve's largest dimension, when Add Wire is invoked.
_RADIUS_SHARE = 0.3


def _curve(context: bpy.types.Context, name: str) -> bpy.types.Object:
    """The wire's curve: named, or the active object when it is a curve, or the one selected curve."""
    if name:
        curve = object_named(name)
    else:
        active = getattr(context, "active_object", None)
        curves = [obj for obj in getattr(context, "selected_objects", None) or () if obj.type in DRIVERS]
        if active is not None and active.type in DRIVERS:
            curve = active
        elif len(curves) == 1:
            curve = curves[0]
        else:
            raise Refusal("Choose the wire's curve: select it with the objects to deform (make it active), "
                          "or pass curve=NAME" if not curves else
                          f"{len(curves)} curves are selected: make the wire's curve the active object")
    if curve.type not in DRIVERS:
        raise Refusal(f"'{curve.name}' is a {ffd_geometry.kind(curve)}, not a curve: a wire is driven by "
                      "a curve object")
    if curve in wire_rig.rests():
        raise Refusal(f"'{curve.name}' is a wire's rest shape, not a curve")
    return curve


def _finite(value: float, name: str, low: float | None = None) -> None:
    if not math.isfinite(value) or (low is not None and value <= low):
        wanted = f"greater than {low:g}" if low is not None else "a finite number"
        raise Refusal(f"{name} must be {wanted}, got {value}")


def check_polyline(curve: bpy.types.Object, mesh: bpy.types.Mesh) -> None:
    """Refuse a curve whose evaluated polyline cannot make a wire: a curve with a surface (Bevel,
    Extrude), whose evaluated geometry holds that surface too, or fewer than 2 points."""
    data = curve.data
    if curve.type == "CURVE" and (data.bevel_depth > 0 or data.extrude > 0
                                  or (data.bevel_mode == "OBJECT" and data.bevel_object is not None)):
        reason = ("it has a Bevel or Extrude, so Blender evaluates it to a surface (clear them in its "
                  "Object Data properties, Geometry)")
    elif len(mesh.vertices) < 2 or not len(mesh.edges):
        reason = f"it has {plural(len(mesh.vertices), 'point')}; a wire needs a curve of at least 2 points"
    elif not np.isfinite(wire_rig.polyline_points(mesh)).all():
        reason = "some of its points are not at finite positions: fix them first"
    else:
        return
    raise Refusal(f"'{curve.name}' cannot be a wire: {reason}")


class _WireSettings:
    # Not remembered: Add Wire starts at a share of each new curve's size.
    radius: FloatProperty(
        name="Radius", default=1.0, min=0.0, soft_min=0.001, subtype="DISTANCE", unit="LENGTH",
        options={"SKIP_SAVE"},
        description="How far from the wire points are moved, in world units: the falloff "
        "(1 − x²)² reaches 0 there",
    )
    scale: FloatProperty(name="Scale", default=1.0, soft_min=0.0, soft_max=4.0,
                         description="Scale points about the wire, by the falloff (1: none)")
    rotation: FloatProperty(name="Rotation", default=1.0, min=0.0, max=1.0, subtype="FACTOR",
                            description="How much points turn with the wire's bends")


class KEYRIG_OT_wire_add(_WireSettings, ReportingOperator, bpy.types.Operator):
    """Bind a curve as a wire deformer to the selected objects: moving, editing, keying, hooking or
    parenting the curve deforms them, through a Geometry Nodes modifier that works without KeyRig"""

    bl_idname = "keyrig.wire_add"
    bl_label = "Add Wire"

    curve: StringProperty(name="Curve", options={"SKIP_SAVE"},
                          description="The wire's curve object, by name; empty: the active object when it "
                          "is a curve, else the selected curve")
    locality: FloatProperty(
        name="Locality", default=1.0, min=0.0, soft_max=10.0,
        description="How wires meeting on an object share a point: each wire's displacement "
        "weighs as its length to this power (0: an even average)",
    )
    vertex_group: StringProperty(name="Vertex Group", options={"SKIP_SAVE"},
                                 description="Deform only by this vertex group's weights (empty: all vertices)")

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[str]:
        if not self.properties.is_property_set("radius"):
            try:
                size = max(_curve(context, self.curve).dimensions)
            except Refusal:
                size = 0.0
            if size > 0:
                self.radius = _RADIUS_SHARE * size
        return self.execute(context)

    def draw(self, context: bpy.types.Context) -> None:
        layout = self.layout
        layout.use_property_split = True
        layout.prop_search(self, "curve", context.scene, "objects", icon="CURVE_DATA")
        for name in ("radius", "scale", "rotation", "locality"):
            layout.prop(self, name)
        active = context.active_object
        if active is not None and active.type == "MESH":
            layout.prop_search(self, "vertex_group", active, "vertex_groups")
        else:
            layout.prop(self, "vertex_group")

    def run(self, context: bpy.types.Context) -> str:
        curve = _curve(context, self.curve)
        for value, name, low in ((self.radius, "Radius", 0.0), (self.scale, "Scale", None),
                                 (self.locality, "Locality", None)):
            _finite(value, name, low)
        targets = self.targets(context, curve)
        mesh = wire_rig.read_polyline(context, curve)
        try:
            check_polyline(curve, mesh)
        except Refusal:
            bpy.data.meshes.remove(mesh)
            raise
        rest = wire_rig.new_rest(context, curve, mesh)
        self.curve = curve.name  # the redo panel shows it, and a redo binds the same curve
        for target in targets:
            modifier = wire_rig.find_modifier(target)
            if modifier is None:
                modifier = wire_rig.add_modifier(target)
                wires = []
            else:
                wires = wire_rig.bindings(modifier)
            wires.append(wire_rig.Binding(curve, rest, self.radius, self.scale, self.rotation))
            wire_rig.write(modifier, wires, self.locality)
            if self.vertex_group:
                wire_rig.set_vertex_group(modifier, self.vertex_group)
            target.modifiers.active = modifier
        keep_targets_active(context, targets)
        names = ", ".join(f"'{obj.name}'" for obj in targets)
        return f"'{curve.name}' is now a wire of {names} (radius {self.radius:.4g})"

    def targets(self, context: bpy.types.Context, curve: bpy.types.Object) -> list[bpy.types.Object]:
        """The objects to bind to, every one checked: the named or selected ones but the curve and
        rest objects."""
        rests = wire_rig.rests()
        found = [obj for obj in selected(context, self.target) if obj != curve and obj not in rests]
        if not found:
            raise Refusal(f"Select the objects '{curve.name}' should deform, with the curve")
        for obj in found:
            reason = ffd_geometry.problem(obj)
            if reason is not None:
                raise Refusal(reason)
            check_editable(obj)
            modifier = wire_rig.find_modifier(obj)
            wires = wire_rig.bindings(modifier) if modifier is not None else []
            if any(binding.curve == curve for binding in wires):
                raise Refusal(f"'{curve.name}' is already a wire of '{obj.name}': change that wire's "
                              "settings, or Reset it")
            if len(wires) >= wire_nodes.MAX_WIRES:
                raise Refusal(f"'{obj.name}' already has {wire_nodes.MAX_WIRES} wires on '{modifier.name}', "
                              "the most one modifier blends")
            if self.vertex_group:
                if obj.type != "MESH":
                    raise Refusal(f"'{obj.name}' is a {ffd_geometry.kind(obj)}, which has no vertex groups")
                if obj.vertex_groups.get(self.vertex_group) is None:
                    raise Refusal(f"'{obj.name}' has no vertex group '{self.vertex_group}'")
        return found


class _WireOperator(ReportingOperator):
    modifier: StringProperty(name="Modifier", options={"SKIP_SAVE"},
                             description="The KeyRig Wire modifier, by name (empty: the active or first one)")
    wire: IntProperty(name="Wire", default=0, min=0, max=wire_nodes.MAX_WIRES, options={"SKIP_SAVE"},
                      description="The wire's number on the modifier (0: every wire)")

    def work(self, context: bpy.types.Context) -> list[tuple[bpy.types.Object, bpy.types.Modifier, list[int]]]:
        """(object, modifier, wire numbers) for every object to work on; refused when there is none
        or the wire number is not on a modifier."""
        rests = wire_rig.rests()
        found = []
        objects = [obj for obj in selected(context, self.target) if obj not in rests]
        for obj in objects:
            modifier = wire_rig.find_modifier(obj, self.modifier)
            if modifier is None:
                continue
            count = len(wire_rig.bindings(modifier))
            if self.wire > count:
                raise Refusal(f"'{modifier.name}' of '{obj.name}' has {plural(count, 'wire')}, not a wire {self.wire}")
            found.append((obj, modifier, [self.wire] if self.wire else list(range(1, count + 1))))
        if not found:
            names = ", ".join(f"'{obj.name}'" for obj in objects) or "nothing is selected"
            raise Refusal(f"No KeyRig Wire to work on ({names}): select an object with a KeyRig Wire modifier")
        return found


def _problem(context: bpy.types.Context, binding: wire_rig.Binding, number: int) -> str | None:
    """Why a bound wire cannot drive now, or None (its points counted through the modifier's own
    reading)."""
    if binding.curve is None:
        return f"wire {number} has lost its curve (deleted?)"
    if binding.curve.type not in DRIVERS:
        return f"wire {number}'s '{binding.curve.name}' is not a curve"
    if binding.rest is None or binding.rest.type != "MESH":
        return f"wire {number} has lost its rest shape: Reset rebinds it"
    mesh = wire_rig.read_polyline(context, binding.curve)
    try:
        if len(mesh.vertices) != len(binding.rest.data.vertices):
            return (f"'{binding.curve.name}' has {plural(len(mesh.vertices), 'point')} now, "
                    f"{len(binding.rest.data.vertices)} when bound: Reset rebinds it")
        if not np.isfinite(wire_rig.polyline_points(mesh)).all():
            return f"some points of '{binding.curve.name}' are not at finite positions"
    finally:
        bpy.data.meshes.remove(mesh)
    return None


class KEYRIG_OT_wire_reset(_WireOperator, bpy.types.Operator):
    """Rebind the wires to their curves as they are now: the current shape becomes the rest, so
    nothing is deformed until the curve moves again"""

    bl_idname = "keyrig.wire_reset"
    bl_label = "Reset Wire"

    def run(self, context: bpy.types.Context) -> str:
        work = self.work(context)
        readings: dict[bpy.types.Object, bpy.types.Mesh] = {}  # each curve read once, checked before any change
        try:
            for obj, modifier, numbers in work:
                check_editable(obj)
                wires = wire_rig.bindings(modifier)
                for number in numbers:
                    curve = wires[number - 1].curve
                    if curve is None or curve.type not in DRIVERS:
                        raise Refusal(f"The wire {number} of '{obj.name}' has no curve to rebind to: remove it")
                    if curve not in readings:
                        readings[curve] = wire_rig.read_polyline(context, curve)
                        check_polyline(curve, readings[curve])
        except Refusal:
            for mesh in readings.values():
                bpy.data.meshes.remove(mesh)
            raise
        done, unused = set(), dict(readings)
        for obj, modifier, numbers in work:
            wires = wire_rig.bindings(modifier)
            for number in numbers:
                binding = wires[number - 1]
                if binding.rest is not None and binding.rest.name in done:
                    continue
                # A curve's reading serves its first rest; another rest of it gets a copy.
                mesh = unused.pop(binding.curve, None) or readings[binding.curve].copy()
                if binding.rest is None or binding.rest.type != "MESH":
                    binding.rest = wire_rig.new_rest(context, binding.curve, mesh)
                else:
                    wire_rig.rebind(binding.rest, binding.curve, mesh)
                done.add(binding.rest.name)
            wire_rig.write(modifier, wires, wire_rig.locality(modifier))
        keep_targets_active(context, [obj for obj, _, _ in work])
        names = ", ".join(f"'{obj.name}'" for obj, _, _ in work)
        return f"Rebound {plural(len(done), 'wire')} of {names} to their curves as they are now"


def _remove_wires(obj: bpy.types.Object, modifier: bpy.types.Modifier, numbers: list[int]) -> None:
    """Remove wires by number, the modifier with its last, and rests no wire uses any more."""
    wires = wire_rig.bindings(modifier)
    kept = [binding for number, binding in enumerate(wires, 1) if number not in numbers]
    if kept:
        wire_rig.write(modifier, kept, wire_rig.locality(modifier))
    else:
        tree = modifier.node_group
        obj.modifiers.remove(modifier)
        wire_rig.release_tree(tree)
    for number in numbers:
        wire_rig.remove_rest(wires[number - 1].rest)


class KEYRIG_OT_wire_remove(_WireOperator, bpy.types.Operator):
    """Remove wires (or the whole KeyRig Wire modifier), leaving the object as it is without them;
    their curves stay"""

    bl_idname = "keyrig.wire_remove"
    bl_label = "Remove Wire"

    def run(self, context: bpy.types.Context) -> str:
        work = self.work(context)
        for obj, _, _ in work:
            check_editable(obj)
        count = 0
        for obj, modifier, numbers in work:
            count += len(numbers)
            _remove_wires(obj, modifier, numbers)
        keep_targets_active(context, [obj for obj, _, _ in work])
        names = ", ".join(f"'{obj.name}'" for obj, _, _ in work)
        return f"Removed {plural(count, 'wire')} from {names}"


class _BakeOperator(_WireOperator):
    """Apply and Bake: the whole modifier (``wire`` must be 0: wires blend, so one alone is not a
    part of the result)."""

    def baked(self, context: bpy.types.Context, shape_key: bool) -> list[tuple[bpy.types.Object, bpy.types.Modifier, np.ndarray]]:
        if self.wire:
            raise Refusal("Wires blend into one deformation: apply or bake the whole modifier (wire=0)")
        work = self.work(context)
        counts = {}
        for obj, modifier, _ in work:
            check_data_editable(obj)
            problem = ffd_geometry.apply_problem(obj)
            if problem is None and shape_key and obj.type != "MESH":
                problem = f"a {ffd_geometry.kind(obj)} ('{obj.name}') has no shape keys: use Apply instead"
            if problem is not None:
                raise Refusal(problem)
            for number, binding in enumerate(wire_rig.bindings(modifier), 1):
                reason = _problem(context, binding, number)
                if reason is not None:
                    raise Refusal(f"The wires of '{obj.name}' cannot be baked: {reason}")
            if not shape_key and getattr(obj.data, "shape_keys", None) is not None:
                raise Refusal(f"'{obj.name}' has shape keys, which applying would flatten: use "
                              "Bake to Shape Key instead")
            counts[obj.name] = len(ffd_geometry.points(obj))
        results = []
        for obj, modifier, _ in work:
            with ffd_rig.only_modifier(obj, modifier):
                positions = ffd_geometry.evaluated_points(context, obj)
            if len(positions) != counts[obj.name]:
                raise Refusal(f"'{obj.name}' evaluates to a different number of points")
            results.append((obj, modifier, positions))
        return results

    @staticmethod
    def finish(context: bpy.types.Context, results) -> None:
        for obj, modifier, _ in results:
            _remove_wires(obj, modifier, list(range(1, len(wire_rig.bindings(modifier)) + 1)))
        keep_targets_active(context, [obj for obj, _, _ in results])


class KEYRIG_OT_wire_apply(_BakeOperator, bpy.types.Operator):
    """Bake the wires' deformation into the mesh (or Curves or point cloud), then remove the
    modifier and the rest shapes no other wire uses"""

    bl_idname = "keyrig.wire_apply"
    bl_label = "Apply Wire"

    def run(self, context: bpy.types.Context) -> str:
        results = self.baked(context, shape_key=False)
        notes = ""
        for obj, _, positions in results:
            notes += own_data(obj)
            ffd_geometry.write_positions(obj.data, positions)
        self.finish(context, results)
        names = ", ".join(f"'{obj.name}'" for obj, _, _ in results)
        return f"Applied the wires of {names}{notes}"


class KEYRIG_OT_wire_bake_shape_key(ShapeKeyOptions, _BakeOperator, bpy.types.Operator):
    """Bake the wires' deformation into a new shape key (on the basis shape)"""

    bl_idname = "keyrig.wire_bake_shape_key"
    bl_label = "Bake Wire to Shape Key"

    name: StringProperty(name="Name", default="KeyRig Wire", description="The new shape key's name")

    def run(self, context: bpy.types.Context) -> str:
        self.check_name()
        results = self.baked(context, shape_key=True)
        notes = ""
        for obj, _, positions in results:
            notes += write_shape_key(obj, self.name, positions, self.keep_modifier)
        if not self.keep_modifier:
            self.finish(context, results)
        names = ", ".join(f"'{obj.name}'" for obj, _, _ in results)
        return f"Baked the wires of {names} to the shape key '{self.name}'{notes}"


CLASSES = (
    KEYRIG_OT_wire_add,
    KEYRIG_OT_wire_reset,
    KEYRIG_OT_wire_apply,
    KEYRIG_OT_wire_bake_shape_key,
    KEYRIG_OT_wire_remove,
)
register, unregister = bpy.utils.register_classes_factory(CLASSES)
