"""The Barry-Goldman pyramid: Catmull-Rom's point evaluated straight from its recursive definition,
the independent reference the spatial path's tests check KeyRig's Bézier keys against."""

from __future__ import annotations

import numpy as np


def knots(points: np.ndarray, alpha: float) -> np.ndarray:
    """t_0 = 0, t_{k+1} = t_k + |P_{k+1} - P_k|^alpha."""
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1) ** alpha)])


def pyramid(p: np.ndarray, t: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The point for knots t[0..3] and points p[0..3] at each parameter of ``at`` in [t1, t2]."""
    at = np.asarray(at, dtype=np.float64)[:, None]

    def lerp(a, b, t0, t1):
        return (t1 - at) / (t1 - t0) * a + (at - t0) / (t1 - t0) * b

    a1, a2, a3 = lerp(p[0], p[1], t[0], t[1]), lerp(p[1], p[2], t[1], t[2]), lerp(p[2], p[3], t[2], t[3])
    return lerp(lerp(a1, a2, t[0], t[2]), lerp(a2, a3, t[1], t[3]), t[1], t[2])
