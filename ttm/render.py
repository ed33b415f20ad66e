"""Readable views of a :class:`~ttm.structure.TaskStructure` and of the inference steps that gave it
(an :class:`~ttm.trace.InferenceTrace`): plain text and Graphviz DOT."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
    # Graphviz places an edge label at the middle of the unclipped edge, often on a cluster border, so
    # each "before" is a label node between the clusters, outside both.
    for a, b in structure.precedence:
        via = quote(f"{a} before {b}")
        out += [
            f"  {via} [label=before, shape=plaintext];",
            f"  {quote(anchor[a])} -> {via} [ltail=cluster_{a}, arrowhead=none, penwidth=2];",
            f"  {via} -> {quote(anchor[b])} [lhead=cluster_{b}, penwidth=2];",
        ]
    out.append("}")
    return "\n".join(out) + "\n"


@dataclass(frozen=True)
class _Steps:
    """What steps 1-3 did over all components, by action name (steps 4-5 are the structure)."""

    actions: tuple[str, ...]
    precedence_pairs: int
    removed: tuple[tuple[str, str], ...]
    threads: tuple[tuple[str, ...], ...]
    meets: tuple[FixedRelation, ...]
    concurrency: tuple[FixedRelation, ...]
    discarded: tuple[FixedRelation, ...]

    @classmethod
    def of(cls, trace: InferenceTrace) -> "_Steps":
        actions, threads, meets, concurrency, discarded, pairs = [], [], [], [], [], 0
        for c in trace.components:
            name, chained = c.precedences.actions, c.threads.network.fixed
            actions += name
            pairs += int(np.triu(c.precedences.mostly | c.precedences.mostly.T, 1).sum())
            heads = [i for i in range(len(name)) if i not in c.threads.predecessor]
            threads += [tuple(name[i] for i in c.threads.thread(h)) for h in heads]
            for (i, j), r in c.fixed.network.fixed.items():
                (meets if (i, j) in chained else concurrency).append(FixedRelation(name[i], r, name[j]).basic())
            discarded += [FixedRelation(name[i], r, name[j]) for i, r, j in c.fixed.discarded]
        by_pair = lambda f: (f.source, f.target)  # noqa: E731
        return cls(tuple(sorted(actions)), pairs, trace.structure.removed_precedences, tuple(sorted(threads)),
                   tuple(sorted(meets, key=by_pair)), tuple(sorted(concurrency, key=by_pair)), tuple(discarded))


def steps_text(trace: InferenceTrace) -> str:
    """One block per inference step (the paper's Fig. 2): what each step removed, chained, fixed,
    grouped and ordered."""
    st, s = _Steps.of(trace), trace.structure
    lines = [f"step 1, contradictory precedences removed: {len(st.removed)} of {st.precedence_pairs} pairs "
             "observed mostly as precedence"]
    lines += [f"  {a} / {b}" for a, b in st.removed]
    long = [t for t in st.threads if len(t) > 1]
    lines.append(f"step 2, execution threads: {len(long)} chains of meets, {len(st.threads) - len(long)} single actions")
    lines += ["  " + " -> ".join(t) for t in long]
    lines.append(f"step 3, concurrency fixed: {len(st.concurrency)}, discarded as contradicting earlier fixes: "
                 f"{len(st.discarded)}")
    lines += [f"  {f.source} {f.relation.value} {f.target}" for f in st.concurrency]
    lines += [f"  discarded: {f.source} {f.relation.value} {f.target}" for f in st.discarded]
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
    st, s = _Steps.of(trace), trace.structure
    out = ["digraph inference_steps {", "  rankdir=LR; compound=true; node [shape=box, style=rounded];"]

    def node(step: str, action: str) -> str:
        return quote(f"{step}:{action}")

    def edge(step: str, f: FixedRelation, style: str) -> str:
        return f"{node(step, f.source)} -> {node(step, f.target)} [label={quote(f.relation.value)}, {style}];"

    def cluster(step: str, label: str, body: list[str]) -> None:
        out.append(f"  subgraph cluster_{step} {{")
        out.append(f"    label={quote(label)};")
        out.extend("    " + line for line in body or [f"{step}_none [label=none, shape=plaintext];"])
        out.append("  }")

    body = [f"{node('s1', x)} [label={quote(x)}];" for x in sorted({x for pair in st.removed for x in pair})]
    body += [f"{node('s1', a)} -> {node('s1', b)} [dir=none, style=dashed, color=red, label=removed];" for a, b in st.removed]
    cluster("s1", f"1 contradictory precedences removed ({len(st.removed)})", body)
    body = [f"{node('s2', x)} [label={quote(x)}];" for x in st.actions] + [edge("s2", f, "style=solid") for f in st.meets]
    cluster("s2", "2 execution threads", body)
    body = [f"{node('s3', x)} [label={quote(x)}];" for x in st.actions]
    body += [edge("s3", f, "style=solid") for f in st.meets] + [edge("s3", f, "style=dashed") for f in st.concurrency]
    body += [edge("s3", f, "style=dotted, color=grey, fontcolor=grey") for f in st.discarded]
    cluster("s3", "3 concurrency fixed (discarded: grey)", body)
    out.append("  subgraph cluster_s4 {")
    out.append(f"    label={quote(f'4 subtasks ({len(s.subtasks)})')};")
    for t in s.subtasks:
        body = [f"{node('s4' + t.id, x)} [label={quote(x)}];" for x in t.actions]
        body += [edge("s4" + t.id, r, "style=solid") for r in t.relations]
        out.append(f"    subgraph cluster_s4_{t.id} {{ label={quote(f'{t.id} {t.name} ({t.kind})')}; {' '.join(body)} }}")
    out.append("  }")
    body = [f"{node('s5', t.id)} [label={quote(f'{t.id} {t.name}')}];" for t in s.subtasks]
    body += [f"{node('s5', a)} -> {node('s5', b)} [label=before, penwidth=2];" for a, b in s.precedence]
    cluster("s5", "5 order between subtasks", body)
    out.append("}")
    return "\n".join(out) + "\n"
