"""The fault suite's cost, printed after the run: how long the case processes took."""

from __future__ import annotations


def pytest_terminal_summary(terminalreporter) -> None:
    seconds = [value for reports in terminalreporter.stats.values() for report in reports
               if getattr(report, "when", None) == "call"
               for key, value in getattr(report, "user_properties", ()) if key == "case_seconds"]
    if seconds:
        terminalreporter.write_line(
            f"fault cases: {len(seconds)} processes, {sum(seconds):.0f} s of process time, "
            f"{sum(seconds) / len(seconds):.2f} s each on average, the slowest {max(seconds):.1f} s")
