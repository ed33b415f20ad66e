"""Readable views of a :class:`~ttm.structure.TaskStructure`: plain text and Graphviz DOT."""

from __future__ import annotations

from ttm.structure import TaskStructure


def structure_text(structure: TaskStructure) -> str:
    """The subtasks, their threads and fixed relations, and the order between subtasks, as text."""
    lines = [f"{len(structure.subtasks)} subtasks"]
    for s in structure.subtasks:
        lines.append(f"{s.id} {s.name} ({s.kind})")
        for k, thread in enumerate(s.threads, 1):
            lines.append(f"  thread {k}: " + " -> ".join(thread))
        for r in s.relations:
            lines.append(f"  {r.source} {r.relation.value} {r.target}")
    names = {s.id: s.name for s in structure.subtasks}
    lines.append("order between subtasks:")
    if structure.precedence:
        lines += [f"  {a} ({names[a]}) before {b} ({names[b]})" for a, b in structure.precedence]
    else:
        lines.append("  none: any order")
    if structure.removed_precedences:
        lines.append(f"contradictory precedences removed (step 1): {len(structure.removed_precedences)}")
        lines += [f"  {a} / {b}" for a, b in structure.removed_precedences]
    if structure.left_out:
        lines.append("left out:")
        lines += [f"  {a}: {why}" for a, why in structure.left_out]
    return "\n".join(lines) + "\n"


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def structure_dot(structure: TaskStructure) -> str:
    """DOT: one cluster per subtask (actions, threads as ``meets`` chains, fixed relations as dashed
    edges), and ``before`` between subtasks as bold edges between clusters."""
    out = ["digraph task_structure {", "  rankdir=LR; compound=true; node [shape=box, style=rounded];"]
    anchor = {}
    for s in structure.subtasks:
        out.append(f"  subgraph cluster_{s.id} {{")
        out.append(f"    label={_quote(f'{s.id} {s.name} ({s.kind})')};")
        for a in s.actions:
            out.append(f"    {_quote(s.id + ':' + a)} [label={_quote(a)}];")
        for r in s.relations:
            style = "solid" if r.relation.value == "meets" else "dashed"
            out.append(
                f"    {_quote(s.id + ':' + r.source)} -> {_quote(s.id + ':' + r.target)} "
                f"[label={_quote(r.relation.value)}, style={style}];"
            )
        out.append("  }")
        anchor[s.id] = s.id + ":" + s.actions[0]
    for a, b in structure.precedence:
        out.append(
            f"  {_quote(anchor[a])} -> {_quote(anchor[b])} [ltail=cluster_{a}, lhead=cluster_{b}, "
            f"label=before, penwidth=2];"
        )
    out.append("}")
    return "\n".join(out) + "\n"
