"""``ttm report LOG.jsonl [--record frames/|run.gif|run.mp4] [--fps N] -o run.html``: the mission report page of
a logged run.

Reads a tick log (``ttm mission cleanup --tree-log``) and, optionally, the run's recording (``--record``),
and writes one self-contained HTML page: the attempts per arm on a timeline, the tree at any tick with the
selector's marks, the frames, the structure the selector ran and the summary. ``ttm mission cleanup
--report run.html`` writes the same page directly, with both cameras and the objects in the box.
"""

from __future__ import annotations

import argparse
import pathlib

from tasks.cli import UsageError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="write the HTML report page of a logged mission run",
                       description=__doc__.split(":", 1)[1].strip())
    p.add_argument("log", metavar="LOG.jsonl", help="the tick log of the run (ttm mission cleanup --tree-log)")
    p.add_argument("--record", metavar="REC", help="the run's recording: a folder of frames, a .gif or a .mp4")
    p.add_argument("--fps", type=float, default=None, help="frames per simulated second of the recording "
                   "(default: what ttm mission records, 10)")
    p.add_argument("-o", "--output", metavar="run.html", required=True, help="the page to write (atomically)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from bt_nodes.ticklog import read_tick_log
    from tasks.cleanup.record import FPS
    from tasks.report.page import from_log
    from ttm.files import write_atomic

    if not args.output.lower().endswith((".html", ".htm")):
        raise UsageError(f"-o {args.output}: give an .html file")
    if not pathlib.Path(args.output).absolute().parent.is_dir():
        raise UsageError(f"-o {args.output}: the folder {pathlib.Path(args.output).parent} does not exist")
    fps = FPS if args.fps is None else args.fps
    if not 0 < fps <= 1000:
        raise UsageError(f"--fps {args.fps}: give frames per second between 0 and 1000")
    if args.record and not pathlib.Path(args.record).exists():
        raise UsageError(f"--record {args.record}: no such file or folder")
    report, summary, structure, frames = from_log(read_tick_log(args.log), args.record, fps)
    title = f"ttm report {pathlib.Path(args.log).name}: {'SUCCEEDED' if summary['success'] else 'FAILED'}"
    write_atomic(args.output, report.html(summary, structure, frames, title=title))
    print(f"report: {args.output} ({len(report.ticks)} ticks, {len(report.timeline.spans)} attempts, {len(frames)} frames)")
    return 0
