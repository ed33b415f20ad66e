"""``ttm.parallel``: the executor seam and its local processes."""

import os

import pytest

from ttm.parallel import LocalExecutor, batches


def _power(shared, item):
    return item ** shared


def _die_on_3(shared, item):
    if item == 3:
        os._exit(1)
    return item


def test_batches_cover_every_item_once_in_order():
    assert [list(b) for b in batches(7, 3)] == [[0, 1, 2], [3, 4, 5], [6]]
    assert batches(0, 3) == []


@pytest.mark.parametrize("workers, batch", [(1, None), (2, 1), (2, 4)])
def test_every_item_comes_back_once_with_its_index(workers, batch):
    outcomes = list(LocalExecutor(workers, batch).map(_power, 2, list(range(11))))
    assert sorted(o.index for o in outcomes) == list(range(11))
    assert all(o.value == o.index ** 2 and o.error is None for o in outcomes)


def test_an_exception_of_the_function_propagates():
    with pytest.raises(TypeError):
        list(LocalExecutor(2, 1).map(_power, "x", [1, 2]))


def test_a_dead_worker_loses_its_items_as_errors_not_the_sweep():
    outcomes = list(LocalExecutor(2, 1).map(_die_on_3, None, list(range(4))))
    assert sorted(o.index for o in outcomes) == [0, 1, 2, 3]
    lost = [o for o in outcomes if o.error]
    assert 3 in {o.index for o in lost} and all("worker process died" in o.error for o in lost)
    assert all(o.value == o.index for o in outcomes if not o.error)
