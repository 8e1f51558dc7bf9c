"""``blender -c keyrig ...``: retime and interpolate whole shot folders from the command line.

    blender -c keyrig retime-fps --from 24 --to 25 --output-dir delivered 'shots/**/*.blend'
    blender -c keyrig interpolate --mode MONOTONE --channels 'location*' --in-place shots/sh010.blend
    blender -c keyrig report 'shots/**/*.blend' --json report.json

``main`` is the command: it checks every argument and file it can before starting anything, then
starts one Blender per file, ``--jobs`` at a time.  That Blender (``job``) opens the file, runs
KeyRig's own operator on its scene (the Whole Scene scope for retiming), and saves it under a
temporary name, renamed into place only once the save succeeded, so an interrupted run never leaves
a half-written file under a final name.  Which files and where they go is ``core.pipeline``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import bpy

from . import interpolate, pipeline_job, preset_library, retime
from .core import pipeline, timing

COMMAND = "keyrig"

#: --snap's words for the retime operators' Sub-frames.
SNAP = {"keep": "KEEP", "snap": "SNAP", "snap-keep": "SNAP_KEEP_COLLIDING"}

#: The statuses a file ends with; a run succeeds when every file is written or checked.
SUCCEEDED = ("written", "checked")

#: Exit codes: every file succeeded; some did not; the arguments were refused (nothing was
#: started); the run was interrupted.
EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130

_POLL_SECONDS = 0.05


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be 1 or more, not {value}")
    return value


def _rate(text: str) -> float:
    try:
        value = float(text)
        timing.frame_rate(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a frame rate above 0, not {text!r}") from None
    return value


def _pivot(text: str) -> str | float:
    if text.lower() == "start":
        return "start"
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'start' or a frame number, not {text!r}") from None


def _enum_choice(identifiers: list[str]):
    def parse(text: str) -> str:
        value = text.upper().replace("-", "_")
        if value not in identifiers:
            raise argparse.ArgumentTypeError(f"{text!r} is not one of {', '.join(identifiers)}")
        return value

    return parse


def _add_rna_option(group, prop) -> None:
    """One option for an operator property: ``--catmull-rom-end REPEAT``, ``--broken/--no-broken``."""
    flag = "--" + prop.identifier.replace("_", "-")
    help_text = prop.description.replace("%", "%%")
    if prop.type == "ENUM":
        identifiers = [item.identifier for item in prop.enum_items]
        group.add_argument(flag, dest=prop.identifier, type=_enum_choice(identifiers), metavar="|".join(identifiers),
                           help=f"{help_text} (default {prop.default})")
    elif prop.type == "BOOLEAN":
        group.add_argument(flag, dest=prop.identifier, action=argparse.BooleanOptionalAction, default=None,
                           help=help_text)
    else:
        kind = int if prop.type == "INT" else float
        group.add_argument(flag, dest=prop.identifier, type=kind, metavar=kind.__name__.upper(),
                           help=f"{help_text} (default {prop.default:g})")


def _subcommand(commands, name: str, summary: str, writes: bool) -> argparse.ArgumentParser:
    command = commands.add_parser(name, help=summary, description=summary)
    command.add_argument("files", nargs="+", metavar="FILE",
                         help="a .blend file or a glob ('shots/**/*.blend': ** spans folders; quote it)")
    if writes:
        command.add_argument("--output-dir", metavar="DIR",
                             help="write the results here, mirroring the folders the files share")
        command.add_argument("--root", metavar="DIR",
                             help="the folder whose tree --output-dir mirrors (default: the deepest folder holding "
                             "every file; give it when a farm task processes one file of a tree)")
        command.add_argument("--in-place", action="store_true",
                             help="write each result over its file (never the default)")
        command.add_argument("--dry-run", action="store_true",
                             help="do everything but write: report what would change")
    command.add_argument("--json", metavar="REPORT", help="also write the report, file by file, as JSON")
    command.add_argument("--jobs", type=_positive_int, default=1, metavar="N",
                         help="files processed side by side, one Blender each (default 1)")
    return command


def _retime_arguments(command: argparse.ArgumentParser) -> None:
    command.add_argument("--snap", choices=tuple(SNAP), default=None,
                         help="keep keys on sub-frames (keep, the default), snap them to whole frames and refuse "
                         "collisions (snap), or snap but keep colliding keys where they land (snap-keep)")
    command.add_argument("--no-measure", dest="measure", action="store_false", default=None,
                         help="do not measure how far the retimed keys stray from the exact retimed motion")
    command.add_argument("--exclude", metavar="NAMES", help="objects to leave alone, comma-separated")
    command.add_argument("--preset", metavar="NAME",
                         help="a Retime preset ('Film 24 to PAL 25'); options given explicitly win over it")


def parser() -> argparse.ArgumentParser:
    """The command's arguments; the interpolation options are the operator's own properties."""
    top = argparse.ArgumentParser(
        prog=f"blender -c {COMMAND}",
        description="Retime and interpolate the animation of many .blend files, unattended. Each file is "
        "processed in a Blender of its own and saved under a temporary name, renamed into place only "
        "once saved.",
        epilog="Exit status: 0 when every file succeeded, 1 when any failed or was skipped, 2 for bad "
        "arguments (nothing was started), 130 when interrupted.")
    commands = top.add_subparsers(dest="command", metavar="COMMAND", required=True)

    fps = _subcommand(commands, "retime-fps", "Convert every file's scene to another frame rate, keeping the "
                      "motion in real time (the Whole Scene retime).", writes=True)
    fps.add_argument("--from", dest="fps_from", type=_rate, metavar="FPS",
                     help="the rate the animation was made at (default: the file's scene rate; a file whose "
                     "scene runs at another rate is skipped)")
    fps.add_argument("--to", dest="fps_to", type=_rate, metavar="FPS", help="the rate to convert to")
    fps.add_argument("--pivot", type=_pivot, metavar="start|FRAME",
                     help="the frame that stays where it is: the scene's start (the default) or a frame")
    _retime_arguments(fps)

    scale = _subcommand(commands, "retime-scale", "Scale every file's timing about a pivot frame (the Whole "
                        "Scene retime).", writes=True)
    scale.add_argument("--factor", type=float, metavar="F",
                       help="new duration over old: 1.25 makes the motion 25%% longer")
    scale.add_argument("--pivot", type=float, metavar="FRAME",
                       help="the frame that stays where it is (default: the scene's start)")
    _retime_arguments(scale)

    curves = _subcommand(commands, "interpolate", "Write an interpolator's curve as native keys on the "
                         "matching objects' F-curves.", writes=True)
    operator = bpy.ops.keyrig.interpolate.get_rna_type().properties
    curves.add_argument("--mode", type=_enum_choice([item.identifier for item in operator["mode"].enum_items]),
                        metavar="MODE", help="the curve family: " + ", ".join(interpolate.MODE_OPTIONS))
    options = curves.add_argument_group("mode options (each mode takes only its own)")
    for name in dict.fromkeys(name for names in interpolate.MODE_OPTIONS.values() for name in names):
        _add_rna_option(options, operator[name])
    curves.add_argument("--objects", default="*", metavar="GLOB",
                        help="the objects whose animation changes, by name (* and ? are wildcards; default all)")
    curves.add_argument("--channels", default="", metavar="GLOB",
                        help="only the F-curves whose data path or channel matches: location, location[2], "
                        "'pose.bones[\"arm*\"].*' (default all)")
    curves.add_argument("--preset", metavar="NAME",
                        help="an Interpolation preset ('Snappy'); options given explicitly win over it")

    _subcommand(commands, "report", "Write nothing: list each file's frame rate, range, actions, F-curves, "
                "keys, NLA strips and KeyRig FFDs, and what KeyRig would refuse in it.", writes=False)
    return top


@dataclass
class Run:
    """A command checked and ready: its files, their destinations, and what each Blender runs."""

    command: str
    jobs: list[pipeline.Job]
    processes: int
    root: Path
    """The folder the files' names are shown (and their outputs mirrored) from."""
    operator: str = ""
    properties: dict = field(default_factory=dict)
    objects: str = "*"
    dry_run: bool = False
    report_path: Path | None = None


def _preset_values(family: preset_library.Family, name: str, operator: str) -> dict:
    """What preset ``name`` sets on ``keyrig.<operator>`` (ValueError listing the presets if there is none)."""
    known = preset_library.names(family)
    if name not in known:
        raise ValueError(f"--preset: there is no {family.label} preset {name!r} (presets: {', '.join(known)})")
    properties = getattr(bpy.ops.keyrig, operator).get_rna_type().properties
    values = preset_library.load(family, name).values
    return {key: value for key, value in values.items() if key in properties and key != "scope"}


def _retime_properties(args: argparse.Namespace) -> tuple[str, dict]:
    operator = "retime_fps" if args.command == "retime-fps" else "retime_scale"
    properties = _preset_values(retime.PRESETS, args.preset, operator) if args.preset else {}
    if args.command == "retime-fps":
        if isinstance(args.pivot, float):
            properties.update(pivot_from="FRAME", pivot=args.pivot)
        elif args.pivot == "start":
            properties.update(pivot_from="START")
    elif args.pivot is not None:
        properties["pivot"] = args.pivot
    explicit = {name: getattr(args, name, None) for name in ("fps_from", "fps_to", "factor", "measure", "exclude")}
    properties.update({name: value for name, value in explicit.items() if value is not None})
    if args.snap is not None:
        properties["subframes"] = SNAP[args.snap]
    if args.command == "retime-fps" and "fps_to" not in properties:
        raise ValueError("retime-fps needs --to FPS (or a --preset that sets it)")
    if args.command == "retime-scale":
        if "factor" not in properties:
            raise ValueError("retime-scale needs --factor F (or a --preset that sets it)")
        try:
            timing.AffineMap(properties["factor"])
        except ValueError as error:
            raise ValueError(f"--{error}") from None
    properties["scope"] = "SCENE"
    return operator, properties


def _interpolate_properties(args: argparse.Namespace) -> dict:
    properties = (_preset_values(interpolate.PRESETS, args.preset, "interpolate") if args.preset else {})
    if args.mode is not None:
        properties["mode"] = args.mode
    if "mode" not in properties:
        raise ValueError("interpolate needs --mode MODE (or a --preset that sets it)")
    mode = properties["mode"]
    given = {name: getattr(args, name) for names in interpolate.MODE_OPTIONS.values() for name in names
             if getattr(args, name) is not None}
    foreign = sorted(set(given) - set(interpolate.MODE_OPTIONS[mode]))
    if foreign:
        def flags(names) -> str:
            return ", ".join("--" + name.replace("_", "-") for name in names)

        raise ValueError(f"{flags(foreign)}: not an option of --mode {mode} "
                         f"(its options: {flags(interpolate.MODE_OPTIONS[mode]) or 'none'})")
    properties.update(given)
    properties.update(scope="OBJECTS", channels=args.channels)
    return properties


def prepare(args: argparse.Namespace) -> Run:
    """Check everything that can be checked before any file is opened; ValueError naming the
    argument otherwise."""
    writes = args.command != "report" and not getattr(args, "dry_run", False)
    files = pipeline.expand(args.files)
    output_dir = getattr(args, "output_dir", None)
    root = getattr(args, "root", None)
    jobs = pipeline.plan(files, output_dir, getattr(args, "in_place", False), writes, root)
    if writes and output_dir is not None:
        pipeline.check_writable(output_dir)
    run = Run(args.command, jobs, args.jobs, pipeline.input_root(files, root), dry_run=getattr(args, "dry_run", False),
              report_path=Path(args.json).resolve() if args.json else None)
    if run.report_path is not None:
        if run.report_path in {job.output for job in jobs} | {job.source for job in jobs}:
            raise ValueError(f"--json: {args.json} is one of the files")
        pipeline.check_writable(run.report_path.parent, "--json")
    if args.command in ("retime-fps", "retime-scale"):
        run.operator, run.properties = _retime_properties(args)
    elif args.command == "interpolate":
        run.operator, run.properties, run.objects = "interpolate", _interpolate_properties(args), args.objects
    return run


def main(argv: list[str]) -> int:
    """The command ``blender -c keyrig``: its exit code."""
    try:
        args = parser().parse_args(argv)
    except SystemExit as stop:  # --help, or argparse's own usage error (already printed)
        return stop.code if isinstance(stop.code, int) else EXIT_USAGE
    try:
        run = prepare(args)
    except ValueError as error:
        print(f"keyrig: error: {error}; nothing was done", file=sys.stderr)
        return EXIT_USAGE
    return execute(run)


# --- The run: one Blender per file ----------------------------------------------------------------

def _checked_before_opening(job: pipeline.Job) -> dict | None:
    """The result of a file refused without starting Blender (None when it must be opened)."""
    if pipeline.in_use(job.source):
        return pipeline_job.result(job, "skipped", f"a Blender is saving it ({job.source.name}@ exists)")
    if job.output is not None and job.output != job.source and pipeline.in_use(job.output):
        return pipeline_job.result(job, "skipped", f"a Blender is saving its output ({job.output.name}@ exists)")
    try:
        saved = pipeline.saved_version(pipeline.read_header(job.source)[0])
    except OSError as error:
        return pipeline_job.result(job, "failed", f"cannot be read ({error.strerror or error})")
    except ValueError as error:
        return pipeline_job.result(job, "failed", str(error).removeprefix("header: "))
    if saved is not None and saved > tuple(bpy.app.version_file[:2]):
        return pipeline_job.newer(job, saved)
    return None


def blender_command(code: str) -> list[str]:
    """The command that runs Python ``code`` in a fresh Blender with KeyRig enabled: the binary
    running this one, in the background, or this Python with the bpy module (which enables no
    extension by itself)."""
    package = __package__
    code = f"import addon_utils; addon_utils.check({package!r})[1] or addon_utils.enable({package!r}); {code}"
    if bpy.app.binary_path:
        return [bpy.app.binary_path, "-b", "--python-expr", code]
    return [sys.executable, "-c", "import bpy; " + code]


@dataclass
class _Running:
    index: int
    job: pipeline.Job
    process: subprocess.Popen
    result_path: Path
    log_path: Path
    started: float


@contextlib.contextmanager
def _interrupts() -> Iterator[list[int]]:
    """SIGINT and SIGTERM noted (in the list yielded) instead of killing the run mid-file."""
    caught: list[int] = []
    handlers = {number: signal.signal(number, lambda received, frame: caught.append(received))
                for number in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield caught
    finally:
        for number, handler in handlers.items():
            # None: a handler Python did not install (Blender's own), which it cannot put back;
            # the command ends Blender's run anyway.
            signal.signal(number, signal.SIG_DFL if handler is None else handler)


def _start(run: Run, index: int, job: pipeline.Job, scratch: Path) -> _Running:
    spec = scratch / f"{index}.json"
    result_path, log_path = scratch / f"{index}.result.json", scratch / f"{index}.log"
    spec.write_text(json.dumps({
        "command": run.command, "operator": run.operator, "properties": run.properties, "objects": run.objects,
        "source": str(job.source), "output": str(job.output) if job.output else None, "result": str(result_path),
    }))
    with open(log_path, "wb") as log:
        # A session of its own: Ctrl+C in the terminal reaches this process, which stops the files.
        code = f"import importlib; importlib.import_module({pipeline_job.__name__!r}).job({str(spec)!r})"
        process = subprocess.Popen(blender_command(code), stdin=subprocess.DEVNULL, stdout=log,
                                   stderr=subprocess.STDOUT, start_new_session=True)
    return _Running(index, job, process, result_path, log_path, time.monotonic())


def _finished(running: _Running) -> dict:
    seconds = round(time.monotonic() - running.started, 3)
    try:
        result = json.loads(running.result_path.read_text())
    except (OSError, ValueError):
        lines = running.log_path.read_text(errors="replace").strip().splitlines()[-5:]
        result = pipeline_job.result(running.job, "failed", f"Blender stopped (exit code {running.process.returncode}) "
                         "before finishing: " + (" | ".join(lines) or "it printed nothing"))
    result["processing_seconds"] = result.pop("seconds", None)
    result["seconds"] = seconds
    return result


def _stop(running: _Running) -> None:
    running.process.terminate()
    try:
        running.process.wait(timeout=10)
    except subprocess.TimeoutExpired:
        running.process.kill()
        running.process.wait()
    if running.job.output is not None:
        for path in pipeline.temporary_paths(running.job.output):
            path.unlink(missing_ok=True)


def _line(index: int, total: int, result: dict, root: Path) -> str:
    name = os.path.relpath(result["input"], root)
    text = f"[{index + 1:>{len(str(total))}}/{total}] {result['status']:<7} {name}"
    details = []
    if result.get("reason"):
        details.append(result["reason"])
    if "keys_moved" in result:
        details.append(f"{result['keys_moved']:,} keys moved")
    if result.get("strips_moved"):
        details.append(f"{result['strips_moved']} NLA strip{'s' if result['strips_moved'] != 1 else ''} moved")
    if "keys_changed" in result:
        details.append(f"{result['keys_changed']:,} keys changed")
    if result.get("max_deviation") is not None:
        details.append(f"max deviation {result['max_deviation']:.3g}")
    if result.get("skipped_channels"):
        details.append(f"{len(result['skipped_channels'])} channels skipped")
    if "scene" in result:
        details.append(_scene_text(result["scene"]))
    text += (": " + "; ".join(details) if details else "")
    return text + (f" ({result['seconds']:.1f} s)" if "seconds" in result else "")


def _scene_text(scene: dict) -> str:
    text = (f"{scene['fps']:g} fps, frames {scene['range'][0]}-{scene['range'][1]}, {scene['actions']} actions, "
            f"{scene['fcurves']} F-curves, {scene['keys']:,} keys, {scene['nla_strips']} NLA strips, "
            f"{scene['ffds']} KeyRig FFDs")
    return text + "".join(f"; {refusal}" for refusal in scene["refusals"])


def execute(run: Run, out=None) -> int:
    """Process every file of ``run``, printing a line per file; the exit code."""
    out = out or sys.stdout
    terminal = sys.stderr.isatty()
    total = len(run.jobs)
    results: list[dict | None] = [None] * total
    count = pipeline.Count(total)
    started = time.monotonic()
    pending = list(enumerate(run.jobs))
    running: list[_Running] = []

    def done(index: int, result: dict) -> None:
        results[index] = result
        count.add(result["status"] in SUCCEEDED, time.monotonic() - started)
        if terminal:
            sys.stderr.write("\r\x1b[K")
        print(_line(index, total, result, run.root), file=out, flush=True)
        if terminal and count.done < total:
            sys.stderr.write(count.status())
            sys.stderr.flush()

    with tempfile.TemporaryDirectory(prefix="keyrig-batch-") as scratch, _interrupts() as interrupted:
        while (pending or running) and not interrupted:
            while pending and len(running) < run.processes:
                index, job = pending.pop(0)
                refused = _checked_before_opening(job)
                if refused is not None:
                    done(index, refused)
                else:
                    running.append(_start(run, index, job, Path(scratch)))
            for each in [each for each in running if each.process.poll() is not None]:
                running.remove(each)
                done(each.index, _finished(each))
            time.sleep(_POLL_SECONDS)
        for each in running:
            _stop(each)
            results[each.index] = pipeline_job.result(each.job, "interrupted", "stopped before it was written")
    if interrupted:
        for index, job in enumerate(run.jobs):
            if results[index] is None:
                results[index] = pipeline_job.result(job, "interrupted", "not started")
    if terminal:
        sys.stderr.write("\r\x1b[K")
    succeeded = sum(result["status"] in SUCCEEDED for result in results)
    summary = f"keyrig {run.command}: {succeeded} of {total} files " + (
        "written" if run.command != "report" and not run.dry_run else "checked")
    if interrupted:
        summary += f"; interrupted, {sum(result['status'] == 'interrupted' for result in results)} not finished"
    print(summary + f" in {pipeline.duration(time.monotonic() - started)}", file=out, flush=True)
    if run.report_path is not None:
        _write_report(run, results, time.monotonic() - started)
    if interrupted:
        return EXIT_INTERRUPTED
    return EXIT_OK if succeeded == total else EXIT_FAILED


def _write_report(run: Run, results: list[dict], seconds: float) -> None:
    report = {
        "command": run.command, "blender": bpy.app.version_string, "dry_run": run.dry_run,
        "operator": run.operator and f"keyrig.{run.operator}", "properties": run.properties,
        "seconds": round(seconds, 3), "files": results,
    }
    run.report_path.parent.mkdir(parents=True, exist_ok=True)
    partial = run.report_path.with_name(f".{run.report_path.name}.keyrig-{os.getpid()}.tmp")
    partial.write_text(json.dumps(report, indent=2))
    os.replace(partial, run.report_path)


#: It registers no classes, only the command.
CLASSES = ()
_handle = None


def register() -> None:
    global _handle
    _handle = bpy.utils.register_cli_command(COMMAND, main)


def unregister() -> None:
    global _handle
    if _handle is not None:
        bpy.utils.unregister_cli_command(_handle)
        _handle = None
