"""``ttm eval``: JSON as issue 3 §4 specifies, a PNG, a progress bar on stderr, one-line errors with exit 2."""

import json
import pathlib

import pytest

from tasks.cli import main

PNG = b"\x89PNG\r\n\x1a\n"
ROOT = pathlib.Path(__file__).parents[2]


def test_eval_writes_json_and_plot(tmp_path, capsys):
    out, png = tmp_path / "eval.json", tmp_path / "fig.png"
    rc = main(["eval", "motor_disassembly", "--scenarios", "3", "--seed", "1", "--json", str(out), "--plot", str(png)])
    assert rc == 0
    doc = json.loads(out.read_text())
    assert doc["dataset"] == "motor_disassembly" and doc["scenarios"] == 3
    assert set(doc["methods"]) == {"ttm", "version_space", "naive"}
    ttm = doc["methods"]["ttm"]
    assert ttm["n_demos"] == list(range(1, 217))
    assert all(len(ttm[k]) == 216 for k in ("precision_mean", "precision_std", "recall_mean", "recall_std", "correct_fraction"))
    assert png.read_bytes().startswith(PNG)
    captured = capsys.readouterr()
    assert "\r" not in captured.err  # no progress bar in a captured (non-terminal) stderr: see test_cli_help
    assert "motor_disassembly: 216 demonstrations" in captured.out


def test_eval_of_a_folder_with_noise_and_two_datasets(tmp_path, capsys):
    out = tmp_path / "both.json"
    rc = main(["eval", str(ROOT / "tasks" / "muesli"), "motor_disassembly", "--scenarios", "2", "--noise", "jitter=0.02,errors=0.05",
               "--json", str(out), "--quiet", "--workers", "1"])
    assert rc == 0
    docs = json.loads(out.read_text())
    assert [d["dataset"] for d in docs] == ["muesli", "motor_disassembly"]
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("argv, message", [
    (["eval", "no_such_dataset"], "no such dataset"),
    (["eval", "muesli", "--noise", "wobble=1"], "noise: bad item"),
    (["eval", "muesli", "--scenarios", "0"], "--scenarios must be >= 1"),
    (["eval", "muesli", "--json", "/no/such/folder/x.json"], "folder does not exist"),
    (["eval", "muesli", "--dominance", "2"], "dominance"),
    (["eval", str(ROOT / "tasks" / "cleanup")], "ground_truth.json"),
    (["eval", "muesli", "--seed", "-1"], "--seed must be >= 0"),
    (["eval", "muesli", "--json", str(ROOT / "tasks")], "is a folder"),
    (["eval", "muesli", "--noise", "errors=0.1,errors=0.2"], "errors is given twice"),
])
def test_bad_input_exits_2_with_one_line(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_noise_a_later_dataset_cannot_take_fails_before_any_evaluation(tmp_path, capsys):
    muesli = ROOT / "tasks" / "muesli"
    (tmp_path / "ground_truth.json").write_text((muesli / "ground_truth.json").read_text())
    (tmp_path / "demonstrations").mkdir()
    for f in sorted((muesli / "demonstrations").glob("*.json"))[:10]:
        (tmp_path / "demonstrations" / f.name).write_text(f.read_text())
    assert main(["eval", "muesli", str(tmp_path), "--noise", "errors=0.1", "--quiet"]) == 2
    captured = capsys.readouterr()
    assert "spec.json" in captured.err and captured.err.count("\n") == 1
    assert captured.out == ""  # muesli was not evaluated first


def test_plot_must_be_png(tmp_path, capsys):
    assert main(["eval", "muesli", "--scenarios", "1", "--plot", str(tmp_path / "fig.jpg")]) == 2
    assert "name a .png file" in capsys.readouterr().err
    assert not (tmp_path / "fig.jpg").exists()
