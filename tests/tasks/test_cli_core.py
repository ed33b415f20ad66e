"""The ``ttm learn`` and ``ttm infer`` commands, run as a user runs them."""

import json
import os
import shutil
import subprocess
import sys

import pytest

from tasks.cli import main
from ttm.model import TemporalTaskModel

DEMOS = "tasks/cleanup/demonstrations"
SYNTHETIC = [f"{DEMOS}/synthetic_{k}.json" for k in range(1, 10)]


def test_learn_then_infer_json(tmp_path, capsys):
    model = tmp_path / "m.json"
    assert main(["learn", *SYNTHETIC, "-o", str(model)]) == 0
    assert main(["infer", str(model), "--format", "json", "-o", str(tmp_path / "s.json")]) == 0
    s = json.loads((tmp_path / "s.json").read_text())
    assert [r["from"] + r["to"] for r in s["subtask_relations"]] == ["S1S2", "S2S3"]
    # extend the model with the human demonstration (its file says weight 9)
    assert main(["learn", f"{DEMOS}/human_1.json", "--model", str(model), "-o", str(model)]) == 0
    assert TemporalTaskModel.load(model).n_demonstrations == 10
    capsys.readouterr()
    assert main(["infer", str(model), "--format", "json"]) == 0
    s = json.loads(capsys.readouterr().out)
    names = {t["id"]: t["name"] for t in s["subtasks"]}
    assert [(names[r["from"]], names[r["to"]]) for r in s["subtask_relations"]] == [("soy_milk", "rusk")]


def test_text_and_dot(tmp_path, capsys):
    model = tmp_path / "m.json"
    main(["learn", DEMOS, "-o", str(model)])
    capsys.readouterr()
    main(["infer", str(model)])
    text = capsys.readouterr().out
    assert "S2 (soy_milk) before S3 (rusk)" in text
    main(["infer", str(model), "--format", "dot"])
    dot = capsys.readouterr().out
    assert dot.startswith("digraph") and "cluster_S1" in dot and "label=before" in dot


def test_weight_and_thresholds_are_options(tmp_path, capsys):
    model = tmp_path / "m.json"
    main(["learn", *SYNTHETIC, "-o", str(model)])
    main(["learn", f"{DEMOS}/human_1.json", "--weight", "1", "--model", str(model), "-o", str(model)])
    capsys.readouterr()
    main(["infer", str(model), "--format", "json"])  # 1 reversal in 10: human error, the chain stays
    assert len(json.loads(capsys.readouterr().out)["subtask_relations"]) == 2
    main(["infer", str(model), "--format", "json", "--contradiction", "0.05"])  # ... unless 10% is enough
    assert len(json.loads(capsys.readouterr().out)["subtask_relations"]) == 1


def test_bimacs_input(tmp_path):
    take = {"right_hand": [0, 3, 30, 4, 60], "left_hand": [0, 5, 90]}
    (tmp_path / "t.json").write_text(json.dumps(take))
    assert main(["learn", str(tmp_path / "t.json"), "--bimacs", "--fps", "15", "-o", str(tmp_path / "m.json")]) == 0
    assert set(TemporalTaskModel.load(tmp_path / "m.json").actions) == {"lift", "place", "hold"}


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "tasks.cli", *args], capture_output=True, text=True)


@pytest.mark.parametrize("content", ['{"format": "ttm-demonstration/1", "name": "d", "tracks": {"left": [{"action": "lift", "start": 2, "end": 1}]}}', "", "{oops"])
def test_bad_input_exits_2_with_one_line_and_keeps_the_model(tmp_path, content):
    model = tmp_path / "m.json"
    assert run_cli("learn", DEMOS, "-o", str(model)).returncode == 0
    before = model.read_bytes()
    (tmp_path / "bad.json").write_text(content)
    r = run_cli("learn", str(tmp_path / "bad.json"), "--model", str(model), "-o", str(model))
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "bad.json" in r.stderr and "Traceback" not in r.stderr
    assert model.read_bytes() == before


def test_bad_model_file_exits_2(tmp_path):
    (tmp_path / "m.json").write_text('{"format": "ttm-model/9"}')
    r = run_cli("infer", str(tmp_path / "m.json"))
    assert r.returncode == 2 and "m.json" in r.stderr and "Traceback" not in r.stderr
    r = run_cli("infer", str(tmp_path / "missing.json"))
    assert r.returncode == 2 and "missing.json" in r.stderr


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz 'dot' not installed (apt-get install graphviz)")
def test_dot_output_is_valid_graphviz(tmp_path):
    model = tmp_path / "m.json"
    main(["learn", "tasks/muesli/demonstrations", "-o", str(model)])
    main(["infer", str(model), "--format", "dot", "-o", str(tmp_path / "s.dot")])
    svg = subprocess.run(["dot", "-Tsvg", str(tmp_path / "s.dot")], capture_output=True, text=True, check=True).stdout
    assert svg.count("<g id=\"clust") == 4 and "pour cutting_board" in svg


def test_output_into_a_missing_folder_names_the_output(tmp_path):
    r = run_cli("learn", DEMOS, "-o", str(tmp_path / "no" / "m.json"))
    assert r.returncode == 2 and f"-o {tmp_path / 'no' / 'm.json'}: the folder {tmp_path / 'no'} does not exist" in r.stderr
    assert ".tmp" not in r.stderr


def test_explain_says_why_two_actions_are_unordered(tmp_path, capsys):
    model = tmp_path / "m.json"
    main(["learn", "tasks/muesli/demonstrations", "-o", str(model)])
    capsys.readouterr()
    assert main(["infer", str(model), "--explain", "pour milk", "cut banana"]) == 0
    out = capsys.readouterr().out
    assert "minority 27%" in out and "removed as contradictory" in out and "no order between them" in out
    assert main(["infer", str(model), "--explain", "hold bowl", "pour milk"]) == 0
    out = capsys.readouterr().out
    assert "fixed hold bowl contains pour milk" in out and "both in subtask" in out
    r = run_cli("infer", str(model), "--explain", "pour juice", "cut banana")
    assert r.returncode == 2 and "unknown action 'pour juice'" in r.stderr


def test_outputs_get_ordinary_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        assert main(["learn", DEMOS, "-o", str(tmp_path / "m.json")]) == 0
    finally:
        os.umask(old)
    assert (tmp_path / "m.json").stat().st_mode & 0o777 == 0o644
    (tmp_path / "m.json").chmod(0o664)
    assert main(["learn", DEMOS, "-o", str(tmp_path / "m.json")]) == 0  # replacing keeps the mode
    assert (tmp_path / "m.json").stat().st_mode & 0o777 == 0o664


def test_warnings_are_one_line(tmp_path):
    (tmp_path / "t.json").write_text(json.dumps({"right_hand": [0, 3, 30, None, 60, 4, 90]}))
    r = run_cli("learn", "--bimacs", str(tmp_path / "t.json"), "-o", str(tmp_path / "m.json"))
    assert r.returncode == 0
    warning = [line for line in r.stderr.splitlines() if "warning:" in line]
    assert warning == [f"ttm learn: warning: {tmp_path / 't.json'}: right_hand, segment 1: null action id skipped"]


@pytest.mark.parametrize("flags, message", [
    (["--bimacs", "--fps", "0"], "--fps must be a positive number"),
    (["--bimacs", "--fps", "nan"], "--fps must be a positive number"),
    (["--weight", "inf"], "--weight must be a finite number"),
    (["--margin", "-1"], "--margin must be a number of seconds >= 0 and <= 60"),
])
def test_bad_flags_are_named(tmp_path, flags, message):
    r = run_cli("learn", DEMOS, "-o", str(tmp_path / "m.json"), *flags)
    assert r.returncode == 2 and message in r.stderr and not (tmp_path / "m.json").exists()


def test_explain_is_text_only(tmp_path):
    main(["learn", DEMOS, "-o", str(tmp_path / "m.json")])
    r = run_cli("infer", str(tmp_path / "m.json"), "--explain", "lift rusk", "drop rusk", "--format", "json")
    assert r.returncode == 2 and "--explain prints text" in r.stderr


def test_support_threshold_is_inclusive():
    from ttm.demonstration import Demonstration, Segment
    from ttm.inference import infer

    demos = [Demonstration(f"d{k}", {"r": (Segment(0, 1, "lift", "a"),)}) for k in range(9)]
    demos.append(Demonstration("rare", {"r": (Segment(0, 1, "lift", "a"), Segment(2, 3, "wipe", "b"))}))
    model = TemporalTaskModel()
    model.update(demos)
    assert "wipe b" not in {a for a, _ in infer(model, support=0.1).left_out}  # exactly 10%: kept
    assert "wipe b" in {a for a, _ in infer(model, support=0.11).left_out}
