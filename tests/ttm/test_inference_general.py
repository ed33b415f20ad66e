"""The defaults hold for task structures nobody wrote down: random specs, generated demonstrations."""

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ttm.inference import infer
from ttm.model import TemporalTaskModel
from ttm.synthetic import TaskSpec, ground_truth, sample_demonstrations

COUPLINGS = ["equals", "starts", "finishes", "during", "overlaps", "contains", "started_by", "finished_by", "overlapped_by"]


@st.composite
def task_specs(draw):
    k = draw(st.integers(2, 5))
    subtasks = []
    for s in range(k):
        o = f"obj{s}"
        actions = [
            {"verb": "lift", "object": o, "duration": [1, 2]},
            {"verb": "use", "object": o, "duration": [1.5, 3]},
            {"verb": "place", "object": o, "duration": [1, 2]},
        ]
        constraints = [
            {"from": f"lift {o}", "relation": "meets", "to": f"use {o}"},
            {"from": f"use {o}", "relation": "meets", "to": f"place {o}"},
        ]
        coupling = draw(st.sampled_from([None, *COUPLINGS]))
        if coupling:  # bimanual: the other hand holds a base in this relation to the use
            actions.append({"verb": "hold", "object": f"base{s}", "duration": [1.5, 6]})
            constraints.append({"from": f"hold base{s}", "relation": coupling, "to": f"use {o}"})
        subtasks.append({"name": f"t{s}", "actions": actions, "constraints": constraints})
    pairs = [(a, b) for a in range(k) for b in range(a + 1, k)]
    chosen = draw(st.lists(st.sampled_from(pairs), unique=True, max_size=len(pairs))) if pairs else []
    precedence = [{"from": f"t{a}", "relation": "before", "to": f"t{b}"} for a, b in chosen]
    return TaskSpec.from_dict({"format": "ttm-task-spec/1", "name": "random", "subtasks": subtasks, "precedence": precedence})


def _closure(structure):
    first = lambda sid: min(structure.subtask(sid).actions)  # noqa: E731 - subtasks named by an action
    return {(first(a), first(b)) for a, b in structure.precedence_graph(closure=True).edges}


@given(task_specs(), st.integers(0, 2**16))
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_random_task_structures_are_recovered(spec, seed):
    truth = ground_truth(spec)
    model = TemporalTaskModel()
    model.update(sample_demonstrations(spec, 80, seed))
    got = infer(model)
    assert {frozenset(s.actions) for s in got.subtasks} == {frozenset(s.actions) for s in truth.subtasks}
    assert [s.kind for s in sorted(got.subtasks, key=lambda s: min(s.actions))] == [
        s.kind for s in sorted(truth.subtasks, key=lambda s: min(s.actions))
    ]
    fixed = {(r.source, r.relation, r.target) for s in got.subtasks for r in s.relations}
    assert {(r.source, r.relation, r.target) for s in truth.subtasks for r in s.relations} <= fixed
    # every true precedence is found (recall 1); an extra one may survive a sample that never reversed it
    assert _closure(truth) <= _closure(got)
