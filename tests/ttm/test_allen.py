"""Soft Allen relations: the fast relate agrees with the paper's literal recursive definition."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ttm.allen import RELATIONS, _holds, Relation, composition_table, relate, relate_recursive, relation_matrix

# Times on a coarse grid hit the margin boundaries exactly, where an off-by-one-ulp would show.
grid_time = st.integers(0, 400).map(lambda k: k * 0.01)
any_time = st.floats(0, 5, allow_nan=False)
time = st.one_of(grid_time, any_time)
margin = st.one_of(st.sampled_from([0.0, 0.33, 0.1, 0.5, 0.0015]), st.floats(0, 0.6))


@st.composite
def interval(draw):
    a, b = draw(time), draw(time)
    if a == b:
        b = a + draw(st.sampled_from([0.001, 0.01, 0.2, 0.33, 0.34]))
    return (min(a, b), max(a, b))


@given(interval(), interval(), margin)
@settings(max_examples=3000, deadline=None)
def test_relate_equals_literal_recursion(x, y, m):
    assert relate(x, y, m) is relate_recursive(x, y, m)


@given(interval(), interval(), margin)
@settings(max_examples=1000, deadline=None)
def test_inverse_symmetry(x, y, m):
    assert relate(y, x, m) is relate(x, y, m).inverse


@given(st.lists(interval(), min_size=1, max_size=25), margin)
@settings(max_examples=200, deadline=None)
def test_relation_matrix_matches_pairwise(intervals, m):
    mat = relation_matrix([a for a, _ in intervals], [b for _, b in intervals], m)
    for i, x in enumerate(intervals):
        for j, y in enumerate(intervals):
            if i != j:
                assert RELATIONS[mat[i, j]] is relate_recursive(x, y, m)


@pytest.mark.parametrize(
    "x, y, expected",
    [
        ((0, 1), (2, 3), Relation.BEFORE),
        ((0, 1), (1, 2), Relation.MEETS),
        ((0, 2), (1, 3), Relation.OVERLAPS),
        ((0, 1), (0, 2), Relation.STARTS),
        ((1, 2), (0, 2), Relation.FINISHES),
        ((1, 2), (0, 3), Relation.DURING),
        ((0, 1), (0, 1), Relation.EQUALS),
        ((2, 3), (0, 1), Relation.AFTER),
    ],
)
def test_crisp_relations_at_margin_zero(x, y, expected):
    assert relate(x, y, 0) is expected


def test_soft_margin_absorbs_small_offsets():
    # 0.2 s gap: "meets" under the paper's 330 ms margin, "before" when crisp.
    assert relate((0, 2), (2.2, 4)) is Relation.MEETS
    assert relate((0, 2), (2.2, 4), 0) is Relation.BEFORE
    # starts 0.3 s apart and ends 0.1 s apart: equals under the margin.
    assert relate((0, 3), (0.3, 3.1)) is Relation.EQUALS


def test_short_intervals_are_disambiguated_by_lowering_the_margin():
    # At m_n = 0.2 s both "meets" and "equals" hold, down to 0.1 s "meets" and "starts"; the first
    # margin below 0.1 s leaves "overlaps" alone.
    x, y = (0.0, 0.2), (0.1, 0.35)
    holding = [r for r in RELATIONS if _holds(r, x, y, 0.2)]
    assert set(holding) == {Relation.MEETS, Relation.EQUALS}
    assert relate(x, y) is relate_recursive(x, y) is Relation.OVERLAPS


@pytest.mark.parametrize("bad", [(1, 1), (2, 1), (0, math.nan), (0, math.inf), ("a", 1)])
def test_invalid_intervals_are_rejected(bad):
    with pytest.raises(ValueError):
        relate(bad, (0, 1))


def test_inverse_is_an_involution_and_equals_is_symmetric():
    for r in RELATIONS:
        assert r.inverse.inverse is r
    assert Relation.EQUALS.inverse is Relation.EQUALS
    assert [r.value for r in RELATIONS] == [
        "before", "meets", "overlaps", "starts", "finishes", "during", "equals",
        "after", "met_by", "overlapped_by", "started_by", "finished_by", "contains",
    ]


def test_composition_table_matches_allen():
    t = composition_table()
    assert t[Relation.BEFORE.index][Relation.BEFORE.index] == {Relation.BEFORE}
    assert t[Relation.MEETS.index][Relation.MEETS.index] == {Relation.BEFORE}
    assert t[Relation.DURING.index][Relation.CONTAINS.index] == set(RELATIONS)
    assert t[Relation.EQUALS.index][Relation.OVERLAPS.index] == {Relation.OVERLAPS}
    assert t[Relation.STARTS.index][Relation.STARTED_BY.index] == {Relation.STARTS, Relation.EQUALS, Relation.STARTED_BY}
    # the table's converse property: (r1 o r2)^-1 == r2^-1 o r1^-1
    for a in RELATIONS:
        for b in RELATIONS:
            assert {r.inverse for r in t[a.index][b.index]} == t[b.inverse.index][a.inverse.index]
    assert np.all([len(cell) > 0 for row in t for cell in row])
