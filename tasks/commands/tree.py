"""``ttm tree show|render LOG.jsonl [--tick N] [-o FILE]``: replay a behaviour-tree tick log.

``show`` prints the tree of one tick (default: the last) as text, with status, feedback messages and the
subtask selector's done/deferred marks; ``render`` draws it to a .dot, .svg or .png file (SVG and PNG
need Graphviz' ``dot``: ``apt-get install graphviz``). Logs are written by
``bt_nodes.ticklog.TickLogVisitor``.
"""

from __future__ import annotations

import argparse

from bt_nodes import display
from bt_nodes.ticklog import read_tick_log, record_at
from tasks.cli import UsageError
from ttm.files import check_output


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("tree", help="replay a behaviour-tree tick log as text or a drawing",
                       description=__doc__.split(":", 1)[1].strip())
    actions = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    show = actions.add_parser("show", help="print one tick of the log as a text tree")
    show.add_argument("log", metavar="LOG.jsonl", help="a tick log (ttm mission cleanup --tree-log)")
    show.add_argument("--tick", type=int, default=None, help="the tick to show (default: the last)")
    show.set_defaults(run=run_show)
    render = actions.add_parser("render", help="draw one tick of the log (.dot, .svg or .png)")
    render.add_argument("log", metavar="LOG.jsonl", help="a tick log (ttm mission cleanup --tree-log)")
    render.add_argument("--tick", type=int, default=None, help="the tick to draw (default: the last)")
    render.add_argument("-o", "--output", metavar="FILE", required=True, help="tree.svg, tree.png or tree.dot (written atomically)")
    render.set_defaults(run=run_render)


def _record(args: argparse.Namespace) -> dict:
    return record_at(read_tick_log(args.log), args.tick, args.log)


def run_show(args: argparse.Namespace) -> int:
    records = read_tick_log(args.log)
    record = record_at(records, args.tick, args.log)
    when = f", {record['sim_time']:.2f} s simulated" if "sim_time" in record else ""
    print(f"tick {record['tick']} (of {records[0]['tick']}..{records[-1]['tick']}){when}")
    print(display.text(record), end="")
    return 0


def run_render(args: argparse.Namespace) -> int:
    if not args.output.lower().endswith((".dot", ".svg", ".png")):
        raise UsageError(f"-o {args.output}: unknown format (use .dot, .svg or .png)")
    check_output(args.output, "-o", [args.log])
    record = _record(args)
    try:
        display.draw(record, args.output)
    except RuntimeError as e:  # no Graphviz, or dot failed
        raise UsageError(str(e)) from None
    return 0
