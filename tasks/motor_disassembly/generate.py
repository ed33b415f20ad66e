"""Regenerate the motor disassembly dataset: ``python -m tasks.motor_disassembly.generate [--seed S] [--out DIR]``.

The task (``spec.json``): the motor housing and the gearbox lid come off in either order. Each is a bimanual
subtask: one hand holds the motor (or the gearbox) while the other unscrews the part, lifts it off and
places it down (``unscrew X`` meets ``lift X`` meets ``place X``; ``hold`` contains ``unscrew X`` and
overlaps ``lift X``, i.e. the holding hand lets go while the part comes off). No precedence between them.

The valid set is every demonstration :func:`ttm.synthetic.valid_demonstrations` yields, 216 of them:

    2 subtask orders (housing first or lid first)
  x 2 hand assignments of the housing subtask (left holds / right holds)
  x 2 hand assignments of the lid subtask
  x 3 unscrew durations of the housing (2, 3, 4 s: two, three or four screws)
  x 3 unscrew durations of the lid (2, 3, 4 s)
  x 3 pauses between the subtasks (0.5, 1, 2 s)
  = 2 x 4 x 9 x 3 = 216.

The other times (lift and place 1-3 s, the hold's start and end, the 0-0.15 s gaps of ``meets``) are drawn
per demonstration with a seeded generator.
"""

from __future__ import annotations

import argparse
import pathlib

from ttm.synthetic import load_spec, save_dataset, valid_demonstrations

HERE = pathlib.Path(__file__).parent
SEED = 216


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m tasks.motor_disassembly.generate", description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=SEED)
    parser.add_argument("--out", type=pathlib.Path, default=HERE, help="dataset folder (default: this package)")
    args = parser.parse_args(argv)
    spec = load_spec(HERE / "spec.json")
    save_dataset(args.out, spec, list(valid_demonstrations(spec, args.seed)))


if __name__ == "__main__":
    main()
