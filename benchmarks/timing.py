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


def print_ratio(
    name: str, seconds: float, floor_name: str, floor_seconds: float, target: float | None = None
) -> None:
    """One result line: the case's median time and its ratio to the floor measured in the same run,
    and, given a ``target`` ratio, whether the case meets it ("met" or "MISSED", never hidden)."""
    ratio = seconds / floor_seconds
    verdict = "" if target is None else f"   target <= {target:g}x: {'met' if ratio <= target else 'MISSED'}"
    print(f"  {name:<48} {seconds * 1e3:9.2f} ms   {ratio:8.2f}x {floor_name}{verdict}")
