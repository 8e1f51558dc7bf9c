"""Run every benchmark (``benchmarks/bench_*.py``) in this process: ``make bench``.

Each prints medians and their ratios to a floor or a native Blender equivalent measured in the
same run, so the ratios hold on any machine even where the absolute times do not.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE), str(HERE.parent / "addon"), str(HERE.parent / "tools")]

import installed  # noqa: E402 (needs the path above)


def main() -> None:
    installed.use_private_user_resources()
    for path in sorted(HERE.glob("bench_*.py")):
        importlib.import_module(path.stem).run()


if __name__ == "__main__":
    main()
