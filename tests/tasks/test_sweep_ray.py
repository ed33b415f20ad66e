"""Sweeps and evaluations on a real local Ray (two CPUs, one Ray session for the module): the same records as
local processes, a killed worker's task retried, ``ttm eval --ray`` equal to ``ttm eval``."""

import dataclasses
import functools
import json
import os
import sys

import pytest

ray = pytest.importorskip("ray", reason="Ray is not installed (pip install -e '.[ray]')")

from tasks.cli import main  # noqa: E402
from tasks.sweep.ray_executor import RayExecutor  # noqa: E402
from tasks.sweep.sweep import Parameters, Sweep, plan_sweep, run_sweep  # noqa: E402
from ttm.parallel import LocalExecutor  # noqa: E402

# the killing wrapper below is defined here, in a module Ray's workers cannot import by name
ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])


@pytest.fixture(scope="module", autouse=True)
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, logging_level="WARNING")
    yield
    ray.shutdown()


ARGV = ["--scenes", "8", "--objects", "2-3", "--seed", "5"]


@pytest.fixture(scope="module")
def plan():
    """Eight random scenes of two or three objects."""
    return plan_sweep(Parameters(8, (2, 3), seed=5))


@pytest.fixture(scope="module")
def one_process(plan):
    return [r.outcome() for r in run_sweep(plan, LocalExecutor(1)).records]


def test_eight_scenes_on_ray_equal_two_workers_and_one_process(plan, one_process, tmp_path, capsys):
    out = tmp_path / "ray.json"
    assert main(["mission", "sweep", *ARGV, "--ray", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "on ray local" in printed and "ray: 0 task(s) retried" in printed
    on_ray = Sweep.load(out)
    assert on_ray.parameters.engine == "ray local" and on_ray.retried == 0
    assert [r.outcome() for r in on_ray.records] == one_process
    assert [r.outcome() for r in run_sweep(plan, LocalExecutor(2, batch=3)).records] == one_process
    assert {r.objects for r in on_ray.records} == {2, 3} and len({r.seed for r in on_ray.records}) == 8
    assert ray.is_initialized()  # the command used the session it found and left it running


def _die_once(marker, fn, shared, item):
    """``fn``, but the first call for item 0 kills the worker process that runs it."""
    if item.index == 0:
        try:
            os.close(os.open(marker, os.O_CREAT | os.O_EXCL))
        except FileExistsError:
            pass
        else:
            os._exit(1)
    return fn(shared, item)


class _Killing:
    """An executor whose tasks kill their worker once, on purpose."""

    def __init__(self, inner, marker):
        self.inner, self.marker = inner, marker

    @property
    def retried(self):
        return self.inner.retried

    def map(self, fn, shared, items):
        return self.inner.map(functools.partial(_die_once, self.marker, fn), shared, items)


def test_a_task_killed_inside_a_ray_worker_is_retried_and_the_sweep_completes(plan, one_process, tmp_path):
    executor = _Killing(RayExecutor(batch=2), str(tmp_path / "killed"))
    sweep = run_sweep(dataclasses.replace(plan, missions=plan.missions[:4]), executor)
    assert (tmp_path / "killed").exists()  # the worker did die
    assert sweep.retried == 1
    assert [r.outcome() for r in sweep.records] == one_process[:4]


def test_eval_on_ray_equals_eval_without(tmp_path, capsys):
    base = ["eval", "motor_disassembly", "--scenarios", "20", "--quiet"]
    assert main([*base, "--ray", "--json", str(tmp_path / "ray.json")]) == 0
    on_ray = capsys.readouterr().out
    assert main([*base, "--json", str(tmp_path / "local.json")]) == 0
    local = capsys.readouterr().out
    assert json.loads((tmp_path / "ray.json").read_text()) == json.loads((tmp_path / "local.json").read_text())
    assert on_ray.split("\n", 1)[1] == local.split("\n", 1)[1]  # the tables; the first line has the time
