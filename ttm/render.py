"""Readable views of a :class:`~ttm.structure.TaskStructure` and of the inference steps that gave it
(an :class:`~ttm.trace.InferenceTrace`): plain text and Graphviz DOT."""

from __future__ import annotations

import numpy as np

from ttm.allen import Relation
from ttm.structure import FixedRelation, TaskStructure
from ttm.trace import InferenceTrace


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


def quote(text: str) -> str:
    """``text`` as a DOT string: backslashes, quotes and line breaks escaped (a name cannot break the file)."""
    escaped = text.replace("\\", "\\\\").replace('"', '\\"')
    return '"' + escaped.replace("\r\n", "\\n").replace("\n", "\\n").replace("\r", "\\n") + '"'


def structure_dot(structure: TaskStructure) -> str:
    """DOT: one cluster per subtask (actions, threads as ``meets`` chains, fixed relations as dashed
    edges), and ``before`` between subtasks as bold edges between clusters."""
    out = ["digraph task_structure {", "  rankdir=LR; compound=true; node [shape=box, style=rounded];"]
    anchor = {}
    for s in structure.subtasks:
        out.append(f"  subgraph cluster_{s.id} {{")
        out.append(f"    label={quote(f'{s.id} {s.name} ({s.kind})')};")
        for a in s.actions:
            out.append(f"    {quote(s.id + ':' + a)} [label={quote(a)}];")
        for r in s.relations:
            style = "solid" if r.relation.value == "meets" else "dashed"
            out.append(
                f"    {quote(s.id + ':' + r.source)} -> {quote(s.id + ':' + r.target)} "
                f"[label={quote(r.relation.value)}, style={style}];"
            )
        out.append("  }")
        anchor[s.id] = s.id + ":" + s.actions[0]
    for a, b in structure.precedence:
        out.append(
            f"  {quote(anchor[a])} -> {quote(anchor[b])} [ltail=cluster_{a}, lhead=cluster_{b}, "
            f"label=before, penwidth=2];"
        )
    out.append("}")
    return "\n".join(out) + "\n"


def steps_text(trace: InferenceTrace) -> str:
    """One block per inference step (the paper's Fig. 2): what each step removed, chained, fixed,
    grouped and ordered."""
    pre, net, s = trace.precedences, trace.fixed.network, trace.structure
    name, chained = pre.actions, trace.threads.network.fixed
    removed = pre.removed_pairs()
    lines = [f"step 1, contradictory precedences removed: {len(removed)} of "
             f"{int(np.triu(pre.mostly | pre.mostly.T, 1).sum())} pairs observed mostly as precedence"]
    lines += [f"  {a} / {b}" for a, b in removed]
    heads = sorted(i for i in range(len(name)) if i not in trace.threads.predecessor)
    chains = [trace.threads.thread(h) for h in heads]
    long = [c for c in chains if len(c) > 1]
    lines.append(f"step 2, execution threads: {len(long)} chains of meets, {len(chains) - len(long)} single actions")
    lines += ["  " + " -> ".join(name[i] for i in c) for c in long]
    concurrent = sorted(
        (FixedRelation(name[i], r, name[j]).basic() for (i, j), r in net.fixed.items() if (i, j) not in chained),
        key=lambda f: (f.source, f.target),
    )
    lines.append(f"step 3, concurrency fixed: {len(concurrent)}, discarded as contradicting earlier fixes: "
                 f"{len(trace.fixed.discarded)}")
    lines += [f"  {f.source} {f.relation.value} {f.target}" for f in concurrent]
    lines += [f"  discarded: {name[i]} {r.value} {name[j]}" for i, r, j in trace.fixed.discarded]
    lines.append(f"step 4, subtasks: {len(s.subtasks)}")
    for t in s.subtasks:
        lines.append(f"  {t.id} {t.name} ({t.kind}): " + " | ".join(" -> ".join(th) for th in t.threads))
    names = {t.id: t.name for t in s.subtasks}
    lines.append("step 5, order between subtasks:")
    lines += [f"  {a} ({names[a]}) before {b} ({names[b]})" for a, b in s.precedence] or ["  none: any order"]
    if s.left_out:
        lines.append("left out (support):")
        lines += [f"  {a}: {why}" for a, why in s.left_out]
    return "\n".join(lines) + "\n"


def steps_dot(trace: InferenceTrace) -> str:
    """DOT: one cluster per inference step, left to right, drawn as in the paper's Fig. 2."""
    pre, net, s = trace.precedences, trace.fixed.network, trace.structure
    name = pre.actions
    out = ["digraph inference_steps {", "  rankdir=LR; compound=true; node [shape=box, style=rounded];"]

    def node(step: str, action: str) -> str:
        return quote(f"{step}:{action}")

    def cluster(step: str, label: str, body: list[str]) -> None:
        out.append(f"  subgraph cluster_{step} {{")
        out.append(f"    label={quote(label)};")
        out.extend("    " + line for line in body)
        out.append("  }")

    removed = pre.removed_pairs()
    body = [f"{node('s1', x)} [label={quote(x)}];" for x in sorted({x for pair in removed for x in pair})]
    body += [f"{node('s1', a)} -> {node('s1', b)} [dir=none, style=dashed, color=red, label=removed];" for a, b in removed]
    cluster("s1", f"1 contradictory precedences removed ({len(removed)})", body or ["s1_none [label=none, shape=plaintext];"])
    body = [f"{node('s2', x)} [label={quote(x)}];" for x in name]
    for (i, j), r in sorted(trace.threads.network.fixed.items()):
        f = FixedRelation(name[i], r, name[j]).basic()
        body.append(f"{node('s2', f.source)} -> {node('s2', f.target)} [label=meets];")
    cluster("s2", "2 execution threads", body)
    body = [f"{node('s3', x)} [label={quote(x)}];" for x in name]
    for (i, j), r in sorted(net.fixed.items()):
        f = FixedRelation(name[i], r, name[j]).basic()
        style = "solid" if f.relation is Relation.MEETS else "dashed"
        body.append(f"{node('s3', f.source)} -> {node('s3', f.target)} [label={quote(f.relation.value)}, style={style}];")
    body += [f"{node('s3', name[i])} -> {node('s3', name[j])} [label={quote('not ' + r.value)}, style=dotted, color=grey];"
             for i, r, j in trace.fixed.discarded]
    cluster("s3", "3 concurrency fixed", body)
    out.append("  subgraph cluster_s4 {")
    out.append(f"    label={quote(f'4 subtasks ({len(s.subtasks)})')};")
    for t in s.subtasks:
        body = [f"{node('s4' + t.id, x)} [label={quote(x)}];" for x in t.actions]
        body += [f"{node('s4' + t.id, r.source)} -> {node('s4' + t.id, r.target)} [label={quote(r.relation.value)}];"
                 for r in t.relations]
        out.append(f"    subgraph cluster_s4_{t.id} {{ label={quote(f'{t.id} {t.name} ({t.kind})')}; {' '.join(body)} }}")
    out.append("  }")
    body = [f"{node('s5', t.id)} [label={quote(f'{t.id} {t.name}')}];" for t in s.subtasks]
    body += [f"{node('s5', a)} -> {node('s5', b)} [label=before, penwidth=2];" for a, b in s.precedence]
    cluster("s5", "5 order between subtasks", body or ["s5_none [label=none, shape=plaintext];"])
    out.append("}")
    return "\n".join(out) + "\n"
