"""``ttm mission sweep [--scenes N] [--objects MIN-MAX] [--seed S] [--scene-dir DIR] [--demos DIR] [--concurrent]
[--workers K | --ray [ADDRESS]] [--json FILE] [--plot FILE.png] [--report FILE.html]``: run many clean-up missions
and say how often, and why not, the robot succeeds.

Runs N missions over random scenes (each fixed by the seed and its index), or over every scene file in
``--scene-dir``, on local processes (``--workers``, default every core) or on Ray (``--ray`` starts a local
Ray, ``--ray ADDRESS`` joins a cluster, e.g. ``--ray auto``). Prints the success rate with its 95% Wilson
interval, failures by first reason, success by object count, success, time and attempts by number of
deferrals, and the wall-time distribution. ``--from FILE`` reads a sweep written by ``--json`` instead
of running one. Exit code 0 when every mission ran (failed or not), 1 when a mission raised or was lost,
2 for bad input.
"""

from __future__ import annotations

import argparse
import itertools
import os
import pathlib
import re

from tasks.cli import UsageError, progress
from ttm.files import check_output


def register(missions: argparse._SubParsersAction) -> None:
    """Add ``sweep`` to the ``ttm mission`` sub-commands."""
    from tasks.sweep.sweep import OBJECTS, SCENES

    p = missions.add_parser("sweep", help="run many clean-up missions: success rate, failure reasons, timing",
                            description=__doc__.split(":", 1)[1].strip())
    p.add_argument("--scenes", type=int, metavar="N",
                   help=f"missions (default {SCENES}; with --scene-dir: each file once, or N missions over them, jittered)")
    p.add_argument("--objects", metavar="MIN-MAX", help=f"object count of random scenes (default {OBJECTS[0]}-{OBJECTS[1]})")
    p.add_argument("--seed", type=int, default=0, help="fixes every mission of the sweep (default 0)")
    p.add_argument("--scene-dir", metavar="DIR", help="run the scene files (*.json) in DIR instead of random scenes")
    p.add_argument("--demos", metavar="DIR", help="demonstrations every mission learns from (default: each scene's own)")
    p.add_argument("--concurrent", action="store_true", help="missions run two independent subtasks at once, one per arm (ttm mission cleanup --concurrent)")
    engine = p.add_mutually_exclusive_group()
    engine.add_argument("--workers", type=int, metavar="K", help="local processes (default: the machine's cores)")
    engine.add_argument("--ray", nargs="?", const="", metavar="ADDRESS",
                        help="run on Ray: a local one, or the cluster at ADDRESS (e.g. auto); needs the ray extra")
    p.add_argument("--json", metavar="FILE", help="write the sweep (ttm-sweep/1) here")
    p.add_argument("--plot", metavar="FILE.png", help="draw success against object count, the reasons and the wall times")
    p.add_argument("--report", metavar="FILE.html", help="write an HTML report with each failed mission's re-run command")
    p.add_argument("--from", dest="load", metavar="FILE", help="read a ttm-sweep/1 file instead of running a sweep")
    p.set_defaults(run=run)


def parse_objects(text: str) -> tuple[int, int]:
    """``"2-8"`` as (2, 8), ``"5"`` as (5, 5).

    Raises:
        UsageError: for anything else, or a minimum below 1 or above the maximum.
    """
    m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", text)
    if not m:
        raise UsageError(f"--objects {text}: expected MIN-MAX (e.g. 2-8) or N")
    lo, hi = int(m[1]), int(m[2] or m[1])
    if not 1 <= lo <= hi:
        raise UsageError(f"--objects {text}: need 1 <= MIN <= MAX")
    return lo, hi


def check_outputs(args: argparse.Namespace) -> None:
    """Fail before any work when an output cannot be written where asked, or would overwrite an input or
    another output.

    Raises:
        UsageError, OutputError: naming the flag.
    """
    outputs = [(f, p) for f, p in (("--json", args.json), ("--plot", args.plot), ("--report", args.report)) if p]
    if args.plot and pathlib.Path(args.plot).suffix.lower() != ".png":
        raise UsageError(f"--plot {args.plot}: the figure is written as PNG; name a .png file")
    inputs = [p for p in (args.scene_dir, args.demos, args.load) if p]
    for flag, path in outputs:
        check_output(path, flag, inputs)
    for (f1, p1), (f2, p2) in itertools.combinations(outputs, 2):
        if os.path.realpath(p1) == os.path.realpath(p2):
            raise UsageError(f"{f2} {p2}: is also the {f1} file; name another file")


def engine_name(args: argparse.Namespace) -> str:
    """What ``--workers`` / ``--ray`` ask for, as the sweep's parameters name it.

    Raises:
        UsageError: for ``--workers`` below 1.
    """
    if args.ray is not None:
        return f"ray {args.ray or 'local'}"
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be >= 1, got {args.workers}")
    workers = args.workers or os.cpu_count() or 1
    return "1 process" if workers == 1 else f"{workers} workers"


def executor(args: argparse.Namespace):
    """The executor of ``--workers`` / ``--ray`` (a Ray one starts or joins Ray now).

    Raises:
        UsageError: for ``--ray`` without Ray installed.
    """
    from ttm.parallel import LocalExecutor

    if args.ray is None:
        return LocalExecutor(args.workers or os.cpu_count() or 1)
    from tasks.sweep.ray_executor import RayExecutor, RayUnavailable

    try:
        return RayExecutor(args.ray or None)
    except RayUnavailable as e:
        raise UsageError(f"--ray: {e}") from None


def run(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")  # read when mujoco is first imported; workers inherit it
    from tasks.sweep.report import plot, report, summary
    from tasks.sweep.stats import statistics
    from tasks.sweep.sweep import SCENES, Parameters, Sweep, plan_sweep, run_sweep
    from ttm.files import write_atomic

    check_outputs(args)
    if args.load:
        running = [f for f, v in (("--scenes", args.scenes), ("--objects", args.objects), ("--scene-dir", args.scene_dir),
                                  ("--demos", args.demos), ("--workers", args.workers), ("--ray", args.ray)) if v is not None]
        if running or args.concurrent or args.seed:
            raise UsageError(f"--from reads a finished sweep: {', '.join(running) or '--seed/--concurrent'} would not apply")
        sweep = Sweep.load(args.load)
    else:
        if args.scenes is not None and args.scenes < 1:
            raise UsageError(f"--scenes must be >= 1, got {args.scenes}")
        if args.seed < 0:
            raise UsageError(f"--seed must be >= 0, got {args.seed}")
        if args.objects and args.scene_dir:
            raise UsageError("--objects is for random scenes; the scene files of --scene-dir have their own objects")
        objects = parse_objects(args.objects) if args.objects else None
        params = Parameters(args.scenes or SCENES, objects, args.seed, args.scene_dir, args.demos, args.concurrent,
                            engine_name(args))
        plan = plan_sweep(params, scenes_given=args.scenes is not None)  # bad input fails before Ray starts
        engine = executor(args)
        try:
            sweep = run_sweep(plan, engine, _progress(len(plan.missions)))
        finally:
            close = getattr(engine, "close", None)
            if close:
                close()
    stats = statistics(sweep.records)
    print(summary(sweep, stats))
    if args.json:
        sweep.save(args.json)
    if args.plot:
        write_atomic(args.plot, plot(sweep, stats))
    if args.report:
        write_atomic(args.report, report(sweep, stats, args.report))
    return 1 if stats.errors else 0


def _progress(total: int):
    """Feeds :func:`tasks.cli.progress` one record at a time (the count of successes after the bar), or None
    when stderr is no terminal."""
    bar = progress("sweep", "mission")
    if bar is None:
        return None
    counts = {"done": 0, "succeeded": 0}

    def update(record) -> None:
        counts["done"] += 1
        counts["succeeded"] += record.success
        bar(counts["done"], total, f"{counts['succeeded']} succeeded")

    return update
