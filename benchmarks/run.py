"""Run every benchmark (``benchmarks/bench_*.py``) in this process: ``make bench``.

Each prints medians and their ratios to a floor or a native Blender equivalent measured in the
same run, so the ratios hold on any machine even where the absolute times do not.
"""

from __future__ import annotations

import atexit
import importlib
import os
import shutil
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE), str(HERE.parent / "addon")]


def main() -> None:
    user = tempfile.mkdtemp(prefix="keyrig-bench-")
    # bpy reads this when first imported: the user's own Blender configuration stays untouched.
    os.environ["BLENDER_USER_RESOURCES"] = user
    # Registered first, so it runs last: after the extension is uninstalled (extension.py).
    atexit.register(shutil.rmtree, user, True)
    for path in sorted(HERE.glob("bench_*.py")):
        importlib.import_module(path.stem).run()


if __name__ == "__main__":
    main()
