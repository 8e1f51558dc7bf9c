"""Build and validate the KeyRig extension zip with Blender's own extension tool.

Blender ships its builder/validator, ``blender_ext.py``, inside the bpy wheel; it runs with plain
Python, so this script finds it next to the installed ``bpy`` package without importing bpy (which
would write into the user's Blender config).  The repository keeps the manifest at the root and the
package in ``addon/``, so the sources are staged into a temporary directory first.

Usage: ``python tools/build_extension.py build [--output-dir dist]``
       ``python tools/build_extension.py validate ZIP``
"""

from __future__ import annotations

import argparse
import importlib.util
import shutil
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MANIFEST = ROOT / "blender_manifest.toml"
# Never shipped: caches, editor and VCS dot-files.
_IGNORED = shutil.ignore_patterns("__pycache__", "*.pyc", ".*")


def manifest() -> dict:
    """The parsed ``blender_manifest.toml``."""
    with MANIFEST.open("rb") as handle:
        return tomllib.load(handle)


def _scripts_dir() -> Path:
    """Blender's ``scripts`` folder: the running Blender's when bpy is already imported (a Blender
    binary keeps it outside any wheel), else the one inside the installed bpy wheel
    (``bpy/<ver>/scripts``)."""
    if (bpy := sys.modules.get("bpy")) is not None:
        return Path(bpy.utils.system_resource("SCRIPTS"))
    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.submodule_search_locations:
        raise SystemExit("bpy is not installed in this interpreter; run this from a bpy venv")
    package = Path(next(iter(spec.submodule_search_locations)))
    found = sorted(package.glob("*/scripts/addons_core/bl_pkg/cli/blender_ext.py"))
    if not found:
        raise SystemExit(f"blender_ext.py not found under {package}")
    return found[-1].parents[3]


def _blender_ext(*args: str) -> None:
    scripts = _scripts_dir()
    tool = scripts / "addons_core" / "bl_pkg" / "cli" / "blender_ext.py"
    tags = scripts / "modules" / "_bpy_internal" / "extensions" / "tags.py"
    completed = subprocess.run([sys.executable, str(tool), *args, f"--valid-tags={tags}"])
    if completed.returncode != 0:
        raise SystemExit(f"blender_ext.py {args[0]} failed with exit code {completed.returncode}")


def stage(destination: Path) -> Path:
    """Copy the manifest, ``addon/*`` and ``presets/`` into ``destination``, as the zip lays them out."""
    shutil.copy2(MANIFEST, destination / MANIFEST.name)
    shutil.copytree(ROOT / "addon", destination, ignore=_IGNORED, dirs_exist_ok=True)
    shutil.copytree(ROOT / "presets", destination / "presets", ignore=_IGNORED)
    return destination


def build(output_dir: Path) -> Path:
    """Build ``<output_dir>/keyrig-<version>.zip`` and return its path."""
    info = manifest()
    output_dir.mkdir(parents=True, exist_ok=True)
    target = output_dir / f"{info['id']}-{info['version']}.zip"
    with tempfile.TemporaryDirectory(prefix="keyrig-stage-") as staging:
        source = stage(Path(staging))
        _blender_ext("build", f"--source-dir={source}", f"--output-filepath={target}")
    return target


def validate(path: Path) -> None:
    """Run Blender's validator on a built zip or a source directory; raises on failure."""
    _blender_ext("validate", str(path))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    build_parser = commands.add_parser("build", help="build the extension zip")
    build_parser.add_argument("--output-dir", type=Path, default=ROOT / "dist")
    validate_parser = commands.add_parser("validate", help="validate a built zip")
    validate_parser.add_argument("path", type=Path)
    args = parser.parse_args(argv)
    if args.command == "build":
        print(build(args.output_dir))
    else:
        validate(args.path)


if __name__ == "__main__":
    main()
