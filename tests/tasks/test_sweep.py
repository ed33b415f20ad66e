"""``ttm mission sweep`` on local processes: statistics, the ttm-sweep/1 file, the report's re-run commands,
one raising mission among good ones, and bad input."""

import json
import shlex
import shutil
import sys

import pytest

from tasks.cleanup import DEMONSTRATIONS, SCENE
from tasks.cli import main
from tasks.sweep.stats import first_reason, statistics, wilson
from tasks.sweep.sweep import Parameters, Record, Sweep, plan_sweep, run_sweep
from ttm.parallel import LocalExecutor

FIVE = SCENE.parent / "examples" / "five_objects"


@pytest.mark.parametrize("k, n, lo, hi", [(5, 10, 0.2366, 0.7634), (0, 10, 0.0, 0.2775), (10, 10, 0.7225, 1.0),
                                          (81, 100, 0.7222, 0.8749)])
def test_wilson_interval_matches_the_published_values(k, n, lo, hi):
    a, b = wilson(k, n)
    assert a == pytest.approx(lo, abs=1e-4) and b == pytest.approx(hi, abs=1e-4)


def _record(history, success=False, message="deadlock: x", objects=3, index=0):
    mission = {"success": success, "message": message, "history": history, "sim_time_s": 10.0}
    return Record(index, 1, objects, None, {}, mission, 0.5)


def _attempt(status, reason=""):
    return {"child": "s", "start_tick": 1, "end_tick": 2, "status": status, "reason": reason,
            "start_time": 0.0, "end_time": 1.0}


def test_first_reason_prefers_a_failed_attempt_to_a_wait_and_drops_the_object():
    waited = _record([_attempt("deferred", "not visible"), _attempt("failure", "slipped"), _attempt("failure", "timeout")])
    assert first_reason(waited) == "slipped"
    assert first_reason(_record([_attempt("deferred", "blocked: soy_milk on top")])) == "blocked"
    assert first_reason(_record([], message="timeout: the mission did not end within 120 simulated s")) == "timeout"
    assert first_reason(_record([_attempt("success")], message="all 3 subtasks done: a, b, c")) == "not in the box"
    assert first_reason(_record([_attempt("success")], success=True)) == ""


def test_statistics_group_by_objects_and_deferrals():
    records = [_record([_attempt("success")], True, objects=2, index=0),
               _record([_attempt("deferred", "not visible"), _attempt("success")], True, objects=2, index=1),
               _record([_attempt("failure", "slipped"), _attempt("interrupted", "preempted")], objects=3, index=2)]
    s = statistics(records)
    assert (s.overall.successes, s.overall.n) == (2, 3)
    assert {k: (r.successes, r.n) for k, r in s.by_objects.items()} == {2: (2, 2), 3: (0, 1)}
    assert [(row.deferrals, row.rate.successes, row.rate.n, row.attempts) for row in s.by_deferrals] == [
        (0, 1, 2, 1.0), (1, 1, 1, 1.0)]
    assert [(reason, [r.index for r in rs]) for reason, rs in s.reasons] == [("slipped", [2])]


@pytest.fixture(scope="module")
def scene_dir(tmp_path_factory):
    """Two scene files: the paper's clean-up scene and the five-object example with its demonstrations."""
    root = tmp_path_factory.mktemp("scenes")
    shutil.copy(SCENE, root / "cleanup.json")
    shutil.copytree(FIVE, root / "five_objects")
    return root


def test_the_same_missions_on_one_and_on_two_processes(scene_dir):
    plan = plan_sweep(Parameters(3, seed=3, scene_dir=str(scene_dir)))
    assert [m.scene_file.endswith(("cleanup.json", "scene.json")) for m in plan.missions] == [True] * 3
    assert len({m.seed for m in plan.missions}) == 3  # three jitters
    one = run_sweep(plan, LocalExecutor(1))
    two = run_sweep(plan, LocalExecutor(2, batch=1))
    assert [r.outcome() for r in one.records] == [r.outcome() for r in two.records]
    assert [r.index for r in two.records] == [0, 1, 2]
    assert {r.objects for r in one.records} == {3, 5}
    assert all(r.wall_time_s > 0 for r in one.records)


def test_random_missions_are_fixed_by_seed_and_index_and_rerun_alone(capsys):
    small, large = plan_sweep(Parameters(3, (2, 4), seed=7)), plan_sweep(Parameters(6, (2, 4), seed=7))
    assert large.missions[:3] == small.missions  # a mission does not depend on the sweep's size
    assert {m.objects for m in large.missions} <= {2, 3, 4}
    assert plan_sweep(Parameters(3, (2, 4), seed=8)).missions != small.missions
    record = run_sweep(small, LocalExecutor(1)).records[0]
    words = shlex.split(record.rerun())
    assert words == ["ttm", "mission", "cleanup", "--random-scene", str(record.seed), "--objects", str(record.objects)]
    main([*words[1:], "--json"])
    again = json.loads(capsys.readouterr().out)
    assert again.pop("random_scene") == record.scene and record.scene["objects"] == record.objects
    assert {k: v for k, v in again.items() if k != "wall_time_s"} == record.outcome()["mission"]


def test_json_round_trips_and_from_prints_the_same_summary(scene_dir, tmp_path, capsys):
    out = tmp_path / "sweep.json"
    assert main(["mission", "sweep", "--scene-dir", str(scene_dir), "--workers", "1", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    doc = json.loads(out.read_text())
    assert doc["format"] == "ttm-sweep/1" and doc["parameters"]["scenes"] == 2 and doc["parameters"]["objects"] is None
    assert [r["seed"] for r in doc["records"]] == [None, None]  # each file once, as it is
    assert set(doc["records"][0]) >= {"seed", "scene", "mission", "wall_time_s"}
    assert doc["records"][0]["scene"]["names"] == ["rusk", "soy_milk", "cereal_bars"]
    assert Sweep.load(out).to_dict() == doc
    assert "success: 2/2 = 100.0% (95% Wilson interval 34.2%-100.0%)" in printed
    assert main(["mission", "sweep", "--from", str(out)]) == 0
    assert capsys.readouterr().out == printed


@pytest.fixture(scope="module")
def failing(tmp_path_factory):
    """The clean-up scene learnt from the 9 synthetic demonstrations alone (a deadlock: the paper's
    initial plan), and a scene whose demonstrations need a skill the robot lacks (the mission raises)."""
    root = tmp_path_factory.mktemp("failing")
    synthetic = root / "synthetic"
    synthetic.mkdir()
    for f in DEMONSTRATIONS.glob("synthetic_*.json"):
        shutil.copy(f, synthetic / f.name)
    bad = root / "scenes" / "unskilled"
    (bad / "demonstrations").mkdir(parents=True)
    shutil.copy(SCENE, bad / "scene.json")
    shutil.copy(SCENE, root / "scenes" / "cleanup.json")
    (root / "paper").mkdir()
    shutil.copy(SCENE, root / "paper" / "cleanup.json")
    demo = json.loads((DEMONSTRATIONS / "synthetic_1.json").read_text())
    demo["tracks"]["right"][0]["action"] = "push"
    (bad / "demonstrations" / "push.json").write_text(json.dumps(demo))
    return root


def test_a_failed_mission_in_the_report_is_rerun_exactly_by_its_command(failing, tmp_path, capsys):
    report, plot, out = tmp_path / "r.html", tmp_path / "f.png", tmp_path / "s.json"
    code = main(["mission", "sweep", "--scene-dir", str(failing / "paper"), "--scenes", "2", "--demos",
                 str(failing / "synthetic"), "--workers", "2", "--report", str(report), "--plot", str(plot),
                 "--json", str(out)])
    assert code == 0
    printed = capsys.readouterr().out
    assert "success: 0/2" in printed and "not visible" in printed
    sweep = Sweep.load(out)
    page = report.read_text()
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for r in sweep.records:
        assert first_reason(r) == "not visible" and r.mission["message"].startswith("deadlock")
        assert f'id="mission-{r.index}"' in page
        command = r.rerun()
        assert f"<code>{command}</code>" in page.replace("&#x27;", "'")
        words = shlex.split(command)
        assert words[:3] == ["ttm", "mission", "cleanup"] and "--seed" in words and "--demos" in words
        assert main(words[1:] + ["--json"]) == 1
        again = json.loads(capsys.readouterr().out)
        assert {k: v for k, v in again.items() if k != "wall_time_s"} == r.outcome()["mission"]
    # The debug column's command writes the mission's own report page where the sweep page links to it.
    first = sweep.records[0]
    href = f"r.mission-{first.index}.html"
    assert f'<a href="{href}">mission page</a>' in page
    debug = page.split(f'<a href="{href}">mission page</a>, written by <code>')[1].split("</code>")[0]
    words = shlex.split(debug.replace("&#x27;", "'"))
    assert words[-2:] == ["--report", str(tmp_path / href)]
    assert main(words[1:] + ["--quiet"]) == 1
    capsys.readouterr()
    mission_page = (tmp_path / href).read_text()
    assert mission_page.startswith("<!DOCTYPE html>") and "not visible" in mission_page


def test_one_raising_mission_loses_no_other_result(failing, tmp_path, capsys):
    out = tmp_path / "s.json"
    code = main(["mission", "sweep", "--scene-dir", str(failing / "scenes"), "--workers", "2", "--json", str(out)])
    printed = capsys.readouterr().out
    assert code == 1  # a mission raised: the software's fault, not the robot's
    assert "success: 1/2" in printed and "1 mission(s) raised" in printed
    good, bad = sorted(Sweep.load(out).records, key=lambda r: "unskilled" in r.scene_file)
    assert good.success and not bad.success and bad.error and first_reason(bad) == "error"
    assert bad.mission["message"].startswith("error: MissingSkillError") and "push" in bad.mission["message"]


@pytest.mark.parametrize("doc, message", [
    ("{", "malformed JSON"),
    ('{"format": "ttm-sweep/2"}', "not a ttm-sweep/1 file"),
    ('{"format": "ttm-sweep/1", "parameters": {"scenes": "ten"}, "retried_tasks": 0, "wall_time_s": 1, '
     '"records": []}', "parameters: missing key"),
    ('{"format": "ttm-sweep/1", "parameters": {"scenes": 1, "objects": null, "seed": 0, "scene_dir": null, "demos": null, '
     '"concurrent": false, "engine": "1 process"}, "retried_tasks": 0, "wall_time_s": 1, "records": [{"index": 0}]}',
     "record 0: missing key 'seed'"),
    ('{"format": "ttm-sweep/1", "parameters": {"scenes": 1, "objects": [2, 3], "seed": 0, "scene_dir": null, '
     '"demos": null, "concurrent": false, "engine": "1 process"}, "retried_tasks": 0, "wall_time_s": 1, "records": '
     '[{"index": 0, "seed": 1, "objects": 2, "scene_file": null, "scene": {}, "mission": {"success": "yes"}, '
     '"wall_time_s": 1, "demos": null, "concurrent": false}]}', "record 0: mission success must be true or false"),
])
def test_a_corrupt_sweep_file_is_exit_2_in_one_line(tmp_path, capsys, doc, message):
    bad = tmp_path / "bad.json"
    bad.write_text(doc)
    assert main(["mission", "sweep", "--from", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(bad) in err and message in err


@pytest.mark.parametrize("argv, message", [
    (["--objects", "8-2"], "--objects 8-2: need 1 <= MIN <= MAX"),
    (["--objects", "lots"], "expected MIN-MAX"),
    (["--objects", "2-11"], "random scenes have 1 to 10 objects"),
    (["--scenes", "0"], "--scenes must be >= 1"),
    (["--workers", "0"], "--workers must be >= 1"),
    (["--scene-dir", "nowhere"], "--scene-dir nowhere: not a folder"),
    (["--scene-dir", str(SCENE.parent), "--objects", "2-3"], "--objects is for random scenes"),
    (["--plot", "out.svg"], "--plot out.svg: the figure is written as PNG"),
    (["--scene-dir", str(SCENE.parent), "--demos", str(FIVE / "demonstrations")],
     "scene.json: the demonstrations handle objects the scene does not have"),
    (["--json", "s.json", "--report", "s.json"], "--report s.json: is also the --json file"),
    (["--json", "no/such/folder/s.json"], "--json no/such/folder/s.json: the folder"),
    (["--from", "s.json", "--scenes", "3"], "--from reads a finished sweep"),
])
def test_bad_input_is_exit_2(capsys, argv, message):
    assert main(["mission", "sweep", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


def test_the_progress_bar_is_drawn_on_a_terminal_only(monkeypatch, scene_dir):
    import io

    from tasks.sweep.command import _progress

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    monkeypatch.setattr("sys.stderr", io.StringIO())
    assert _progress(2) is None
    terminal = Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    run_sweep(plan_sweep(Parameters(2, scene_dir=str(scene_dir)), scenes_given=False), LocalExecutor(1), _progress(2))
    assert "2/2" in terminal.getvalue() and "succeeded" in terminal.getvalue()


@pytest.mark.parametrize("command", [["mission", "sweep", "--scene-dir", str(FIVE)], ["eval", "muesli"]])
def test_ray_without_ray_installed_is_exit_2_saying_how_to_install_it(monkeypatch, capsys, command):
    monkeypatch.setitem(sys.modules, "ray", None)  # as if not installed
    assert main([*command, "--ray"]) == 2
    assert "pip install -e '.[ray]'" in capsys.readouterr().err


def test_a_concurrent_sweep_runs_each_mission_with_both_arms_and_reruns_it_so(tmp_path, capsys):
    scenes = tmp_path / "scenes"
    scenes.mkdir()
    shutil.copy(SCENE, scenes / "cleanup.json")
    out = tmp_path / "s.json"
    assert main(["mission", "sweep", "--scene-dir", str(scenes), "--concurrent", "--workers", "1", "--json", str(out)]) == 0
    (record,) = Sweep.load(out).records
    assert record.concurrent and Sweep.load(out).parameters.concurrent
    assert record.rerun().endswith("--concurrent") and "--demos" not in record.rerun()
    assert record.success, record.mission["message"]
    # the concurrent mission itself: the same as ttm mission cleanup --concurrent on that scene
    capsys.readouterr()
    assert main(shlex.split(record.rerun())[1:] + ["--json"]) == 0
    alone = json.loads(capsys.readouterr().out)
    assert {k: v for k, v in alone.items() if k != "wall_time_s"} == {k: v for k, v in record.mission.items() if k != "wall_time_s"}


def test_the_ten_object_scene_that_once_had_no_layout_is_generated():
    from tasks.cleanup import random_scene

    scene = random_scene(685236309, objects=10)  # issue 13: it raised "no layout of 10 objects found"
    assert len(scene.scene.objects) == 10 and scene.seed == 685236309
