"""Views of a tree for debugging: text and DOT, of a live tree or of a tick log record, and py_trees' views.

py_trees draws only its own composites as what they are: it has no way to be told the symbol of a new
one (its text views pick a symbol by ``isinstance`` among Selector, Sequence, Parallel and Decorator, and
draw any other composite like a leaf, ``-->``; ``dot_tree`` draws it as a grey ellipse). This module is
the view hook for :class:`~bt_nodes.AdmissibleSubtaskSelector`: drop-in versions of py_trees' views
that take the same arguments and draw the composite with its own symbol, :data:`SYMBOL` ``{&}`` ("all
of these, in any admissible order": neither a selector's ``{o}``/octagon, which would read "first
success wins", nor a sequence's ``{-}``/box, which would read "in this order"):

* :func:`unicode_tree`, :func:`ascii_tree`, :func:`xhtml_tree`: py_trees' text, with ``{&}``;
* :func:`dot_tree`, :func:`render_dot_tree`: py_trees' pydot graph with the composite as a plum
  hexagon labelled ``{&} name``, and its precedence as dashed blue edges between its children.

The views of a snapshot start from a :func:`~bt_nodes.ticklog.snapshot` (a live tree is snapshotted
first), so a replayed log looks exactly like the tree did, with the composite's children in an
admissible order and their marks::

    {&} clean up [*] -- soy_milk running; deferred: cereal_bars (not visible)
        {-} soy_milk [*]
        {-} cereal_bars {deferred: not visible (1/10)} [-]
        {-} rusk {waits for soy_milk} [-]

* :func:`text`: the unicode view (with status and feedback) of a replay of the snapshot;
* :func:`dot`: Graphviz DOT in py_trees' shapes and colours, the border showing the status, with the
  precedence DAG drawn as dashed blue edges between the composite's children;
* :func:`draw`: the drawing in a ``.dot`` file, or ``.svg``/``.png`` through Graphviz' ``dot`` program
  (``apt-get install graphviz``).
"""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import typing

import networkx as nx
import pydot
import py_trees
from py_trees.common import Status

from bt_nodes.selector import AdmissibleSubtaskSelector
from bt_nodes.ticklog import snapshot
from ttm.files import write_atomic
from ttm.dot import quote

Record = dict[str, typing.Any]


def _record(tree: py_trees.behaviour.Behaviour | Record) -> Record:
    return snapshot(tree) if isinstance(tree, py_trees.behaviour.Behaviour) else tree


def marks(record: Record) -> dict[str, str]:
    """Behaviour id -> the composite's mark for each child of an AdmissibleSubtaskSelector."""
    out = {}
    behaviours = record["behaviours"]
    for node in behaviours.values():
        state = node.get("data", {}).get("Subtasks")
        if not state:
            continue
        done, skipped, retries = state["done"], state.get("skipped", ()), state["retries"]
        before: dict[str, list[str]] = {}
        for a, b in state["precedence"]:
            before.setdefault(b, []).append(a)
        for child_id in node.get("children", ()):
            name = behaviours[child_id]["name"]
            tries = state["attempts"].get(name, 0)
            if name in skipped:
                mark = f"done #{done.index(name) + 1}, by its postcondition"
            elif name in done:
                mark = f"done #{done.index(name) + 1}"
            elif name in state["deferred"]:
                deferrals = state.get("deferrals", {}).get(name)
                count = f" ({deferrals}/{state['max_deferrals']})" if deferrals and "max_deferrals" in state else ""
                mark = f"deferred: {state['deferred'][name]}{count}"
            elif tries >= retries:
                mark = f"failed {tries}/{retries}: {state['failures'].get(name, '')}"
            elif name in state.get("retry_at", {}):
                mark = f"failed {tries}/{retries}: {state['failures'].get(name, '')}; retry at {state['retry_at'][name]:g}"
            elif waits := [a for a in before.get(name, ()) if a not in done]:
                mark = "waits for " + ", ".join(waits)
            else:
                continue
            out[child_id] = mark
    return out


def admissible_order(record: Record, node: Record) -> list[str]:
    """The child ids of a composite's ``node`` in an admissible order: by precedence, else as they were."""
    behaviours = record["behaviours"]
    ids = list(node.get("children", ()))
    state = node.get("data", {}).get("Subtasks")
    if not state:
        return ids
    by_name = {behaviours[i]["name"]: i for i in ids}
    graph = nx.DiGraph((by_name[a], by_name[b]) for a, b in state["precedence"] if a in by_name and b in by_name)
    graph.add_nodes_from(ids)
    if not nx.is_directed_acyclic_graph(graph):
        return ids
    return list(nx.lexicographical_topological_sort(graph, key=ids.index))


class _Replay(py_trees.behaviour.Behaviour):
    """A leaf as recorded: its update returns the recorded status."""

    def update(self) -> Status:
        return self.status


class _ReplayDecorator(py_trees.decorators.Decorator):
    """A decorator as recorded."""

    def update(self) -> Status:
        return self.status


class _ReplayAdmissible(py_trees.composites.Composite):
    """An admissible-subtask composite as recorded (drawn with :data:`SYMBOL`)."""

    def tick(self) -> typing.Iterator[py_trees.behaviour.Behaviour]:
        yield self


def replay(record: Record) -> py_trees.behaviour.Behaviour:
    """A display-only tree with the names (plus selector marks), statuses and messages of ``record``."""
    behaviours, extra = record["behaviours"], marks(record)
    by_id: dict[str, py_trees.behaviour.Behaviour] = {}

    def build(i: str) -> py_trees.behaviour.Behaviour:
        node = behaviours[i]
        data = node.get("data", {})
        name = f"{node['name']} {{{extra[i]}}}" if i in extra else node["name"]
        children = [build(c) for c in admissible_order(record, node)]
        k = data.get("Kind", "behaviour" if not children else "sequence")
        b: py_trees.behaviour.Behaviour
        if k == "admissible":
            b = _ReplayAdmissible(name, children=children)
        elif k == "selector":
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
    """The tree as py_trees' unicode text, with status, feedback and the composites' marks."""
    return unicode_tree(replay(_record(tree)), show_status=True)


_SHAPES = {
    "admissible": ("hexagon", "plum"),
    "selector": ("octagon", "cyan"),
    "sequence": ("box", "orange"),
    "parallel": ("parallelogram", "gold"),
    "decorator": ("ellipse", "ghostwhite"),
    "behaviour": ("ellipse", "gray"),
}
_STATUS_COLOURS = {"SUCCESS": "green3", "FAILURE": "red", "RUNNING": "blue", "INVALID": "gray40"}


def dot(tree: py_trees.behaviour.Behaviour | Record) -> str:
    """Graphviz DOT of the tree: status as border colour, selector marks in labels, precedence dashed."""
    record = _record(tree)
    behaviours, extra = record["behaviours"], marks(record)
    root_name = behaviours[record["root"]]["name"]
    lines = [
        f"digraph {quote(root_name)} {{",
        "  graph [ordering=out, fontname=\"times-roman\"];",
        "  node [fontname=\"times-roman\", fontsize=10, style=filled, penwidth=2];",
        "  edge [fontname=\"times-roman\", fontsize=9];",
    ]
    for i, node in behaviours.items():
        data = node.get("data", {})
        shape, fill = _SHAPES.get(data.get("Kind", "behaviour"), _SHAPES["behaviour"])
        label = node["name"] if data.get("Kind") != "admissible" else f"{SYMBOL} {node['name']}"
        if i in extra:
            label += f"\n{{{extra[i]}}}"
        label += f"\n[{node['status']}]"
        if node.get("message"):
            label += f" {node['message']}"
        colour = _STATUS_COLOURS[node["status"]]
        lines.append(f"  {quote(i)} [label={quote(label)}, shape={shape}, fillcolor={fill}, color={colour}];")
    for i, node in behaviours.items():
        for child in admissible_order(record, node):
            lines.append(f"  {quote(i)} -> {quote(child)};")
    for i, node in behaviours.items():
        state = node.get("data", {}).get("Subtasks")
        if not state:
            continue
        by_name = {behaviours[c]["name"]: c for c in node.get("children", ())}
        for a, b in state["precedence"]:
            if a in by_name and b in by_name:
                lines.append(
                    f"  {quote(by_name[a])} -> {quote(by_name[b])} "
                    "[style=dashed, color=blue, fontcolor=blue, constraint=false, label=before];"
                )
    lines.append("}")
    return "\n".join(lines) + "\n"


def draw(tree: py_trees.behaviour.Behaviour | Record, path: str | os.PathLike) -> pathlib.Path:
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


# ----------------------------------------------------------------------------------------------
# The view hook: py_trees' own views, drawing the admissible-subtask composite as what it is
# ----------------------------------------------------------------------------------------------

SYMBOL = "{&}"
"""The composite's symbol in every view: all children, each when admissible."""

_ADMISSIBLE_TYPES: tuple[type, ...] = (AdmissibleSubtaskSelector, _ReplayAdmissible)


def _is_admissible(b: py_trees.behaviour.Behaviour) -> bool:
    return isinstance(b, _ADMISSIBLE_TYPES)


def _text_lines(root: py_trees.behaviour.Behaviour, show_only_visited: bool, visited: typing.Mapping) -> typing.Iterator[py_trees.behaviour.Behaviour | None]:
    """The behaviour of each line of py_trees' text views, in their order (None for a ``...`` line)."""

    def below(b: py_trees.behaviour.Behaviour) -> typing.Iterator[py_trees.behaviour.Behaviour | None]:
        for child in b.children:
            yield child
            if child.children:
                if not show_only_visited or child.id in visited:
                    yield from below(child)
                else:
                    yield None

    yield root
    yield from below(root)


def _restyle_text(text: str, root: py_trees.behaviour.Behaviour, symbols: py_trees.display.Symbols, ours: str, kwargs: dict) -> str:
    lines = text.split("\n")
    first = 1 if lines and lines[0] == "<code>" else 0
    leaf = symbols["behaviour"]
    order = _text_lines(root, kwargs.get("show_only_visited", False), kwargs.get("visited") or {})
    for i, b in enumerate(order, start=first):
        if b is not None and _is_admissible(b):
            lines[i] = lines[i].replace(leaf, ours, 1)
    return "\n".join(lines)


def unicode_tree(root: py_trees.behaviour.Behaviour, **kwargs: typing.Any) -> str:
    """:func:`py_trees.display.unicode_tree` (same arguments), drawing the composite as ``{&}``."""
    return _restyle_text(py_trees.display.unicode_tree(root, **kwargs), root, py_trees.display.unicode_symbols, SYMBOL, kwargs)


def ascii_tree(root: py_trees.behaviour.Behaviour, **kwargs: typing.Any) -> str:
    """:func:`py_trees.display.ascii_tree` (same arguments), drawing the composite as ``{&}``."""
    return _restyle_text(py_trees.display.ascii_tree(root, **kwargs), root, py_trees.display.ascii_symbols, SYMBOL, kwargs)


def xhtml_tree(root: py_trees.behaviour.Behaviour, **kwargs: typing.Any) -> str:
    """:func:`py_trees.display.xhtml_tree` (same arguments), drawing the composite as ``{&}``."""
    ours = "<text>{&amp;}</text>"
    return _restyle_text(py_trees.display.xhtml_tree(root, **kwargs), root, py_trees.display.xhtml_symbols, ours, kwargs)


def _dot_names(root: py_trees.behaviour.Behaviour, visibility_level: py_trees.common.VisibilityLevel, collapse_decorators: bool) -> dict[typing.Any, str]:
    """The node name py_trees' dot_tree gives each behaviour it draws (names repeated get ``*``s)."""
    names = {root.id: root.name}

    def below(b: py_trees.behaviour.Behaviour) -> None:
        if isinstance(b, py_trees.decorators.Decorator) and collapse_decorators or not visibility_level < b.blackbox_level:
            return
        for c in b.children:
            name = c.name
            while name in names.values():
                name += "*"
            names[c.id] = name
            if c.children:
                below(c)

    below(root)
    return names


def dot_tree(
    root: py_trees.behaviour.Behaviour,
    visibility_level: py_trees.common.VisibilityLevel = py_trees.common.VisibilityLevel.DETAIL,
    collapse_decorators: bool = False,
    **kwargs: typing.Any,
) -> pydot.Dot:
    """:func:`py_trees.display.dot_tree` (same arguments), with the composite drawn as what it is.

    The composite is a plum hexagon labelled ``{&} name``; dashed blue edges (``before``) draw the
    precedence between its children.
    """
    graph = py_trees.display.dot_tree(root, visibility_level, collapse_decorators, **kwargs)
    names = _dot_names(root, visibility_level, collapse_decorators)
    for b in root.iterate():
        if not _is_admissible(b) or b.id not in names:
            continue
        for node in graph.get_node(names[b.id]):
            node.set_shape(_SHAPES["admissible"][0])
            node.set_fillcolor(_SHAPES["admissible"][1])
            node.set_label(f"{SYMBOL} {names[b.id]}")
        if not isinstance(b, AdmissibleSubtaskSelector):
            continue
        by_name = {c.name: c for c in b.children}
        for before, after in b.precedence():
            if by_name[before].id in names and by_name[after].id in names:
                graph.add_edge(pydot.Edge(names[by_name[before].id], names[by_name[after].id], style="dashed", color="blue",
                                          fontcolor="blue", constraint=False, label="before"))
    return graph


def render_dot_tree(
    root: py_trees.behaviour.Behaviour,
    visibility_level: py_trees.common.VisibilityLevel = py_trees.common.VisibilityLevel.DETAIL,
    collapse_decorators: bool = False,
    name: str | None = None,
    target_directory: str | None = None,
    with_blackboard_variables: bool = False,
    with_qualified_names: bool = False,
) -> dict[str, str]:
    """:func:`py_trees.display.render_dot_tree` (same arguments and files) over :func:`dot_tree`.

    Returns:
        extension (dot, png, svg) -> the path written.
    """
    graph = dot_tree(root, visibility_level, collapse_decorators, with_blackboard_variables=with_blackboard_variables,
                     with_qualified_names=with_qualified_names)
    stem = py_trees.utilities.get_valid_filename(root.name if name is None else name)
    directory = os.getcwd() if target_directory is None else target_directory
    written = {}
    for extension, file_format in (("dot", "raw"), ("png", "png"), ("svg", "svg")):
        path = os.path.join(directory, f"{stem}.{extension}")
        graph.write(path, format=file_format)
        written[extension] = path
    return written
