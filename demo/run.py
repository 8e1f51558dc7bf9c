"""KeyRig's demo job: ``python demo/run.py --out out`` (``make demo`` runs it in the bpy venv).

Installs the KeyRig built from this checkout into a private Blender user folder, then writes:
- ``basis-functions.png``: every basis family of the shared basis module;
- ``demo.blend``: a bouncing ball per interpolator, side by side, and three retimed balls behind;
  its scene "FFD" holds Suzanne bent by the notes' (2, 3, 4) Bernstein lattice, and "FFD Character"
  a character squashed by a bone through one shared cage, and "Wire Face" a head with two wires;
- ``interpolators.png``: each ball's height as Blender evaluates it;
- ``retiming.png``: a ball converted from 24 to 30 fps and one slowed in with pins, in real time;
- ``ffd.png``: the FFD scene rendered with Cycles on the CPU, denoised;
- ``ffd-character.png``: the scene "FFD Character": five objects under one shared cage, squashed
  by a bone (the squash is keyed over frames 1 to 24), beside a rest copy;
- ``wire.png``: the scene "Wire Face": a head with a brow wire raised and a lip wire bent into a
  smile, beside a rest copy;
- ``spatial-paths.png``: a figure eight through 8 uneven keys, per channel, uniform and centripetal
  3D paths, as Blender evaluates each (the three balls fly in front of the row in ``demo.blend``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT / "addon"), str(ROOT / "tools")]

import installed  # noqa: E402 (needs the path above)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "out", help="folder for the results")
    args = parser.parse_args(argv)
    installed.use_private_user_resources()
    import bpy

    from basis_plot import plot_basis_functions
    from ffd import build_ffd_scene, render_ffd
    from ffd_character import build_character_scene, render_character
    from interpolators import build_balls, plot_interpolators
    from retiming import build_retimed_balls, plot_retiming
    from spatial import build_flyers, plot_spatial_paths
    from wire_face import build_wire_scene, render_wire

    keyrig = installed.keyrig()
    print(plot_basis_functions(args.out / "basis-functions.png"))
    bpy.ops.wm.read_homefile(use_empty=True)
    balls = build_balls(keyrig)
    retimed = build_retimed_balls(keyrig)
    flyers = build_flyers(keyrig)
    bpy.context.scene.frame_end = 60
    ffd_scene = build_ffd_scene(keyrig)
    character_scene = build_character_scene(keyrig)
    wire_scene = build_wire_scene(keyrig)
    args.out.mkdir(parents=True, exist_ok=True)
    bpy.ops.wm.save_as_mainfile(filepath=str(args.out / "demo.blend"))
    print(args.out / "demo.blend")
    print(plot_interpolators(keyrig, balls, args.out / "interpolators.png"))
    print(plot_retiming(keyrig, retimed, args.out / "retiming.png"))
    print(plot_spatial_paths(keyrig, flyers, args.out / "spatial-paths.png"))
    print(render_ffd(ffd_scene, args.out / "ffd.png"))
    print(render_character(character_scene, args.out / "ffd-character.png"))
    print(render_wire(wire_scene, args.out / "wire.png"))


if __name__ == "__main__":
    main()
