"""Plain-text views of a :class:`~ttm.structure.TaskStructure` and of the inference steps that gave it
(an :class:`~ttm.trace.InferenceTrace`), as ``ttm infer`` prints them."""

from __future__ import annotations

from ttm.structure import TaskStructure
from ttm.trace import InferenceTrace, StepsSummary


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


def steps_text(trace: InferenceTrace) -> str:
    """One block per inference step (the paper's Fig. 2): what each step removed, chained, fixed,
    grouped and ordered."""
    st, s = StepsSummary.of(trace), trace.structure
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
