"""The inputs of the bit-identity test: the shipped datasets and 200 seeded random task specs.

``python -m tests.ttm.structure_cases`` rewrites ``fixtures/structures.json`` from the current code; it was
run once before inference became step functions, so the test compares against that code's outputs. Only
regenerate it for a deliberate change of results, and say here and in the commit which cases changed and why.

Deliberate changes since then: ``bimacs_cereals/*`` (the real KIT takes), by step 4's rule for shared
actions (:func:`ttm.inference.split_subtasks`): the thread ``lift -> pour -> place cuttingboard`` was
copied into four subtasks as the hub of a split and is now in one. No other case changed.
"""

from __future__ import annotations

import hashlib
import json
import pathlib
from typing import Iterator

import numpy as np

from ttm.demonstration import load_demonstrations
from ttm.inference import infer
from ttm.model import TemporalTaskModel
from ttm.synthetic import TaskSpec, sample_demonstrations

ROOT = pathlib.Path(__file__).resolve().parents[2]
FIXTURE = pathlib.Path(__file__).parent / "fixtures" / "structures.json"
# The real KIT takes live in shared/ beside the checkout (CI), or two levels up from a worktree.
BIMACS = next((d / "shared" / "data" / "bimacs_cereals" for d in (ROOT.parent, ROOT.parent.parent)
               if (d / "shared" / "data" / "bimacs_cereals").is_dir()), ROOT.parent / "shared" / "data" / "bimacs_cereals")
COUPLINGS = ("equals", "starts", "finishes", "during", "overlaps", "contains", "started_by", "finished_by", "overlapped_by")
PARAMS = ({}, {"support": 0.0}, {"contradiction": 0.3, "dominance": 0.4})
"""Each dataset is inferred with the defaults and two other threshold settings."""
FULL = ("cleanup", "cleanup_synthetic", "muesli")
"""Cases whose whole structure is stored besides its hash (readable diffs when one changes)."""


def datasets() -> Iterator[tuple[str, list]]:
    """The shipped demonstration sets (and the real bimacs takes where they exist)."""
    cleanup = ROOT / "tasks" / "cleanup" / "demonstrations"
    yield "cleanup", load_demonstrations(cleanup)
    yield "cleanup_synthetic", [d for f in sorted(cleanup.glob("synthetic_*.json")) for d in load_demonstrations(f)]
    yield "five_objects", load_demonstrations(ROOT / "tasks" / "cleanup" / "examples" / "five_objects" / "demonstrations")
    yield "muesli", load_demonstrations(ROOT / "tasks" / "muesli" / "demonstrations")
    yield "motor_disassembly", load_demonstrations(ROOT / "tasks" / "motor_disassembly" / "demonstrations")
    if BIMACS.is_dir():
        yield "bimacs_cereals", load_demonstrations(BIMACS)


def random_spec(rng: np.random.Generator) -> TaskSpec:
    """A task of 2-5 subtasks, each a lift-use-place thread, some held by the other hand (or a shared hold)."""
    k = int(rng.integers(2, 6))
    shared_hold = rng.random() < 0.2
    subtasks = []
    for s in range(k):
        o = f"obj{s}"
        thread = [("lift", [1, 2]), ("use", [1.5, 3]), ("place", [1, 2])]
        actions = [{"verb": verb, "object": o, "duration": d} for verb, d in thread]
        constraints = [
            {"from": f"{x} {o}", "relation": "meets", "to": f"{y} {o}"} for (x, _), (y, _) in zip(thread, thread[1:])
        ]
        coupling = COUPLINGS[int(rng.integers(len(COUPLINGS)))] if rng.random() < 0.6 else None
        if coupling:
            base = "base" if shared_hold else f"base{s}"
            actions.append({"verb": "hold", "object": base, "duration": [1.5, 6]})
            constraints.append({"from": f"hold {base}", "relation": coupling, "to": f"use {o}"})
        subtasks.append({"name": f"t{s}", "actions": actions, "constraints": constraints})
    precedence = [
        {"from": f"t{a}", "relation": "before", "to": f"t{b}"}
        for a in range(k) for b in range(a + 1, k) if rng.random() < 0.3
    ]
    return TaskSpec.from_dict({"format": "ttm-task-spec/1", "name": "random", "subtasks": subtasks, "precedence": precedence})


def random_cases(n: int = 200, seed: int = 20261215) -> Iterator[tuple[str, list]]:
    """``n`` random specs, each sampled into 3 to 40 demonstrations (few demonstrations keep chance orders)."""
    rng = np.random.default_rng(seed)
    for k in range(n):
        spec = random_spec(rng)
        yield f"random_{k:03d}", sample_demonstrations(spec, int(rng.choice([3, 8, 20, 40])), seed=k)


def structure_document(model: TemporalTaskModel, params: dict) -> dict:
    """The ``ttm-structure/1`` document of inference, plus the step-1 removals (text output shows them)."""
    s = infer(model, **params)
    return {**s.to_dict(), "removed_precedences": [list(p) for p in s.removed_precedences]}


def digest(document: dict) -> str:
    return hashlib.sha256(json.dumps(document, sort_keys=True).encode()).hexdigest()[:16]


def cases() -> Iterator[tuple[str, TemporalTaskModel, dict]]:
    for name, demos in datasets():
        model = TemporalTaskModel()
        model.update(demos)
        for k, params in enumerate(PARAMS):
            yield f"{name}/{k}", model, params
    for name, demos in random_cases():
        model = TemporalTaskModel()
        model.update(demos)
        yield name, model, {}


def compute() -> dict:
    hashes, full = {}, {}
    for name, model, params in cases():
        document = structure_document(model, params)
        hashes[name] = digest(document)
        if name.split("/")[0] in FULL and name.endswith("/0"):
            full[name] = document
    return {"hashes": hashes, "structures": full}


if __name__ == "__main__":
    FIXTURE.parent.mkdir(exist_ok=True)
    FIXTURE.write_text(json.dumps(compute(), indent=1, sort_keys=True) + "\n")
    print(f"wrote {FIXTURE}")
