"""Issue 3 §5, as tests: the paper's Fig. 3/4 claims on the shipped datasets, and robustness to human error.

These use 20 scenarios per run instead of the command's 100 to stay fast (the curves' means move by a few
hundredths; the thresholds below hold with margin, see the README's 100-scenario figures).
"""

import pathlib

import pytest

from ttm.evaluation import Noise, evaluate, load_dataset

ROOT = pathlib.Path(__file__).parents[2]
SCENARIOS = 20


@pytest.fixture(scope="module")
def motor():
    return load_dataset(ROOT / "tasks" / "motor_disassembly")


@pytest.fixture(scope="module")
def motor_clean(motor):
    return evaluate(motor, scenarios=SCENARIOS, seed=0, workers=2)


def test_motor_recall_is_saturated_from_the_first_demonstration(motor_clean):
    ttm = motor_clean.methods["ttm"]
    assert len(ttm.recall_mean) == 216
    assert min(ttm.recall_mean) >= 0.99


def test_motor_precision_rises(motor_clean):
    p = motor_clean.methods["ttm"].precision_mean
    assert p[0] < 0.5  # one demonstration orders the two subtasks: every cross pair is a false positive
    assert p[0] < p[4] < p[9] <= p[-1]
    assert p[-1] == pytest.approx(1.0)


def test_motor_independence_found_by_10_demonstrations(motor_clean):
    correct = motor_clean.methods["ttm"].correct_fraction
    assert correct[0] == 0.0  # a single demonstration always shows one order
    assert correct[9] >= 0.8
    assert correct[-1] == 1.0


def test_naive_baseline_never_finds_the_independence(motor_clean):
    assert max(motor_clean.methods["naive"].correct_fraction) == 0.0
    assert motor_clean.methods["naive"].precision_mean[-1] < motor_clean.methods["ttm"].precision_mean[-1]


def test_muesli_exactly_right_with_all_60():
    ds = load_dataset(ROOT / "tasks" / "muesli")
    ev = evaluate(ds, scenarios=4, seed=0, workers=2)  # every scenario ends with the same 60 demonstrations
    ttm = ev.methods["ttm"]
    assert ttm.n_demos[-1] == 60
    assert ttm.correct_fraction[-1] == 1.0
    assert ttm.recall_mean[-1] == 1.0


def test_soft_model_survives_10_percent_erroneous_demonstrations(motor):
    ev = evaluate(motor, scenarios=SCENARIOS, seed=0, noise=Noise(errors=0.1), workers=2)
    ttm, vs = ev.methods["ttm"], ev.methods["version_space"]
    assert ttm.recall_mean[-1] >= 0.95
    assert vs.recall_mean[-1] < 0.95 and vs.recall_mean[-1] < ttm.recall_mean[-1] - 0.2
    assert ttm.correct_fraction[-1] == 1.0
