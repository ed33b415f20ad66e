"""``ttm mission cleanup``: JSON report, exit codes, tick log, recording, and clear errors for bad input."""

import json

import pytest

from bt_nodes.ticklog import read_tick_log
from tasks.cleanup import DEMONSTRATIONS, SCENE
from tasks.cleanup.record import FPS
from tasks.cli import main

SYNTHETIC = sorted(str(p) for p in DEMONSTRATIONS.glob("synthetic_*.json"))


def test_json_report_of_the_default_mission(capsys):
    assert main(["mission", "cleanup", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"success", "attempts", "completed", "objects_in_box", "constraint_violations", "sim_time_s", "wall_time_s"}
    assert out["success"] is True and out["completed"] == ["soy_milk", "cereal_bars", "rusk"]
    assert set(out["attempts"][0]) == {"subtask", "object", "hand", "status", "reason", "sim_time"}
    assert out["attempts"][0]["reason"] == "not visible" and out["attempts"][0]["hand"] in ("right", "left")
    assert out["constraint_violations"] == [] and out["sim_time_s"] > 5


def test_failed_mission_exits_1_with_tree_log_and_frames(tmp_path, capsys):
    log, frames = tmp_path / "run.jsonl", tmp_path / "frames"
    assert main(["mission", "cleanup", "--demos", *SYNTHETIC, "--tree-log", str(log), "--record", str(frames)]) == 1
    out = capsys.readouterr().out
    assert "clean up" in out and "mission FAILED: deadlock" in out
    records = read_tick_log(log)
    assert records and records[-1]["behaviours"][records[-1]["root"]]["status"] == "FAILURE"
    pngs = sorted(frames.glob("frame_*.png"))
    assert len(pngs) >= 20  # 10 frames per simulated second: three looks of 0.5 s, then 0.5 s of settling


def test_recorder_writes_an_animated_gif_of_the_moving_arm(tmp_path):
    from PIL import Image

    from robot_sim.robot import Robot
    from robot_sim.scene import load_scene
    from robot_sim.skills import Lift
    from tasks.cleanup.arena import cleanup_world
    from tasks.cleanup.record import Recorder

    robot = Robot(cleanup_world(load_scene(SCENE)))
    recorder = Recorder(tmp_path / "run.gif", fps=10, width=160, height=120)
    lift = Lift(robot, "soy_milk")
    start = robot.time
    while robot.time < start + 0.6:  # the arm on its way to the milk
        lift.step()
        robot.tick()
        recorder(robot)
    assert recorder.write() == tmp_path / "run.gif"
    with Image.open(tmp_path / "run.gif") as image:
        assert image.size == (160, 120) and image.n_frames >= 4


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--scene", "{tmp}/missing.json"], "missing.json: cannot read scene"),
        (["--scene", "{tmp}/bad.json"], "bad.json: object 'soy_milk': unknown 'on' target 'toast'"),
        (["--scene", "{tmp}/torso.json"], "torso.json: object 'torso': the name is taken by the robot"),
        (["--demos", "{tmp}/missing_demos"], "missing_demos"),
        (["--record", "{tmp}/out.avi"], "give a .gif or .mp4 file or a folder"),
        (["--record", "{tmp}/no/such/dir/out.gif"], "does not exist"),
        (["--record", "{tmp}/bad"], "a file of that name exists"),
    ],
)
def test_bad_input_exits_2_with_one_line_naming_it(tmp_path, capsys, argv, message):
    scene = json.loads(SCENE.read_text())
    scene["objects"][1]["on"] = "toast"
    (tmp_path / "bad.json").write_text(json.dumps(scene))
    (tmp_path / "bad").write_text("not a folder")
    scene["objects"][1]["on"], scene["objects"][2]["name"] = "rusk", "torso"
    (tmp_path / "torso.json").write_text(json.dumps(scene))
    assert main(["mission", "cleanup", *[a.format(tmp=tmp_path) for a in argv]]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("ttm mission: error:") and message in err and "Traceback" not in err
    assert len(err.splitlines()) == 1


def test_viewer_without_a_display_says_so(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["mission", "cleanup", "--viewer"]) == 2
    assert "--viewer needs a display" in capsys.readouterr().err


def test_record_mp4(tmp_path, capsys):
    import imageio.v3 as iio

    out = tmp_path / "out.mp4"
    synthetic = sorted(str(p) for p in DEMONSTRATIONS.glob("synthetic_*.json"))
    assert main(["mission", "cleanup", "--demos", *synthetic, "--record", str(out), "--json"]) == 1  # the deadlock
    sim_time = json.loads(capsys.readouterr().out)["sim_time_s"]
    frames = iio.imread(out)
    assert frames.shape[1:] == (384, 512, 3)
    assert abs(len(frames) - sim_time * FPS) <= 2  # one frame per 1/FPS simulated seconds
    assert frames[0].std() > 10  # a rendered scene, not a blank image


def test_demonstrations_of_another_scene_are_refused_naming_the_absent_objects(capsys):
    five = str(SCENE.parent / "examples" / "five_objects" / "scene.json")
    assert main(["mission", "cleanup", "--scene", five, "--json"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and five in err
    assert "the demonstrations handle objects the scene does not have: cereal_bars, rusk, soy_milk" in err
    # --skip-missing leaves out every subtask here, which leaves nothing to do
    assert main(["mission", "cleanup", "--scene", five, "--json", "--skip-missing"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "the demonstrations give nothing to do in this scene" in err


def test_actions_the_robot_cannot_do_name_the_demonstrations(tmp_path, capsys):
    no_object = {"format": "ttm-demonstration/1", "name": "n", "tracks": {"right": [
        {"action": "lift", "start": 0, "end": 2}, {"action": "drop", "start": 2, "end": 3}]}}
    (tmp_path / "plain.json").write_text(json.dumps(no_object))
    assert main(["mission", "cleanup", "--demos", str(tmp_path / "plain.json")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"ttm mission: error: {tmp_path / 'plain.json'}: 'lift': the robot's lift needs an object")
    wipe = {"format": "ttm-demonstration/1", "name": "w", "tracks": {"right": [{"action": "wipe", "object": "table", "start": 0, "end": 2}]}}
    (tmp_path / "wipe.json").write_text(json.dumps(wipe))
    assert main(["mission", "cleanup", "--demos", str(tmp_path / "wipe.json")]) == 2
    assert "no skill for 'wipe table'" in capsys.readouterr().err


def test_record_folder_holds_only_this_runs_frames(tmp_path, capsys):
    out = tmp_path / "frames"
    out.mkdir()
    (out / "frame_00999.png").write_bytes(b"an earlier run")
    synthetic = sorted(str(p) for p in DEMONSTRATIONS.glob("synthetic_*.json"))
    assert main(["mission", "cleanup", "--demos", *synthetic, "--record", str(out), "--json"]) == 1
    sim_time = json.loads(capsys.readouterr().out)["sim_time_s"]
    frames = sorted(p.name for p in out.iterdir())
    assert "frame_00999.png" not in frames and abs(len(frames) - sim_time * FPS) <= 2
    assert not list(tmp_path.glob(".*.tmp*"))
