"""Views of a tree for debugging: text and DOT, of a live tree or of a tick log record.

Both views start from a :func:`~bt_nodes.ticklog.snapshot` (a live tree is snapshotted first), so a
replayed log looks exactly like the tree did. The children of an
:class:`~bt_nodes.AdmissibleSubtaskSelector` carry the selector's marks::

    {o} clean up [*] -- soy_milk running; deferred: cereal_bars (not visible)
        {-} cereal_bars {deferred: not visible; attempt 1/3} [x] -- not visible
        {-} soy_milk [*]
        {-} rusk {waits for soy_milk} [-]

* :func:`text`: py_trees' ``unicode_tree`` (with status and feedback) over a replay of the snapshot;
* :func:`dot`: Graphviz DOT in py_trees' shapes and colours, the border showing the status, with the
  precedence DAG drawn as dashed blue edges between the selector's children;
* :func:`render`: a ``.dot`` file, or ``.svg``/``.png`` through Graphviz' ``dot`` program
  (``apt-get install graphviz``).
"""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import typing

import py_trees
from py_trees.common import Status

from bt_nodes.ticklog import snapshot
from ttm.files import write_atomic

Record = dict[str, typing.Any]


def _record(tree: py_trees.behaviour.Behaviour | Record) -> Record:
    return snapshot(tree) if isinstance(tree, py_trees.behaviour.Behaviour) else tree


def marks(record: Record) -> dict[str, str]:
    """Behaviour id -> the selector's mark for each child of an AdmissibleSubtaskSelector."""
    out = {}
    behaviours = record["behaviours"]
    for node in behaviours.values():
        state = node.get("data", {}).get("Subtasks")
        if not state:
            continue
        done = state["done"]
        before: dict[str, list[str]] = {}
        for a, b in state["precedence"]:
            before.setdefault(b, []).append(a)
        for child_id in node.get("children", ()):
            name = behaviours[child_id]["name"]
            tries = state["attempts"].get(name, 0)
            if name in done:
                mark = f"done #{done.index(name) + 1}"
            elif name in state["deferred"]:
                mark = f"deferred: {state['deferred'][name]}; attempt {tries}/{state['retries']}"
            elif tries >= state["retries"]:
                mark = f"failed {tries}/{state['retries']}: {state['failures'].get(name, '')}"
            elif waits := [a for a in before.get(name, ()) if a not in done]:
                mark = "waits for " + ", ".join(waits)
            else:
                continue
            out[child_id] = mark
    return out


class _Replay(py_trees.behaviour.Behaviour):
    """A leaf as recorded: its update returns the recorded status."""

    def update(self) -> Status:
        return self.status


class _ReplayDecorator(py_trees.decorators.Decorator):
    """A decorator as recorded."""

    def update(self) -> Status:
        return self.status


def replay(record: Record) -> py_trees.behaviour.Behaviour:
    """A display-only tree with the names (plus selector marks), statuses and messages of ``record``."""
    behaviours, extra = record["behaviours"], marks(record)
    by_id: dict[str, py_trees.behaviour.Behaviour] = {}

    def build(i: str) -> py_trees.behaviour.Behaviour:
        node = behaviours[i]
        data = node.get("data", {})
        name = f"{node['name']} {{{extra[i]}}}" if i in extra else node["name"]
        children = [build(c) for c in node.get("children", ())]
        k = data.get("Kind", "behaviour" if not children else "sequence")
        b: py_trees.behaviour.Behaviour
        if k == "selector":
            b = py_trees.composites.Selector(name, memory=data.get("Memory", False), children=children)
        elif k == "parallel":
            policy = py_trees.common.ParallelPolicy.SuccessOnOne() if data.get("Policy") == "SuccessOnOne" else \
                py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=data.get("Synchronise", False))
            b = py_trees.composites.Parallel(name, policy=policy, children=children)
        elif k == "decorator" and len(children) == 1:
            b = _ReplayDecorator(name, children[0])
        elif children:
            b = py_trees.composites.Sequence(name, memory=data.get("Memory", False), children=children)
        else:
            b = _Replay(name)
        b.status = Status(node["status"])
        b.feedback_message = node.get("message", data.get("Feedback", ""))
        by_id[i] = b
        return b

    root = build(record["root"])
    tip = by_id.get(record.get("tip"))
    while tip is not None and tip.parent is not None:  # the tip is bold in py_trees' text
        if isinstance(tip.parent, py_trees.composites.Composite):
            tip.parent.current_child = tip
        tip = tip.parent
    return root


def text(tree: py_trees.behaviour.Behaviour | Record) -> str:
    """The tree as py_trees' unicode text, with status, feedback and the selectors' marks."""
    return py_trees.display.unicode_tree(replay(_record(tree)), show_status=True)


_SHAPES = {
    "selector": ("octagon", "cyan"),
    "sequence": ("box", "orange"),
    "parallel": ("parallelogram", "gold"),
    "decorator": ("ellipse", "ghostwhite"),
    "behaviour": ("ellipse", "gray"),
}
_STATUS_COLOURS = {"SUCCESS": "green3", "FAILURE": "red", "RUNNING": "blue", "INVALID": "gray40"}


def _quote(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def dot(tree: py_trees.behaviour.Behaviour | Record) -> str:
    """Graphviz DOT of the tree: status as border colour, selector marks in labels, precedence dashed."""
    record = _record(tree)
    behaviours, extra = record["behaviours"], marks(record)
    root_name = behaviours[record["root"]]["name"]
    lines = [
        f"digraph {_quote(root_name)} {{",
        "  graph [ordering=out, fontname=\"times-roman\"];",
        "  node [fontname=\"times-roman\", fontsize=10, style=filled, penwidth=2];",
        "  edge [fontname=\"times-roman\", fontsize=9];",
    ]
    for i, node in behaviours.items():
        data = node.get("data", {})
        shape, fill = _SHAPES.get(data.get("Kind", "behaviour"), _SHAPES["behaviour"])
        label = node["name"]
        if i in extra:
            label += f"\n{{{extra[i]}}}"
        label += f"\n[{node['status']}]"
        if node.get("message"):
            label += f" {node['message']}"
        colour = _STATUS_COLOURS[node["status"]]
        lines.append(f"  {_quote(i)} [label={_quote(label)}, shape={shape}, fillcolor={fill}, color={colour}];")
    for i, node in behaviours.items():
        for child in node.get("children", ()):
            lines.append(f"  {_quote(i)} -> {_quote(child)};")
    for i, node in behaviours.items():
        state = node.get("data", {}).get("Subtasks")
        if not state:
            continue
        by_name = {behaviours[c]["name"]: c for c in node.get("children", ())}
        for a, b in state["precedence"]:
            if a in by_name and b in by_name:
                lines.append(
                    f"  {_quote(by_name[a])} -> {_quote(by_name[b])} "
                    "[style=dashed, color=blue, fontcolor=blue, constraint=false, label=before];"
                )
    lines.append("}")
    return "\n".join(lines) + "\n"


def render(tree: py_trees.behaviour.Behaviour | Record, path: str | os.PathLike) -> pathlib.Path:
    """Write the tree as ``.dot``, ``.svg`` or ``.png`` (by the suffix of ``path``), atomically.

    Raises:
        ValueError: for another suffix.
        RuntimeError: when SVG/PNG is asked for and Graphviz' ``dot`` is not installed, or fails.
    """
    target = pathlib.Path(path)
    fmt = target.suffix.lower().lstrip(".")
    source = dot(tree)
    if fmt == "dot":
        write_atomic(target, source)
        return target
    if fmt not in ("svg", "png"):
        raise ValueError(f"{target}: unknown format {target.suffix!r} (use .dot, .svg or .png)")
    program = shutil.which("dot")
    if program is None:
        raise RuntimeError("Graphviz 'dot' is not installed (apt-get install graphviz); write a .dot file instead")
    result = subprocess.run([program, f"-T{fmt}"], input=source.encode("utf-8"), capture_output=True, check=False)
    if result.returncode != 0:
        raise RuntimeError(f"dot -T{fmt} failed: {result.stderr.decode('utf-8', 'replace').strip()}")
    write_atomic(target, result.stdout)
    return target
