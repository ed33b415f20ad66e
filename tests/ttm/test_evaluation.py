"""ttm.evaluation: constraints and scores as issue 3 §3 defines them, the baselines' update rules, noise, and
scenario bookkeeping (small data; the paper's figures are checked in tests/tasks/test_eval_acceptance.py)."""

import json
import pathlib

import numpy as np
import pytest

from ttm.allen import Relation
from ttm.errors import InputError
from ttm.evaluation import (
    DROPPED,
    METHODS,
    UNSEEN,
    Dataset,
    Noise,
    Observations,
    Truth,
    apply_noise,
    constraint,
    constraints,
    erroneous,
    evaluate,
    load_dataset,
    naive_relations,
    run_scenario,
    scenario_order,
    score,
    version_space_update,
)
from ttm.model import TemporalTaskModel
from ttm.structure import FixedRelation, Subtask, TaskStructure
from ttm.synthetic import violations

ROOT = pathlib.Path(__file__).parents[2]
B, M, C = Relation.BEFORE, Relation.MEETS, Relation.CONTAINS


def structure(precedence=(("S1", "S2"),)):
    s1 = Subtask("S1", "a", ("hold x", "lift a", "put a"), (("lift a", "put a"), ("hold x",)), "bimanual",
                 (FixedRelation("lift a", M, "put a"), FixedRelation("hold x", C, "lift a")))
    s2 = Subtask("S2", "b", ("hold x", "lift b"), (("lift b",), ("hold x",)), "bimanual",
                 (FixedRelation("hold x", C, "lift b"),))
    s3 = Subtask("S3", "c", ("lift c",), (("lift c",),), "unimanual")
    return TaskStructure((s1, s2, s3), tuple(precedence))


def test_constraints_are_fixed_relations_plus_before_across_ordered_subtasks():
    cs = constraints(structure(precedence=(("S1", "S2"), ("S2", "S3"))))
    assert constraint("lift a", M, "put a") in cs
    assert constraint("lift b", C.inverse, "hold x") == ("hold x", C, "lift b") and ("hold x", C, "lift b") in cs
    # the closure S1 -> S3 counts; the shared hold x orders nothing
    assert {("lift a", B, "lift b"), ("lift a", B, "lift c"), ("lift b", B, "lift c"), ("lift c", Relation.AFTER, "put a")} <= cs
    assert not any(c[1] is B and "hold x" in (c[0], c[2]) for c in cs)
    assert len(cs) == 3 + 5  # 3 fixed + before: a/put a x lift b, lift a/put a x lift c, lift b x lift c


def test_score_counts_same_pair_same_relation_only():
    truth = Truth.of(structure())
    gt = truth.constraints
    assert score(gt, truth).precision == score(gt, truth).recall == 1.0 and score(gt, truth).correct
    wrong = (gt - {("lift a", M, "put a")}) | {("lift a", B, "put a")}  # same pair, other relation: FP and FN
    s = score(wrong, truth)
    assert s.precision == pytest.approx((len(gt) - 1) / len(gt)) and s.recall == pytest.approx((len(gt) - 1) / len(gt))
    assert s.correct  # an intra-subtask error leaves the inter-subtask relations right
    extra = gt | {("lift b", B, "lift c")}  # S2 and S3 are unordered in the truth
    assert score(extra, truth).recall == 1.0 and not score(extra, truth).correct
    assert score(frozenset(), truth).precision == 0.0 and score(frozenset(), truth).recall == 0.0


def test_version_space_keeps_a_relation_until_contradicted():
    n = 3
    state = np.full((n, n), UNSEEN)

    def demo(rel):  # counts of one demonstration: pair (0, 1) with the given relation indices
        c = np.zeros((n, n, 13))
        for r in rel:
            c[0, 1, r.index] += 1
            c[1, 0, r.inverse.index] += 1
        return c

    state = version_space_update(state, demo([B]))
    assert state[0, 1] == B.index and state[1, 0] == Relation.AFTER.index and state[0, 2] == UNSEEN
    state = version_space_update(state, demo([B]))
    assert state[0, 1] == B.index
    state = version_space_update(state, np.zeros((n, n, 13)))  # a demonstration without the pair
    assert state[0, 1] == B.index
    state = version_space_update(state, demo([Relation.AFTER]))
    assert state[0, 1] == DROPPED
    state = version_space_update(state, demo([B]))
    assert state[0, 1] == DROPPED  # for good
    fresh = version_space_update(np.full((n, n), UNSEEN), demo([B, Relation.AFTER]))  # recurring action
    assert fresh[0, 1] == DROPPED


def test_naive_takes_the_most_frequent_relation():
    c = np.zeros((2, 2, 13))
    c[0, 1, B.index], c[0, 1, M.index] = 2, 3
    r = naive_relations(c)
    assert r[0, 1] == M.index and r[1, 0] == -1


def test_observations_count_like_the_model():
    ds = load_dataset(ROOT / "tasks" / "muesli")
    obs = Observations.of(ds.demonstrations[:2])
    i, j = obs.actions.index("hold bowl"), obs.actions.index("pour milk")
    # hold bowl occurs three times per demonstration: once containing pour milk, twice before or after it
    assert obs.counts[0, i, j].sum() == 3 and obs.counts[0, i, j, C.index] == 1
    model = TemporalTaskModel()  # summed over the demonstrations, the counts are the model's
    for d in ds.demonstrations[:2]:
        model.add(d)
    arr = model.arrays()
    ix = [obs.actions.index(a) for a in arr.actions]
    assert len(ix) == len(obs.actions) and np.array_equal(obs.counts.sum(axis=0)[np.ix_(ix, ix)], arr.frequencies)


@pytest.mark.parametrize("text, expected", [
    ("", Noise()), ("errors=0.1", Noise(errors=0.1)), ("jitter=0.05, drop=0.02,spurious=0.1", Noise(0.05, 0.02, 0.1)),
])
def test_noise_parse(text, expected):
    assert Noise.parse(text) == expected


@pytest.mark.parametrize("text", ["errors", "errors=x", "wobble=1", "drop=1.5", "jitter=-1", "drop=0.1,drop=0.2"])
def test_noise_parse_rejects(text):
    with pytest.raises(InputError):
        Noise.parse(text)


@pytest.fixture(scope="module")
def motor():
    return load_dataset(ROOT / "tasks" / "motor_disassembly")


def test_erroneous_demonstrations_violate_a_true_constraint(motor):
    rng = np.random.default_rng(4)
    for k in range(10):
        d = erroneous(motor.spec, rng, f"e{k}")
        assert violations(motor.spec, d), d.name


def test_apply_noise_is_seeded_and_leaves_the_dataset_alone(motor):
    noise = Noise(jitter=0.05, drop=0.05, spurious=0.05, errors=0.1)
    before = motor.demonstrations
    a, b = apply_noise(motor, noise, seed=3), apply_noise(motor, noise, seed=3)
    assert a == b and motor.demonstrations == before
    assert sum(d.name.endswith("_erroneous") for d in a) == round(0.1 * 216)
    n_clean = sum(len(t) for d in before for t in d.tracks.values())
    n_noisy = sum(len(t) for d in a for t in d.tracks.values())
    assert n_noisy != n_clean
    for d in a:  # still valid demonstrations: one action at a time per hand
        for t in d.tracks.values():
            assert all(x.end <= y.start and x.start < x.end for x, y in zip(t, t[1:]))
    jittered = apply_noise(motor, Noise(jitter=0.05), seed=3)
    shifts = [abs(x.start - y.start) for d, e in zip(before, jittered) for t in d.tracks
              for x, y in zip(d.tracks[t], e.tracks[t])]
    assert len(shifts) == n_clean and 0.01 < np.median(shifts) < 0.1


def test_erroneous_noise_needs_a_spec(motor):
    bare = Dataset("bare", motor.demonstrations, motor.truth, None)
    with pytest.raises(InputError, match="spec.json"):
        apply_noise(bare, Noise(errors=0.1))
    assert len(apply_noise(bare, Noise(jitter=0.1))) == 216  # the other kinds need no spec


def test_scenario_adds_every_demonstration_once():
    order = scenario_order(30, seed=1, k=2)
    assert sorted(order) == list(range(30))
    assert not np.array_equal(order, scenario_order(30, seed=1, k=3))


def test_run_scenario_scores_every_step(motor):
    demos = motor.demonstrations[:12]
    r = run_scenario(demos, Observations.of(demos), Truth.of(motor.truth), scenario_order(12, 0, 0))
    assert r.precision.shape == r.recall.shape == r.correct.shape == (len(METHODS), 12)
    assert np.all(r.recall[0] >= 0.99)


def test_processes_give_the_same_curves_as_one(motor):
    small = Dataset("small", motor.demonstrations[::9], motor.truth, motor.spec)
    one = evaluate(small, scenarios=4, seed=2, workers=1)
    two = evaluate(small, scenarios=4, seed=2, workers=2)
    assert one.to_dict() == two.to_dict()
    curve = one.methods["ttm"]
    assert one.at("ttm", 3)["recall_mean"] == curve.recall_mean[2]
    assert one.at("ttm", 1000)["n_demos"] == 24  # past the end: the last
    with pytest.raises(ValueError, match="from 1"):
        one.at("ttm", 0)
    doc = one.to_dict()
    assert set(doc) == {"dataset", "scenarios", "methods"} and set(doc["methods"]) == set(METHODS)
    for curve in doc["methods"].values():
        assert set(curve) == {"n_demos", "precision_mean", "precision_std", "recall_mean", "recall_std", "correct_fraction"}
        assert curve["n_demos"] == list(range(1, 25))


def test_load_dataset_errors_name_the_folder(tmp_path):
    with pytest.raises(InputError, match="ground_truth.json"):
        load_dataset(tmp_path)
    (tmp_path / "ground_truth.json").write_text("{}")
    with pytest.raises(InputError, match="ttm-structure/1"):
        load_dataset(tmp_path)


MUESLI = ROOT / "tasks" / "muesli"


def small_muesli(folder, truth=None, spec=None):
    """A dataset folder: three muesli demonstrations, the muesli ground truth (or ``truth``), ``spec`` if given."""
    (folder / "ground_truth.json").write_text(json.dumps(truth) if truth is not None else (MUESLI / "ground_truth.json").read_text())
    if spec:
        (folder / "spec.json").write_text(pathlib.Path(spec).read_text())
    (folder / "demonstrations").mkdir()
    for f in sorted((MUESLI / "demonstrations").glob("*.json"))[:3]:
        (folder / "demonstrations" / f.name).write_text(f.read_text())
    return folder


def _cyclic(d):
    d["subtask_relations"] = [{"from": "S1", "relation": "before", "to": "S2"},
                              {"from": "S2", "relation": "before", "to": "S1"}]


@pytest.mark.parametrize("change, message", [
    (lambda d: d.clear(), "not a ttm-structure/1 document"),
    (lambda d: d["subtasks"][0].pop("actions"), "missing key 'actions'"),
    (lambda d: d.update(subtask_relations=[{"from": "S1", "relation": "before", "to": "S9"}]), "unknown subtasks: S9"),
    (_cyclic, "subtask_relations form a cycle"),
    (lambda d: d["subtasks"][0]["actions"].append("fly kite"), "'fly kite' appear in no demonstration"),
])
def test_bad_ground_truth_is_an_input_error_naming_the_file(tmp_path, change, message):
    doc = json.loads((MUESLI / "ground_truth.json").read_text())
    change(doc)
    with pytest.raises(InputError, match=message) as e:
        load_dataset(small_muesli(tmp_path, truth=doc))
    assert str(e.value).startswith(str(tmp_path / "ground_truth.json"))


def test_a_spec_of_another_task_is_an_input_error(tmp_path):
    small_muesli(tmp_path, spec=ROOT / "tasks" / "motor_disassembly" / "spec.json")
    with pytest.raises(InputError, match="not the spec of ground_truth.json: actions only in the spec: .*'hold motor'"):
        load_dataset(tmp_path)
    (tmp_path / "spec.json").write_text((MUESLI / "spec.json").read_text())
    assert load_dataset(tmp_path).spec is not None


def test_ground_truth_that_is_not_an_object(tmp_path):
    (tmp_path / "ground_truth.json").write_text("[]")
    with pytest.raises(InputError, match=r"not a ttm-structure/1 document \(format: .list.\)"):
        load_dataset(tmp_path)


@pytest.mark.parametrize("kwargs, message", [({"scenarios": 0}, "at least one scenario"), ({"seed": -1}, "seed must be >= 0")])
def test_evaluate_rejects_bad_arguments(motor, kwargs, message):
    with pytest.raises(InputError, match=message):
        evaluate(motor, workers=1, **kwargs)
