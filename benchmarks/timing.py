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


def medians_in_turn(
    cases: dict[str, tuple[Callable[[], object], Callable[[], object]]], rounds: int = 7
) -> dict[str, float]:
    """Each case's median wall time, the cases taken in turn so that the machine's drift falls on
    all alike: `cases` maps a name to (prepare, timed); every round calls each case's prepare()
    untimed, then times its timed(). One warm-up round first."""
    samples: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(1 + rounds):
        for name, (prepare, timed) in cases.items():
            prepare()
            start = time.perf_counter()
            timed()
            samples[name].append(time.perf_counter() - start)
    return {name: statistics.median(values[1:]) for name, values in samples.items()}


def print_ratio(
    name: str, seconds: float, floor_name: str, floor_seconds: float, target: float | None = None
) -> None:
    """One result line: the case's median time and its ratio to the floor measured in the same run,
    and, given a ``target`` ratio, whether the case meets it ("met" or "MISSED", never hidden)."""
    ratio = seconds / floor_seconds
    verdict = "" if target is None else f"   target <= {target:g}x: {'met' if ratio <= target else 'MISSED'}"
    print(f"  {name:<48} {seconds * 1e3:9.2f} ms   {ratio:8.2f}x {floor_name}{verdict}")


def print_speedup(name: str, seconds: float, floor_name: str, floor_seconds: float, target: float) -> None:
    """One result line for a case that must beat the floor: its median time and how many times
    faster than the floor it is, and whether that meets ``target`` ("met" or "MISSED")."""
    speedup = floor_seconds / seconds
    verdict = "met" if speedup >= target else "MISSED"
    print(f"  {name:<48} {seconds * 1e3:9.2f} ms   {speedup:7.1f}x faster than {floor_name}"
          f"   target >= {target:g}x: {verdict}")
