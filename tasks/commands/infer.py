"""``ttm infer MODEL.json [--format text|json|dot] [-o FILE]``: subtasks and their temporal constraints."""

from __future__ import annotations

import argparse
import dataclasses
import json

from ttm.files import write_atomic
from ttm.inference import InferenceParams, infer
from ttm.model import TemporalTaskModel
from ttm.render import structure_dot, structure_text


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("infer", help="infer subtasks and temporal constraints from a model",
                       description=__doc__.split(":", 1)[1].strip())
    p.add_argument("model", metavar="MODEL.json")
    p.add_argument("--format", choices=("text", "json", "dot"), default="text")
    p.add_argument("-o", "--output", metavar="FILE", help="write here (atomically) instead of stdout")
    p.add_argument("--closure", action="store_true", help="list every implied subtask relation, not the reduction")
    for f in dataclasses.fields(InferenceParams):
        p.add_argument(f"--{f.name.replace('_', '-')}", type=float, default=None, dest=f.name,
                       help=f"inference threshold (default {f.default})")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    params = {f.name: getattr(args, f.name) for f in dataclasses.fields(InferenceParams) if getattr(args, f.name) is not None}
    structure = infer(TemporalTaskModel.load(args.model), **params)
    if args.format == "json":
        text = json.dumps(structure.to_dict(closure=args.closure), indent=2) + "\n"
    elif args.format == "dot":
        text = structure_dot(structure)
    else:
        text = structure_text(structure)
    if args.output:
        write_atomic(args.output, text)
    else:
        print(text, end="")
    return 0
