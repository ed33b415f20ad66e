"""Dataset folders, read and written in one place: ``ground_truth.json`` (``ttm-structure/1``), an optional
``spec.json`` (``ttm-task-spec/1``) and the demonstrations, in ``demonstrations/<name>.json``.
"""

from __future__ import annotations

import json
import pathlib
from dataclasses import dataclass
from typing import Sequence

from ttm.demonstration import Demonstration, load_demonstrations
from ttm.errors import InputError
from ttm.files import read_json, write_atomic
from ttm.structure import TaskStructure
from ttm.synthetic.generate import ground_truth
from ttm.synthetic.spec import TaskSpec, load_spec


@dataclass(frozen=True)
class Dataset:
    """A folder of demonstrations with its ground truth (and, for synthetic data, the spec).

    Attributes:
        name: the folder's name.
        demonstrations: in file order.
        truth: the ground-truth structure (``ground_truth.json``, ``ttm-structure/1``).
        spec: the generator spec (``spec.json``) when there is one; erroneous-demonstration noise needs it.
    """

    name: str
    demonstrations: tuple[Demonstration, ...]
    truth: TaskStructure
    spec: TaskSpec | None = None


def load_dataset(folder: str | pathlib.Path) -> Dataset:
    """Read a dataset folder: ``ground_truth.json``, optional ``spec.json`` and the demonstrations in
    ``demonstrations/`` (or, without that folder, every other ``.json`` file of the folder).

    Every ground-truth action must occur in the demonstrations, and a spec must have the ground truth's
    actions.

    Raises:
        InputError: naming the folder or file at fault.
    """
    root = pathlib.Path(folder)
    if not root.is_dir():
        raise InputError(f"{root}: not a dataset folder")
    gt_file = root / "ground_truth.json"
    truth = load_truth(gt_file)
    spec = load_spec(root / "spec.json") if (root / "spec.json").exists() else None
    if (root / "demonstrations").is_dir():
        demos = load_demonstrations(root / "demonstrations")
    else:
        demos = [d for f in sorted(root.glob("*.json")) if f.name not in ("ground_truth.json", "spec.json")
                 for d in load_demonstrations(f)]
    if len(demos) < 1:
        raise InputError(f"{root}: no demonstrations")
    truth_actions = {a for s in truth.subtasks for a in s.actions}
    unseen = sorted(truth_actions - {a for d in demos for a in d.actions})
    if unseen:
        raise InputError(f"{gt_file}: action(s) {', '.join(map(repr, unseen))} appear in no demonstration of {root}")
    spec_actions = {a.name for s in spec.subtasks for a in s.actions} if spec else truth_actions
    if spec_actions != truth_actions:
        raise InputError(
            f"{root / 'spec.json'}: not the spec of {gt_file.name}: actions only in the spec: "
            f"{sorted(spec_actions - truth_actions)}, only in the ground truth: {sorted(truth_actions - spec_actions)}"
        )
    return Dataset(root.name, tuple(demos), truth, spec)


def load_truth(path: str | pathlib.Path) -> TaskStructure:
    """Read and check a ground-truth ``ttm-structure/1`` file.

    The document must be an object whose subtask relations form a DAG over its own subtasks.

    Raises:
        InputError: naming the file and what is wrong with it.
    """
    path = pathlib.Path(path)
    what = "not a valid ttm-structure/1 ground truth"
    if not path.exists():
        raise InputError(f"{path}: missing (a dataset folder holds its ground truth as a ttm-structure/1 file)")
    doc = read_json(path, "the ground truth")
    try:
        truth = TaskStructure.from_dict(doc)
    except InputError as e:
        raise InputError(f"{path}: {what}: {e}") from None
    return truth


def save_dataset(folder: str | pathlib.Path, spec: TaskSpec, demos: Sequence[Demonstration]) -> None:
    """Write a dataset folder: ``spec.json``, ``ground_truth.json`` (``ttm-structure/1``) and
    ``demonstrations/<name>.json``, one demonstration per file, each file written atomically.

    Stale ``demonstrations/*.json`` files from an earlier, larger run are removed.
    """
    root = pathlib.Path(folder)
    out = root / "demonstrations"
    out.mkdir(parents=True, exist_ok=True)
    names = {f"{d.name}.json" for d in demos}
    for old in out.glob("*.json"):
        if old.name not in names:
            old.unlink()
    for d in demos:
        write_atomic(out / f"{d.name}.json", json.dumps(d.to_dict(), indent=1) + "\n")
    write_atomic(root / "spec.json", json.dumps(spec.to_dict(), indent=1) + "\n")
    write_atomic(root / "ground_truth.json", json.dumps(ground_truth(spec).to_dict(), indent=1) + "\n")
