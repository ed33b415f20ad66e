"""Regenerate the muesli dataset: ``python -m tasks.muesli.generate [--seed S] [--out DIR]``.

The 60 demonstrations follow the 60 subtask sequences of the paper's Table V exactly (17, 15, 10, 8, 5, 3,
1, 1), in table order (``take_00`` .. ``take_59``); hands (mirrored or not, per subtask) and times are
drawn from the spec with a seeded generator. The spec (``spec.json``) is the action design: per subtask a
``meets`` thread on one object (lift, then pour or hold, then place) and a ``hold`` that contains the
effective action of the other hand: ``hold bowl`` during each pour (it recurs in the three pour subtasks),
and the thread's own ``hold banana`` during ``cut banana``. Ground truth: cut banana before pour banana and
nothing else between subtasks, plus the intra-subtask relations of the spec.
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

from ttm.demonstration import Demonstration
from ttm.synthetic import TaskSpec, demonstrate, load_spec, random_variant, save_dataset

HERE = pathlib.Path(__file__).parent

TABLE_V: tuple[tuple[tuple[str, ...], int], ...] = (
    (("pour_cereals", "cut_banana", "pour_banana", "pour_milk"), 17),
    (("cut_banana", "pour_banana", "pour_cereals", "pour_milk"), 15),
    (("cut_banana", "pour_banana", "pour_milk", "pour_cereals"), 10),
    (("pour_milk", "pour_cereals", "cut_banana", "pour_banana"), 8),
    (("pour_cereals", "pour_milk", "cut_banana", "pour_banana"), 5),
    (("pour_milk", "cut_banana", "pour_banana", "pour_cereals"), 3),
    (("cut_banana", "pour_cereals", "pour_banana", "pour_milk"), 1),
    (("cut_banana", "pour_milk", "pour_cereals", "pour_banana"), 1),
)
"""The paper's Table V: subtask sequences and how often each was demonstrated (60 in all)."""

SEED = 5


def demonstrations(spec: TaskSpec, seed: int = SEED) -> list[Demonstration]:
    """The 60 demonstrations of Table V, in table order, seeded."""
    rng = np.random.default_rng(seed)
    orders = [order for order, count in TABLE_V for _ in range(count)]
    return [demonstrate(spec, random_variant(spec, rng, order), rng, f"take_{i:02d}") for i, order in enumerate(orders)]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m tasks.muesli.generate", description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=SEED)
    parser.add_argument("--out", type=pathlib.Path, default=HERE, help="dataset folder (default: this package)")
    args = parser.parse_args(argv)
    spec = load_spec(HERE / "spec.json")
    save_dataset(args.out, spec, demonstrations(spec, args.seed))


if __name__ == "__main__":
    main()
