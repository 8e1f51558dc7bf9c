"""KeyRig's demo job: ``python demo/run.py --out out`` (``make demo`` runs it in the bpy venv).

Writes ``basis-functions.png``: every basis family of the shared basis module.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "addon"))

from basis_plot import plot_basis_functions  # noqa: E402 (needs the path above)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "out", help="folder for the pictures")
    args = parser.parse_args(argv)
    print(plot_basis_functions(args.out / "basis-functions.png"))


if __name__ == "__main__":
    main()
