"""The model's stated limits (issue 10): exact in any order below them, refused above them, unchanged when
refused."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ttm.allen import MAX_MARGIN
from ttm.demonstration import MAX_WEIGHT, Demonstration, DemonstrationError, Segment
from ttm.model import MAX_TOTAL_WEIGHT, ModelError, TemporalTaskModel


def _demo(name, weight, *actions):
    segs = tuple(Segment(float(k), k + 0.5, verb, "x") for k, verb in enumerate(actions))
    return Demonstration(name, {"left": segs}, weight)


weights = st.one_of(st.just(MAX_WEIGHT), st.just(0.0), st.floats(0, MAX_WEIGHT), st.integers(0, int(MAX_WEIGHT)))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(weights, st.permutations(["lift", "drop", "push", "pull"])), min_size=1, max_size=12), st.randoms())
def test_weights_up_to_the_limit_give_the_same_model_in_any_order(items, rng):
    demos = [_demo(f"d{k}", w, *verbs) for k, (w, verbs) in enumerate(items)]
    shuffled = demos[:]
    rng.shuffle(shuffled)
    one, other = TemporalTaskModel(), TemporalTaskModel()
    one.update(demos)
    for d in shuffled:
        other.add(d)
    assert one == other
    assert one.total_weight == pytest.approx(sum(d.weight for d in demos), rel=1e-12, abs=1e-5)


def test_a_weight_above_the_limit_is_refused_naming_the_demonstration():
    with pytest.raises(DemonstrationError, match=r"'weight' must be a number >= 0 and <= 1e\+06"):
        _demo("heavy", 1e13, "lift")
    model = TemporalTaskModel()
    with pytest.raises(ModelError, match=r"demonstration 'd': weight must be a number >= 0 and <= 1e\+06, got 1e\+300"):
        model.add(_demo("d", 1, "lift", "drop"), weight=1e300)
    assert model == TemporalTaskModel()


def test_a_summed_weight_above_the_limit_is_refused_before_the_model_changes():
    model = TemporalTaskModel()
    model.update([_demo(f"d{k}", MAX_WEIGHT, "lift", "drop") for k in range(9000)])
    before = model.copy()
    with pytest.raises(ModelError, match="above the model's exact limit 9.0072e"):
        model.update([_demo(f"e{k}", MAX_WEIGHT, "lift", "drop") for k in range(8)])
    assert model == before and model.total_weight <= MAX_TOTAL_WEIGHT


def test_frequencies_of_recurring_actions_are_bounded_before_the_model_changes():
    many = _demo("many", MAX_WEIGHT, *(["lift", "drop"] * 2200))  # 2200 x 2200 occurrence pairs at 10^6
    model = TemporalTaskModel()
    with pytest.raises(ModelError, match="relation frequencies could reach .* above the model's exact limit"):
        model.add(many)
    assert model == TemporalTaskModel()
    model.add(_demo("few", MAX_WEIGHT, *(["lift", "drop"] * 50)))  # far below: fine


@pytest.mark.parametrize("margin", [MAX_MARGIN + 1e-9, 1e7, 1e308, float("nan"), -1])
def test_margins_beyond_the_bound_are_refused(margin):
    with pytest.raises(ModelError, match="the margin"):
        TemporalTaskModel(margin)
    TemporalTaskModel(MAX_MARGIN)
