"""``ttm learn FILE_OR_DIR... -o MODEL.json [--model EXISTING.json] [--weight W] [--margin SECONDS]
[--bimacs [--fps N]]``: build or extend a temporal task model from demonstrations (``-o -``: to stdout)."""

from __future__ import annotations

import argparse
import sys

from ttm.allen import DEFAULT_MARGIN, MAX_MARGIN
from ttm.demonstration import BIMACS_FPS, MAX_FPS, MAX_WEIGHT, check_distinct, load_bimacs, load_demonstrations
from ttm.files import check_output, write_output
from ttm.model import TemporalTaskModel

from tasks.cli import UsageError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("learn", help="learn a temporal task model from demonstrations",
                       description=__doc__.split(":", 1)[1].strip())
    p.add_argument("inputs", nargs="+", metavar="FILE_OR_DIR", help="demonstration files or folders")
    p.add_argument("-o", "--output", required=True, metavar="MODEL.json",
                   help="where to write the model (atomically; - for stdout); may be the --model it extends")
    p.add_argument("--model", metavar="EXISTING.json", help="extend this model instead of starting empty")
    p.add_argument("--weight", type=float,
                   help=f"weight of every demonstration read, 0..{MAX_WEIGHT:g} (default: their own, else 1)")
    p.add_argument("--margin", type=float, help=f"soft Allen margin in seconds, 0..{MAX_MARGIN:g} (default {DEFAULT_MARGIN})")
    p.add_argument("--bimacs", action="store_true", help="inputs are KIT Bimanual Actions ground-truth files")
    p.add_argument("--fps", type=float, default=None, help=f"frame rate of bimacs files (default {BIMACS_FPS:g})")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if args.fps is not None and not args.bimacs:
        raise UsageError("--fps applies only with --bimacs")
    if args.fps is not None and not 0 < args.fps <= MAX_FPS:
        raise UsageError(f"--fps must be a positive number of frames per second up to {MAX_FPS:g}, got {args.fps}")
    if args.weight is not None and not 0 <= args.weight <= MAX_WEIGHT:
        raise UsageError(f"--weight must be a finite number >= 0 and <= {MAX_WEIGHT:g}, got {args.weight}")
    if args.margin is not None and not 0 <= args.margin <= MAX_MARGIN:
        raise UsageError(f"--margin must be a number of seconds >= 0 and <= {MAX_MARGIN:g}, got {args.margin}")
    check_output(args.output, "-o", args.inputs, stdout=True)  # --model may be the output: it is read first
    check_distinct(args.inputs)
    if args.model:
        model = TemporalTaskModel.load(args.model)
        if args.margin is not None and args.margin != model.margin:
            raise UsageError(f"{args.model}: the model uses margin {model.margin:g} s; --margin {args.margin:g} would mix two")
    else:
        model = TemporalTaskModel(DEFAULT_MARGIN if args.margin is None else args.margin)
    demos = []
    for path in args.inputs:  # read and validate everything before the model changes
        demos += load_bimacs(path, BIMACS_FPS if args.fps is None else args.fps) if args.bimacs else load_demonstrations(path)
    model.update(demos, args.weight)
    write_output(args.output, model.chunks())  # in chunks: the text of millions of edges is never held whole
    print(f"{args.output}: {len(model.actions)} actions from {model.n_demonstrations} demonstrations "
          f"(weight {model.total_weight:g}); added {len(demos)}", file=sys.stderr)
    return 0
