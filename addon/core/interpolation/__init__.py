"""Keyframe interpolators for Blender F-curves: a slope per key side, written as exact Bézier keys.

Every cubic mode reduces to "compute a slope (or an incoming and an outgoing slope) per key"
(DESIGN.md, invariant 2): the cubic Hermite segment from (t_k, v_k) with slope m_out_k to
(t_{k+1}, v_{k+1}) with slope m_in_{k+1} is exactly Blender's Bézier segment whose handles lie at
one third of the segment's duration h_k = t_{k+1} − t_k:

    right handle of key k    = (t_k + h_k/3,         v_k + m_out_k·h_k/3)
    left handle of key k + 1 = (t_{k+1} − h_k/3,     v_{k+1} − m_in_{k+1}·h_k/3)

(the Bézier-to-Hermite relation X'(0) = 3(X2 − X1) of basis.BEZIER_TO_HERMITE, with the time
coordinate then linear in the segment parameter).  Slopes are in value per frame, so uneven key
spacing needs no special care once the slopes are right.

Data flows one way: the operator reads an F-curve's keys in bulk into a `Keys` (Blender's raw DNA
enum integers, float64 arrays), `plan()` computes the new keys without touching its input, and the
operator writes them back as native keys; `plan_many()` is the same for a list of curves, with
the slopes of curves of one key count computed as one stack.  The batched slope functions
(`catmull_rom_slopes`, `natural_slopes`, ...) broadcast over leading axes, shape (..., n), for
many curves in one call.
`evaluate()` is Blender's F-curve evaluation of what this package writes, the tests' oracle.

The package's modules, each importing only those before it:

- `data`: Blender's enum integers, the modes' option values, `Keys`, `Options`, `Result`, the
  boundary validation and the Hermite-to-Bézier relation (`hermite_handles`);
- `slopes`: the slope families;
- `sides`: Bézier handles and handle types from slopes, and the B-spline's Bézier keys;
- `planners`: each mode's planner, `plan()` and `plan_many()`;
- `evaluation`: Blender's evaluation of the keys (needs only `data`).

numpy only (Blender ships it); never bpy or mathutils.  The maths is float64; Blender stores
float32, so a written curve matches this package's to about 1e-6 of its value range.
"""

from .data import (
    INTERPOLATION_CONSTANT, INTERPOLATION_LINEAR, INTERPOLATION_BEZIER, INTERPOLATION_ELASTIC,
    INTERPOLATION_SINE, EASING_AUTO, EASING_EASE_IN, EASING_EASE_OUT, EASING_EASE_IN_OUT,
    HANDLE_FREE, HANDLE_AUTO, HANDLE_VECTOR, HANDLE_ALIGNED, HANDLE_AUTO_CLAMPED, AUTOMATIC_HANDLES,
    MODES, CATMULL_ROM_ENDS, NATURAL_ENDS, TANGENT_KINDS, TANGENT_TYPES, TANGENT_UNITS, EASES,
    EASE_SHAPES, STEPS, BSPLINE_KNOTS, KEY_SNAP, KEY_MERGE_DISTANCE, HOLD_OFFSET, CLAMP_TOLERANCE,
    PERIODIC_TOLERANCE, Keys, Options, Result, hermite_handles,
)
from .slopes import (
    catmull_rom_slopes, natural_slopes, monotone_slopes, tcb_slopes, tangent_type_slopes,
)
from .sides import (
    schoenberg_keys, bspline_keys,
)
from .planners import (
    plan, plan_many,
)
from .evaluation import (
    evaluate_hermite, EVALUATED, evaluate, evaluate_many, evaluate_alike,
)

__all__ = [
    "INTERPOLATION_CONSTANT",
    "INTERPOLATION_LINEAR",
    "INTERPOLATION_BEZIER",
    "INTERPOLATION_ELASTIC",
    "INTERPOLATION_SINE",
    "EASING_AUTO",
    "EASING_EASE_IN",
    "EASING_EASE_OUT",
    "EASING_EASE_IN_OUT",
    "HANDLE_FREE",
    "HANDLE_AUTO",
    "HANDLE_VECTOR",
    "HANDLE_ALIGNED",
    "HANDLE_AUTO_CLAMPED",
    "AUTOMATIC_HANDLES",
    "MODES",
    "CATMULL_ROM_ENDS",
    "NATURAL_ENDS",
    "TANGENT_KINDS",
    "TANGENT_TYPES",
    "TANGENT_UNITS",
    "EASES",
    "EASE_SHAPES",
    "STEPS",
    "BSPLINE_KNOTS",
    "KEY_SNAP",
    "KEY_MERGE_DISTANCE",
    "HOLD_OFFSET",
    "CLAMP_TOLERANCE",
    "PERIODIC_TOLERANCE",
    "Keys",
    "Options",
    "Result",
    "hermite_handles",
    "catmull_rom_slopes",
    "natural_slopes",
    "monotone_slopes",
    "tcb_slopes",
    "tangent_type_slopes",
    "schoenberg_keys",
    "bspline_keys",
    "plan",
    "plan_many",
    "evaluate_hermite",
    "EVALUATED",
    "evaluate",
    "evaluate_many",
    "evaluate_alike",
]
