"""Array arguments of the numpy core modules, checked at the boundary: each check raises
ValueError whose message starts with the argument's name, as core.checks does for numbers (which
stays standard-library only, for the preset core)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


def array(value: npt.ArrayLike, name: str, shape: tuple[int | None, ...]) -> npt.NDArray[np.float64]:
    """A float64 array of the given shape (None: any length), every entry finite."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers, got {value!r}") from None
    if shape[0] is None and array.shape == (0,):
        array = array.reshape((0,) + shape[1:])
    if array.ndim != len(shape) or any(
        want is not None and got != want for got, want in zip(array.shape, shape)
    ):
        wanted = str(tuple("N" if size is None else size for size in shape)).replace("'", "")
        raise ValueError(f"{name} must have shape {wanted}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        bad = np.argwhere(~np.isfinite(array))[0]
        raise ValueError(f"{name} must be finite: {name}{bad.tolist()} is {array[tuple(bad)]}")
    return array
