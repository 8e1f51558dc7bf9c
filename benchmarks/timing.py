"""Timing helpers shared by the benchmarks: medians of repeated runs, printed as ratios."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable


def median_seconds(function: Callable[[], object], repeat: int = 7) -> float:
    """The median wall time of ``repeat`` calls of ``function`` (one warm-up call first)."""
    function()
    samples = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def print_ratio(name: str, seconds: float, floor_name: str, floor_seconds: float) -> None:
    """One result line: the case's median time and its ratio to the floor measured in the same run."""
    print(f"  {name:<44} {seconds * 1e3:9.2f} ms   {seconds / floor_seconds:8.2f}x {floor_name}")
