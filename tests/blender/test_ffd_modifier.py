"""The KeyRig FFD modifier in Blender: the evaluated mesh against the core's float64 reference,
identity, degree elevation, the notes' bilinear example, undo and redo, and the other operators."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import bpy
import numpy as np
import pytest

DEGREES = [(1, 1, 1), (2, 2, 2), (3, 3, 3), (4, 4, 4), (5, 5, 5), (6, 6, 6), (1, 6, 3), (6, 2, 5), (2, 3, 4)]
BASES = ["BERNSTEIN", "BSPLINE", "LINEAR"]


def mesh_object(name: str, points: np.ndarray) -> bpy.types.Object:
    """A selected, active mesh object whose vertices are `points` (local coordinates)."""
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(points))
    mesh.vertices.foreach_set("co", np.asarray(points, np.float32).ravel())
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    return obj


def cloud(count: int = 400, seed: int = 0) -> np.ndarray:
    """Points filling an uneven box, with its corners and face centres (points exactly on the
    faces must deform like any other)."""
    rng = np.random.default_rng(seed)
    low, high = np.array([-1.0, -2.0, 0.5]), np.array([1.5, 1.0, 1.25])
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    faces = np.array([[0, .5, .5], [1, .5, .5], [.5, 0, .5], [.5, 1, .5], [.5, .5, 0], [.5, .5, 1]])
    fractions = np.vstack([corners, faces, rng.uniform(0, 1, (count, 3))])
    return low + fractions * (high - low)


def vectors(collection, attribute: str, count: int) -> np.ndarray:
    values = np.empty(count * 3, dtype=np.float32)
    collection.foreach_get(attribute, values)
    return values.reshape(-1, 3).astype(np.float64)


def evaluated(obj: bpy.types.Object) -> np.ndarray:
    mesh = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    return vectors(mesh.vertices, "co", len(mesh.vertices))


def original(obj: bpy.types.Object) -> np.ndarray:
    return vectors(obj.data.vertices, "co", len(obj.data.vertices))


def modifier_of(obj: bpy.types.Object) -> bpy.types.Modifier:
    modifier = obj.modifiers["KeyRig FFD"]
    assert modifier.type == "NODES"
    return modifier


def modifier_input(keyrig, modifier: bpy.types.Modifier, name: str) -> object:
    """An input's value by name, through KeyRig's one place that knows 5.2's RNA inputs."""
    ids = keyrig.node_inputs.identifiers(modifier.node_group)
    return keyrig.node_inputs.value(modifier, ids[name])


def cage_of(keyrig, obj: bpy.types.Object) -> bpy.types.Object:
    return modifier_input(keyrig, modifier_of(obj), "Cage")


def frame(keyrig, obj: bpy.types.Object, degrees, basis: str):
    """The lattice the modifier's frame inputs describe (P0, S, T, U in the object's space)."""
    modifier = modifier_of(obj)
    axes = [modifier_input(keyrig, modifier, name) for name in ("Axis S", "Axis T", "Axis U")]
    origin = modifier_input(keyrig, modifier, "Origin")
    return keyrig.core.ffd.Lattice(np.array(origin), np.array(axes), degrees, basis)


def move_cage(cage: bpy.types.Object, seed: int, scale: float = 0.15) -> np.ndarray:
    """Move every control point by a random offset; return the cage's new positions."""
    rest = vectors(cage.data.vertices, "co", len(cage.data.vertices))
    moved = rest + np.random.default_rng(seed).normal(0, scale, rest.shape)
    cage.data.vertices.foreach_set("co", moved.astype(np.float32).ravel())
    cage.data.update()
    return vectors(cage.data.vertices, "co", len(cage.data.vertices))


@contextmanager
def editing_a_moved_cage(keyrig, run, seed: int) -> Iterator[tuple[bpy.types.Object, np.ndarray]]:
    """A Blob with a 3×3×3 FFD whose cage is moved, then in Edit Mode for the block: yields the
    Blob and its deformed positions as shown before Edit Mode; leaves Edit Mode after."""
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    cage = cage_of(keyrig, obj)
    move_cage(cage, seed=seed)
    shown = evaluated(obj)
    bpy.context.view_layer.objects.active = cage
    bpy.ops.object.mode_set(mode="EDIT")
    try:
        yield obj, shown
    finally:
        bpy.ops.object.mode_set(mode="OBJECT")


def transform(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    return points @ matrix[:3, :3].T + matrix[:3, 3]


def reference(keyrig, obj, degrees, basis, cage_points, outside="CLAMP", falloff=0.0, points=None) -> np.ndarray:
    """The core's float64 FFD of the object's vertices (or of `points`, in its space), in the
    cage's space as the modifier works: taken there through both objects' world matrices,
    deformed, and taken back. The control points are the core's rest cage plus each cage vertex's
    displacement from the rest position KeyRig stored with it."""
    lattice = frame(keyrig, obj, degrees, basis)
    cage = cage_of(keyrig, obj)
    rest = vectors(cage.data.attributes["keyrig_rest"].data, "vector", len(cage.data.vertices))
    control = lattice.rest_points() + (cage_points - rest)
    to_object = np.linalg.inv(np.array(obj.matrix_world)) @ np.array(cage.matrix_world)
    in_cage = transform(np.linalg.inv(to_object), original(obj) if points is None else points)
    return transform(to_object, keyrig.core.ffd.deform(lattice, control, in_cage, outside, falloff))


def box_size(keyrig, obj, degrees, basis) -> float:
    return float(np.linalg.norm(frame(keyrig, obj, degrees, basis).axes, axis=1).max())


@pytest.mark.parametrize("basis", BASES)
@pytest.mark.parametrize("degrees", DEGREES)
def test_evaluated_mesh_matches_the_core_reference(keyrig, scene, run, degrees, basis) -> None:
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=[degree + 1 for degree in degrees], basis=basis)[0] == {"FINISHED"}
    cage = cage_of(keyrig, obj)
    assert len(cage.data.vertices) == np.prod(np.add(degrees, 1))
    moved = move_cage(cage, seed=sum(degrees))
    error = np.abs(evaluated(obj) - reference(keyrig, obj, degrees, basis, moved)).max()
    assert error <= 1e-5 * box_size(keyrig, obj, degrees, basis), (degrees, basis, error)


def test_the_cage_fits_the_mesh_bounds_with_padding(keyrig, scene, run) -> None:
    points = cloud()
    obj = mesh_object("Blob", points)
    assert run("ffd_add", resolution=(3, 4, 5), padding=0.1)[0] == {"FINISHED"}
    lattice = frame(keyrig, obj, (2, 3, 4), "BERNSTEIN")
    low, high = points.min(axis=0), points.max(axis=0)
    np.testing.assert_allclose(lattice.origin, low - 0.1 * (high - low), rtol=0, atol=1e-6)
    np.testing.assert_allclose(lattice.axes, np.diag(1.2 * (high - low)), rtol=0, atol=1e-6)
    # The public vertex order: index (i·(m+1) + j)·(n+1) + k is P0 + i/l·S + j/m·T + k/n·U.
    cage = original(cage_of(keyrig, obj))
    i, j, k = 1, 2, 3
    expected = lattice.origin + lattice.axes.T @ np.array([i / 2, j / 3, k / 4])
    np.testing.assert_allclose(cage[(i * 4 + j) * 5 + k], expected, rtol=0, atol=1e-5)


def test_rotated_scaled_objects_and_moved_cages_match_the_reference(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    obj.rotation_euler = (0.4, -0.7, 1.1)
    obj.scale = (1.0, 2.5, 0.6)
    bpy.context.view_layer.update()
    degrees = (3, 2, 4)
    # World-aligned on a rotated, non-uniformly scaled object: a sheared frame in its local space.
    assert run("ffd_add", resolution=[degree + 1 for degree in degrees], orientation="WORLD")[0] == {"FINISHED"}
    lattice = frame(keyrig, obj, degrees, "BERNSTEIN")
    axes = lattice.axes / np.linalg.norm(lattice.axes, axis=1)[:, None]
    cosines = axes @ axes.T - np.eye(3)
    assert np.abs(cosines).max() > 0.05, "the local frame should be sheared"
    cage = cage_of(keyrig, obj)
    moved = move_cage(cage, seed=3)
    # And the cage object itself moved and turned: it carries the box and its deformation along,
    # as a Lattice object does, since the modifier works in the cage's space.
    before = evaluated(obj)
    cage.location = (0.3, -0.2, 0.1)
    cage.rotation_euler = (0.0, 0.0, 0.2)
    bpy.context.view_layer.update()
    assert np.abs(evaluated(obj) - before).max() > 1e-2
    error = np.abs(evaluated(obj) - reference(keyrig, obj, degrees, "BERNSTEIN", moved)).max()
    assert error <= 1e-5 * box_size(keyrig, obj, degrees, "BERNSTEIN")


@pytest.mark.parametrize("basis", BASES)
def test_an_untouched_cage_is_the_identity(keyrig, scene, run, basis) -> None:
    obj = mesh_object("Blob", cloud())
    obj.location = (1000.0, -500.0, 20.0)  # far from the origin, where Σ B·P_ijk loses digits
    assert run("ffd_add", resolution=(5, 6, 4), basis=basis)[0] == {"FINISHED"}
    assert np.abs(evaluated(obj) - original(obj)).max() <= 1e-6


def test_outside_the_box_clamps_or_extrapolates_like_the_core(keyrig, scene, run) -> None:
    inside = cloud()
    obj = mesh_object("Blob", inside)
    degrees = (2, 2, 3)
    assert run("ffd_add", resolution=[degree + 1 for degree in degrees], outside="EXTRAPOLATE")[0] == {"FINISHED"}
    outside = np.vstack([inside * 1.3, inside - 0.5])
    obj.data.vertices.add(len(outside) - len(inside))
    obj.data.vertices.foreach_set("co", outside.astype(np.float32).ravel())
    obj.data.update()
    moved = move_cage(cage_of(keyrig, obj), seed=5, scale=0.05)
    size = box_size(keyrig, obj, degrees, "BERNSTEIN")
    extrapolated = reference(keyrig, obj, degrees, "BERNSTEIN", moved, "EXTRAPOLATE")
    assert np.abs(evaluated(obj) - extrapolated).max() <= 1e-5 * size
    modifier = modifier_of(obj)
    keyrig.node_inputs.set_value(modifier, keyrig.node_inputs.identifiers(modifier.node_group)["Extrapolate"], False)
    obj.data.update()
    clamped = reference(keyrig, obj, degrees, "BERNSTEIN", moved, "CLAMP")
    assert np.abs(evaluated(obj) - clamped).max() <= 1e-5 * size
    assert np.abs(clamped - extrapolated).max() > 1e-3 * size  # the policies do differ here


def test_the_notes_bilinear_example_is_degree_1_1_0(keyrig, scene, run) -> None:
    # A flat grid at z = 0: a 2D box, so degree (1, 1, 0) has the 4 corners P00, P10, P01, P11.
    grid = np.array([[x, y, 0.0] for x in np.linspace(0, 2, 9) for y in np.linspace(0, 1, 7)])
    obj = mesh_object("Sheet", grid)
    assert run("ffd_add", resolution=(2, 2, 1), padding=0.0)[0] == {"FINISHED"}
    cage = cage_of(keyrig, obj)
    corners = original(cage)
    assert len(corners) == 4
    moved = corners.copy()
    moved[:, :2] += np.array([[0.1, -0.2], [0.3, 0.1], [-0.2, 0.4], [0.5, 0.2]])  # in the plane
    cage.data.vertices.foreach_set("co", moved.astype(np.float32).ravel())
    cage.data.update()
    # The notes: P(s, t) = (1−s)(1−t)·P00 + s(1−t)·P10 + (1−s)t·P01 + st·P11, index i·2 + j.
    s, t = grid[:, 0:1] / 2, grid[:, 1:2]
    p00, p01, p10, p11 = moved[0, :2], moved[1, :2], moved[2, :2], moved[3, :2]
    expected = (1 - s) * (1 - t) * p00 + s * (1 - t) * p10 + (1 - s) * t * p01 + s * t * p11
    result = evaluated(obj)
    np.testing.assert_allclose(result[:, :2], expected, rtol=0, atol=1e-5)
    np.testing.assert_allclose(result[:, 2], 0.0, rtol=0, atol=1e-6)


def test_degree_elevation_keeps_the_evaluated_mesh(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(3, 2, 4))[0] == {"FINISHED"}
    move_cage(cage_of(keyrig, obj), seed=11)
    before = evaluated(obj)
    result, message = run("ffd_set_resolution", resolution=(5, 4, 6), target="Blob")
    assert result == {"FINISHED"} and "exact degree elevation" in message
    assert len(cage_of(keyrig, obj).data.vertices) == 5 * 4 * 6
    assert np.abs(evaluated(obj) - before).max() <= 1e-6 * box_size(keyrig, obj, (4, 3, 5), "BERNSTEIN")


def test_lowering_the_resolution_refits_and_warns(keyrig, scene, run, capfd) -> None:
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(5, 5, 5))[0] == {"FINISHED"}
    move_cage(cage_of(keyrig, obj), seed=2)
    result, message = run("ffd_set_resolution", resolution=(3, 3, 3), target="Blob")
    assert result == {"FINISHED"} and "least-squares refit" in message
    assert len(cage_of(keyrig, obj).data.vertices) == 27
    assert modifier_of(obj).node_group.name.endswith("3×3×3")


def test_equal_degrees_share_one_node_group(keyrig, scene, run) -> None:
    first = mesh_object("First", cloud())
    assert run("ffd_add", resolution=(3, 4, 5))[0] == {"FINISHED"}
    second = mesh_object("Second", cloud(seed=1) + 5)
    assert run("ffd_add", resolution=(3, 4, 5), target="Second")[0] == {"FINISHED"}
    third = mesh_object("Third", cloud(seed=2))
    assert run("ffd_add", resolution=(4, 4, 4), target="Third")[0] == {"FINISHED"}
    assert modifier_of(first).node_group == modifier_of(second).node_group
    assert modifier_of(third).node_group != modifier_of(first).node_group


def _undoable(run, operator: str, **options) -> None:
    """Run an operator between undo steps as Blender's window manager does for an UNDO operator.
    A bpy.ops call in background Blender pushes no undo step of its own (wm.print_undo_steps
    shows none), so the step is pushed here, after the call, as the GUI pushes it."""
    assert {"REGISTER", "UNDO"} <= getattr(bpy.types, f"KEYRIG_OT_{operator}").bl_options
    bpy.ops.ed.undo_push(message="base")
    bpy.ops.ed.undo_push(message="before")
    assert run(operator, **options)[0] == {"FINISHED"}
    bpy.ops.ed.undo_push(message=operator)


def test_undo_removes_the_modifier_and_cage(keyrig, scene, run) -> None:
    mesh_object("Blob", cloud())
    _undoable(run, "ffd_add", resolution=(3, 3, 3))
    assert len(bpy.data.objects) == 2
    bpy.ops.ed.undo()
    # Undo frees every Python reference to Blender data: look objects up again by name.
    assert len(bpy.data.objects) == 1 and not bpy.data.objects["Blob"].modifiers
    assert not [tree for tree in bpy.data.node_groups if "keyrig_ffd" in tree]


def test_redo_with_another_resolution_equals_a_fresh_run(keyrig, scene, run) -> None:
    mesh_object("Blob", cloud())
    _undoable(run, "ffd_add", resolution=(3, 3, 3))
    # What the redo panel does: undo the last run, execute again with the changed options.
    bpy.ops.ed.undo()
    assert run("ffd_add", resolution=(4, 2, 3), basis="BSPLINE", target="Blob")[0] == {"FINISHED"}
    obj = bpy.data.objects["Blob"]
    assert len(bpy.data.objects) == 2 and len(obj.modifiers) == 1
    assert len(cage_of(keyrig, obj).data.vertices) == 4 * 2 * 3
    assert modifier_of(obj).node_group["keyrig_ffd"].to_dict()["basis"] == "BSPLINE"


@pytest.mark.parametrize("operator", ["ffd_apply", "ffd_remove", "ffd_set_resolution", "ffd_reset"])
def test_undo_restores_the_rig(keyrig, scene, run, operator) -> None:
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    move_cage(cage_of(keyrig, obj), seed=1)
    before = evaluated(obj), original(obj)
    _undoable(run, operator, target="Blob")
    bpy.ops.ed.undo()
    obj = bpy.data.objects["Blob"]
    assert len(cage_of(keyrig, obj).data.vertices) == 27
    np.testing.assert_array_equal(evaluated(obj), before[0])
    np.testing.assert_array_equal(original(obj), before[1])


def test_editing_the_cage_in_edit_mode_deforms_live(keyrig, scene, run) -> None:
    import bmesh

    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    cage = cage_of(keyrig, obj)
    assert bpy.context.view_layer.objects.active == cage  # ready to Tab into
    bpy.ops.object.mode_set(mode="EDIT")
    try:
        mesh = bmesh.from_edit_mesh(cage.data)
        mesh.verts.ensure_lookup_table()
        mesh.verts[13].co.z += 0.5  # the centre point of the 3×3×3 cage
        bmesh.update_edit_mesh(cage.data)
        moved = evaluated(obj) - original(obj)
        assert moved[:, 2].max() > 0.05 and np.abs(moved[:, :2]).max() < 1e-6
        assert run("ffd_reset", target="Blob")[0] == {"FINISHED"}
        assert np.abs(evaluated(obj) - original(obj)).max() <= 1e-6
    finally:
        bpy.ops.object.mode_set(mode="OBJECT")


def test_cage_shape_keys_deform_live(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(2, 2, 2))[0] == {"FINISHED"}
    cage = cage_of(keyrig, obj)
    cage.shape_key_add(name="Basis")
    key = cage.shape_key_add(name="Lean")
    key.data[7].co.x += 1.0  # the (1, 1, 1) corner
    key.value = 0.5
    cage.data.update()
    points = original(cage)
    points[7, 0] += 0.5
    assert np.abs(evaluated(obj) - reference(keyrig, obj, (1, 1, 1), "BERNSTEIN", points)).max() <= 1e-5


def test_strength_and_vertex_group_scale_the_displacement(keyrig, scene, run) -> None:
    points = cloud()
    obj = mesh_object("Blob", points)
    group = obj.vertex_groups.new(name="Front")
    weights = np.linspace(0, 1, len(points))
    for index, weight in enumerate(weights):
        group.add([index], float(weight), "REPLACE")
    assert run("ffd_add", resolution=(3, 3, 3), strength=0.5, vertex_group="Front")[0] == {"FINISHED"}
    moved = move_cage(cage_of(keyrig, obj), seed=4)
    full = reference(keyrig, obj, (2, 2, 2), "BERNSTEIN", moved)
    expected = points + 0.5 * weights[:, None] * (full - points)
    assert np.abs(evaluated(obj) - expected).max() <= 1e-5


def test_apply_bakes_the_deformation_and_removes_the_rig(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(4, 4, 4))[0] == {"FINISHED"}
    move_cage(cage_of(keyrig, obj), seed=6)
    shown = evaluated(obj)
    groups = len(bpy.data.node_groups)
    assert run("ffd_apply", target="Blob")[0] == {"FINISHED"}
    assert not obj.modifiers and list(bpy.data.objects) == [obj]
    assert len(bpy.data.node_groups) < groups
    np.testing.assert_allclose(original(obj), shown, rtol=0, atol=1e-6)


def test_bake_to_shape_key_reproduces_the_deformation(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    rest = original(obj)
    assert run("ffd_add", resolution=(3, 4, 3))[0] == {"FINISHED"}
    move_cage(cage_of(keyrig, obj), seed=7)
    shown = evaluated(obj)
    assert run("ffd_bake_shape_key", target="Blob")[0] == {"FINISHED"}
    keys = obj.data.shape_keys.key_blocks
    assert [key.name for key in keys] == ["Basis", "KeyRig FFD"] and keys["KeyRig FFD"].value == 1.0
    assert not obj.modifiers
    np.testing.assert_allclose(vectors(keys["KeyRig FFD"].data, "co", len(rest)), shown, rtol=0, atol=1e-6)
    np.testing.assert_allclose(evaluated(obj), shown, rtol=0, atol=1e-6)
    np.testing.assert_allclose(vectors(keys["Basis"].data, "co", len(rest)), rest, rtol=0, atol=0)


def test_baking_with_other_modifiers_bakes_the_ffd_alone(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    move_cage(cage_of(keyrig, obj), seed=8)
    alone = evaluated(obj)
    displace = obj.modifiers.new("Lift", "DISPLACE")
    displace.strength, displace.direction = 0.7, "Z"
    assert run("ffd_bake_shape_key", target="Blob", keep_modifier=True)[0] == {"FINISHED"}
    key = obj.data.shape_keys.key_blocks["KeyRig FFD"]
    assert key.value == 0.0 and len(obj.modifiers) == 2 and displace.show_viewport
    np.testing.assert_allclose(vectors(key.data, "co", len(alone)), alone, rtol=0, atol=1e-6)


def test_remove_leaves_the_mesh_and_no_orphans(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    rest = original(obj)
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    assert run("ffd_remove", target="Blob")[0] == {"FINISHED"}
    assert not obj.modifiers and list(bpy.data.objects) == [obj]
    assert not [tree for tree in bpy.data.node_groups if "keyrig_ffd" in tree]
    np.testing.assert_array_equal(original(obj), rest)


def test_a_selected_cage_stands_for_its_object(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
    move_cage(cage_of(keyrig, obj), seed=9)
    assert bpy.context.active_object == cage_of(keyrig, obj)
    assert run("ffd_reset")[0] == {"FINISHED"}
    assert np.abs(evaluated(obj) - original(obj)).max() <= 1e-6


def test_a_hooked_cage_deforms_live(keyrig, scene, run) -> None:
    obj = mesh_object("Blob", cloud())
    assert run("ffd_add", resolution=(2, 2, 2))[0] == {"FINISHED"}
    cage = cage_of(keyrig, obj)
    handle = bpy.data.objects.new("Handle", None)
    scene.collection.objects.link(handle)
    handle.parent = cage
    hook = cage.modifiers.new("Hook", "HOOK")
    hook.object = handle
    hook.vertex_indices_set([7])  # the (1, 1, 1) corner
    bpy.context.view_layer.update()
    assert np.abs(evaluated(obj) - original(obj)).max() <= 1e-6
    handle.location = (0.0, 0.0, 0.8)
    bpy.context.view_layer.update()
    points = original(cage)
    points[7, 2] += 0.8
    assert np.abs(evaluated(obj) - reference(keyrig, obj, (1, 1, 1), "BERNSTEIN", points)).max() <= 1e-5


@pytest.mark.parametrize("preset", ["Notes Example 3x4x5", "B-spline 4x4x4", "Trilinear 2x2x2"])
def test_an_ffd_preset_equals_its_values_by_hand(keyrig, scene, run, preset) -> None:
    values = keyrig.preset_library.load("ffd", preset).values
    by_preset = mesh_object("By Preset", cloud())
    assert run("ffd_add", preset=preset)[0] == {"FINISHED"}
    by_hand = mesh_object("By Hand", cloud())
    assert run("ffd_add", **values)[0] == {"FINISHED"}
    assert modifier_of(by_preset).node_group == modifier_of(by_hand).node_group
    for obj in (by_preset, by_hand):
        move_cage(cage_of(keyrig, obj), seed=12)
    np.testing.assert_array_equal(evaluated(by_preset), evaluated(by_hand))
    np.testing.assert_array_equal(original(cage_of(keyrig, by_preset)), original(cage_of(keyrig, by_hand)))


@pytest.mark.parametrize("operator", ["ffd_add", "ffd_apply", "ffd_remove", "ffd_reset"])
def test_redo_after_undo_gives_the_operator_result_again(keyrig, scene, run, operator) -> None:
    obj = mesh_object("Blob", cloud())
    if operator != "ffd_add":
        assert run("ffd_add", resolution=(3, 3, 3))[0] == {"FINISHED"}
        move_cage(cage_of(keyrig, obj), seed=2)
    _undoable(run, operator, target="Blob")
    after = len(bpy.data.objects), evaluated(bpy.data.objects["Blob"])
    bpy.ops.ed.undo()
    assert bpy.ops.ed.redo() == {"FINISHED"}
    obj = bpy.data.objects["Blob"]
    assert len(bpy.data.objects) == after[0]
    np.testing.assert_array_equal(evaluated(obj), after[1])
