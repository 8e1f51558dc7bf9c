"""Copy PNGs into a folder small enough for the README: a 256-colour palette (screenshots and plots
have few colours, so this is all but lossless) and, with ``--width``, scaled down to at most that
many pixels wide.  Screenshots keep their size, so every label stays readable at 1:1.  Renders,
whose smooth shading a palette would band, go with ``--photo`` into JPEGs (``name.jpg``).

Usage: python tools/small_png.py [--width PIXELS] [--photo] SOURCE.png... DESTINATION_FOLDER
Runs in a bpy venv, whose matplotlib brings Pillow.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from PIL import Image

COLOURS = 256
#: JPEG quality for renders: no visible artefacts on soft shading, tens of kilobytes at 1200 wide.
PHOTO_QUALITY = 90


def small_png(source: Path, destination: Path, width: int | None = None, photo: bool = False) -> int:
    """Write ``source`` to ``destination`` as a palette PNG (on white where it is transparent), or
    with `photo` as a JPEG, at most ``width`` pixels wide; returns the new file's size in bytes."""
    with Image.open(source) as image:
        picture = Image.alpha_composite(Image.new("RGBA", image.size, "white"), image.convert("RGBA")).convert("RGB")
    if width is not None and picture.width > width:
        picture = picture.resize((width, round(picture.height * width / picture.width)), Image.Resampling.LANCZOS)
    if photo:
        picture.save(destination, quality=PHOTO_QUALITY, optimize=True)
    else:
        palette = picture.quantize(colors=COLOURS, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
        palette.save(destination, optimize=True)
    return destination.stat().st_size


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, help="scale wider pictures down to this many pixels")
    parser.add_argument("--photo", action="store_true", help="write JPEGs, for renders")
    parser.add_argument("sources", type=Path, nargs="+")
    parser.add_argument("destination", type=Path)
    args = parser.parse_args(argv)
    for source in args.sources:
        target = args.destination / (source.with_suffix(".jpg").name if args.photo else source.name)
        size = small_png(source, target, args.width, args.photo)
        print(f"{target}: {size // 1024} KB")


if __name__ == "__main__":
    main()
