"""``ttm infer MODEL.json [--format text|json|dot] [-o FILE] [--steps] [--explain ACTION ACTION]``: subtasks
and their temporal constraints, what each inference step did, or why two actions are related as they are."""

from __future__ import annotations

import argparse
import dataclasses
import json

from ttm.dot import steps_dot, structure_dot
from ttm.files import check_output, write_output
from ttm.inference import InferenceParams, explain, infer_with_trace
from ttm.model import TemporalTaskModel
from ttm.structure import TaskStructure
from ttm.text import steps_text, structure_text

from tasks.cli import UsageError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("infer", help="infer subtasks and temporal constraints from a model",
                       description=__doc__.split(":", 1)[1].strip())
    p.add_argument("model", metavar="MODEL.json", help="a model written by ttm learn")
    p.add_argument("--format", choices=("text", "json", "dot"), default="text",
                   help="text to read (default), json (ttm-structure/1) or dot (Graphviz: subtasks, threads, order)")
    p.add_argument("-o", "--output", metavar="FILE", help="write here (atomically) instead of stdout (-)")
    p.add_argument("--closure", action="store_true", help="list every implied subtask relation, not the reduction")
    p.add_argument("--explain", nargs=2, metavar="ACTION",
                   help='why two actions are related as they are, step by step (e.g. --explain "pour milk" "cut banana")')
    p.add_argument("--steps", action="store_true",
                   help="show what each of the five inference steps did (text, or --format dot to draw them)")
    add_inference_flags(p)
    p.set_defaults(run=run)


THRESHOLDS = {
    "support": "leave out actions shown in less than this share of the demonstrations' weight",
    "precedence_share": "step 1: a pair counts as mostly ordered when before/meets/after/met_by make this share of its observations",
    "contradiction": "step 1: an order reversed in this share of a pair's observations or more is contradictory and removed",
    "dominance": "steps 2-5: a relation is predominant above this share of the weight of the demonstrations showing both actions",
}
"""What each :class:`~ttm.inference.InferenceParams` threshold decides, for the command-line help."""


def add_inference_flags(p: argparse.ArgumentParser) -> None:
    """One ``--NAME`` flag per :class:`~ttm.inference.InferenceParams` field (``--precedence-share`` ...)."""
    for f in dataclasses.fields(InferenceParams):
        p.add_argument(f"--{f.name.replace('_', '-')}", type=float, default=None, dest=f.name, metavar="SHARE",
                       help=f"{THRESHOLDS.get(f.name, 'inference threshold')} (0-1, default {f.default})")


def inference_params(args: argparse.Namespace) -> dict[str, float]:
    """The inference parameters given on the command line (the flags of :func:`add_inference_flags`)."""
    return {f.name: getattr(args, f.name) for f in dataclasses.fields(InferenceParams) if getattr(args, f.name) is not None}


def run(args: argparse.Namespace) -> int:
    params = inference_params(args)
    if args.explain and (args.format != "text" or args.closure):
        raise UsageError("--explain prints text; --format and --closure apply to the structure")
    if args.steps and (args.format == "json" or args.closure or args.explain):
        raise UsageError("--steps prints text or dot; --explain, --closure and --format json apply without it")
    output = args.output or "-"
    check_output(output, "-o", [args.model], stdout=True)
    model = TemporalTaskModel.load(args.model)
    structure, trace = infer_with_trace(model, **params)
    if args.explain:
        text = explain(trace, *args.explain)
    elif args.steps:
        text = steps_dot(trace) if args.format == "dot" else steps_text(trace)
    else:
        text = _render(structure, args)
    write_output(output, text)
    return 0


def _render(structure: TaskStructure, args: argparse.Namespace) -> str:
    if args.format == "json":
        return json.dumps(structure.to_dict(closure=args.closure), indent=2) + "\n"
    if args.format == "dot":
        return structure_dot(structure)
    return structure_text(structure)
