"""Graphviz DOT drawings of a :class:`~ttm.structure.TaskStructure` and of the inference steps that gave
it (an :class:`~ttm.trace.InferenceTrace`), and :func:`quote`, the one DOT quoting of every DOT writer."""

from __future__ import annotations

from ttm.structure import FixedRelation, TaskStructure
from ttm.trace import InferenceTrace, StepsSummary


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


def steps_dot(trace: InferenceTrace) -> str:
    """DOT: one cluster per inference step, left to right, drawn as in the paper's Fig. 2."""
    st, s = StepsSummary.of(trace), trace.structure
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
