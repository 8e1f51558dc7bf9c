"""core.ffd against PyGeM's stored FFD result (PyGeM tests/test_ffd.py::test_ffd_sphere_mod).

PyGeM's box (parameters_test_ffd_sphere.prm): 3 × 2 × 2 Bernstein control points, a 45 × 90 × 90
box with its lower corner at (−20, −55, −45), turned about that corner by the angles
(0°, 10°, 15°), and one corner control point moved; 7,200 points of a sphere of diameter ~79,
about half of them inside the box. Fixtures and their provenance (PyGeM, MIT licence): data/pygem/.

PyGeM's conventions (pygem/ffd.py, pygem/utils.py at the commit in data/pygem/README.md):
- FFD.rotation_matrix is angles2matrix(rz, ry, rx), which multiplies its per-axis matrices as
  Rx(x)·Ry(y)·Rz(z) on column vectors (`reduce(np.dot, rot_matrix[::-1])`): about Z first, then Y,
  then X. Blender's 'XYZ' Euler, which box_lattice takes, is Rz(z)·Ry(y)·Rx(x): about X first. The
  two differ for these angles, so PyGeM's matrix is rebuilt and its 'XYZ' Euler extracted.
- FFD.position_vertices is box_origin + rows of (R·diag(box_length))ᵀ: the box's axes are the
  columns of R scaled by the lengths, turned about box_origin (box_lattice's S, T, U).
- mu is a displacement in the unit cube (FFD.T), mapped back by the linear inverse_psi: the world
  displacement of control point (i, j, k) is mu_x·S + mu_y·T + mu_z·U = R·(mu ∘ box_length).
- FFD.__call__ deforms the points whose mapped coordinates lie in the closed [0, 1]³ and returns
  the others as copies (UNTOUCHED).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from core import ffd

DATA = Path(__file__).parent / "data" / "pygem"
PARAMETERS = json.loads((DATA / "parameters_test_ffd_sphere.json").read_text())
ORIGINAL = np.load(DATA / "meshpoints_sphere_orig.npy")
MODIFIED = np.load(DATA / "meshpoints_sphere_mod.npy")

#: The sphere's size, its largest bounding-box extent (~78.7).
SIZE = float(np.ptp(ORIGINAL, axis=0).max())
#: Agreement with PyGeM, absolute: 1e-12 of the sphere's size (~8e-11), far inside float32's
#: ~6e-8 relative precision; both are float64, and they agree to ~4e-16 of the size.
TOLERANCE = 1e-12 * SIZE


def pygem_rotation(degrees_xyz) -> np.ndarray:
    """PyGeM's FFD.rotation_matrix of rot_angle (x, y, z) in degrees, built as angles2matrix
    builds it: the counter-clockwise Rz, Ry, Rx multiplied as Rx(x)·Ry(y)·Rz(z)."""
    x, y, z = np.radians(degrees_xyz)
    cx, sx, cy, sy = math.cos(x), math.sin(x), math.cos(y), math.sin(y)
    cz, sz = math.cos(z), math.sin(z)
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    return rx @ ry @ rz


def xyz_euler(matrix: np.ndarray) -> np.ndarray:
    """The Blender 'XYZ' Euler (x, y, z) in radians of a rotation matrix, R = Rz(z)·Ry(y)·Rx(x):
    R[2, 0] = −sin y, R[2, 1] = cos y·sin x, R[2, 2] = cos y·cos x, R[1, 0] = cos y·sin z,
    R[0, 0] = cos y·cos z, with y in (−π/2, π/2) (these angles are far from gimbal lock)."""
    y = math.atan2(-matrix[2, 0], math.hypot(matrix[0, 0], matrix[1, 0]))
    x = math.atan2(matrix[2, 1], matrix[2, 2])
    z = math.atan2(matrix[1, 0], matrix[0, 0])
    return np.array([x, y, z])


ROTATION = pygem_rotation(PARAMETERS["rotation_angle_degrees"])
LENGTH = np.array(PARAMETERS["box_length"])
ORIGIN = np.array(PARAMETERS["box_origin"])
DEGREES = tuple(count - 1 for count in PARAMETERS["n_control_points"])


def pygem_lattice(rotation_xyz=None) -> ffd.Lattice:
    """PyGeM's box as a KeyRig lattice; rotation_xyz defaults to the 'XYZ' Euler of PyGeM's."""
    rotation = xyz_euler(ROTATION) if rotation_xyz is None else rotation_xyz
    return ffd.box_lattice(ORIGIN, LENGTH, rotation, DEGREES, basis="BERNSTEIN")


def pygem_cage(lattice: ffd.Lattice) -> np.ndarray:
    """The rest cage plus PyGeM's displacements R·(mu ∘ box_length), in the public order
    index = (i·(m+1) + j)·(n+1) + k (C order of the (l+1, m+1, n+1) grid)."""
    mu = np.zeros(lattice.shape + (3,))
    for weight in PARAMETERS["mu"]:
        mu[(*weight["index"], "xyz".index(weight["axis"]))] = weight["value"]
    return lattice.rest_points() + (mu.reshape(-1, 3) * LENGTH) @ ROTATION.T


def inside(lattice: ffd.Lattice) -> np.ndarray:
    """Which sphere points lie in the closed box."""
    stu = ffd.local_coordinates(lattice, ORIGINAL)
    return np.all((stu >= 0.0) & (stu <= 1.0), axis=1)


def test_box_is_pygems_box():
    """The box from the converted angles has PyGeM's corner and edges R·diag(box_length)."""
    lattice = pygem_lattice()
    assert np.array_equal(lattice.origin, ORIGIN)
    edges = (ROTATION * LENGTH).T
    np.testing.assert_allclose(lattice.axes, edges, rtol=0, atol=1e-12 * LENGTH.max())


def test_sphere_matches_pygem():
    """Every point matches PyGeM's stored result to TOLERANCE, and many points really moved."""
    lattice = pygem_lattice()
    result = ffd.deform(lattice, pygem_cage(lattice), ORIGINAL, outside="UNTOUCHED")
    np.testing.assert_allclose(result, MODIFIED, rtol=0, atol=TOLERANCE)
    assert np.sum(np.linalg.norm(result - ORIGINAL, axis=1) > 0.01 * SIZE) > 1000


def test_outside_points_are_untouched():
    """Points outside the box come back bit for bit; PyGeM leaves them too (its stored file, made
    by a 2016 version that mapped them there and back, to rounding). No point lies within 1e-6 of
    a face in box coordinates, so inside and outside cannot depend on either side's rounding.
    Every outside point here lies beyond the s = 0 face, where this deformation vanishes, so
    CLAMP would pass too (EXTRAPOLATE would not): the policies themselves are test_ffd's."""
    lattice = pygem_lattice()
    result = ffd.deform(lattice, pygem_cage(lattice), ORIGINAL, outside="UNTOUCHED")
    out = ~inside(lattice)
    assert 1000 < out.sum() < len(ORIGINAL) - 1000
    assert result[out].tobytes() == ORIGINAL[out].tobytes()
    np.testing.assert_allclose(MODIFIED[out], ORIGINAL[out], rtol=0, atol=TOLERANCE)
    stu = ffd.local_coordinates(lattice, ORIGINAL)
    assert np.abs(stu).min() > 1e-6 and np.abs(stu - 1.0).min() > 1e-6


def test_pygem_angles_are_not_blender_xyz():
    """PyGeM's angles read as Blender 'XYZ' as they stand give another box and miss by far more
    than TOLERANCE: the conversion above is needed, and the match is no accident."""
    converted = xyz_euler(ROTATION)
    naive = np.radians(PARAMETERS["rotation_angle_degrees"])
    assert np.abs(converted - naive).max() > math.radians(1)
    lattice = pygem_lattice(naive)
    result = ffd.deform(lattice, pygem_cage(lattice), ORIGINAL, outside="UNTOUCHED")
    assert np.abs(result - MODIFIED).max() > 1e-3 * SIZE
