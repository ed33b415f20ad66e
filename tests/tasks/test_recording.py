"""Recordings that tell the story: the head camera inset, captions from the selector, --camera, the strip,
``--record DIR`` swapped in whole (also when killed or when the disk fills), and OpenGL start-up errors."""

import os
import pathlib
import random
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from robot_sim.robot import Robot
from robot_sim.scene import load_scene
from robot_sim.skills import Lift
from tasks.cleanup import DEMONSTRATIONS, SCENE
from tasks.cleanup.arena import cleanup_world
from tasks.cleanup.mission import run_mission
from tasks.cleanup.record import Recorder, font, frame_strip, strip_moments
from tasks.cli import main
from tasks.report.timeline import Timeline
from ttm.demonstration import load_demonstrations

SYNTHETIC = sorted(str(p) for p in DEMONSTRATIONS.glob("synthetic_*.json"))
ROOT = pathlib.Path(__file__).resolve().parents[2]


def _film(tmp_path, **cameras):
    """The same 0.3 s of the arm reaching for the milk, filmed by one recorder per camera setting."""
    robot = Robot(cleanup_world(load_scene(SCENE)))
    recorders = {name: Recorder(tmp_path / f"{name}.gif", fps=10, width=200, height=150, camera=c) for name, c in cameras.items()}
    lift = Lift(robot, "soy_milk")
    start = robot.time
    while robot.time < start + 0.3:
        lift.step()
        robot.tick()
        for r in recorders.values():
            r(robot)
    return recorders


def test_the_head_camera_is_inset_top_right_and_nowhere_else(tmp_path):
    films = _film(tmp_path, both="both", overview="overview", head="head")
    both, overview, head = (np.asarray(films[k].frames[-1], dtype=int) for k in ("both", "overview", "head"))
    h, w = overview.shape[:2]
    inset = (slice(6, 6 + round(h * 0.375)), slice(w - round(w * 0.375) - 6, w - 6))
    assert np.abs(both[inset] - overview[inset]).mean() > 20  # the inset covers the overview there
    left = (slice(10, h // 2), slice(0, w // 3))  # away from the inset and the caption band
    assert np.array_equal(both[left], overview[left])
    assert np.abs(head[left] - overview[left]).mean() > 20  # --camera head films another view


def test_captions_come_from_the_selector_and_follow_the_run(tmp_path):
    timeline = Timeline()
    recorder = Recorder(tmp_path / "run.gif", fps=2, width=160, height=120, timeline=timeline)
    result = run_mission(load_scene(SCENE), load_demonstrations(DEMONSTRATIONS), on_tick=recorder, on_record=timeline.add)
    assert result.success and recorder.count == len(recorder.captions) == len(recorder.frames)
    lines = [line for caption in recorder.captions for line in caption]
    assert any(line.endswith("cereal_bars deferred: not visible") for line in lines)
    assert any("soy_milk (right arm)" in line for line in lines)
    assert recorder.captions[-1][1].endswith("all 3 subtasks done: soy_milk, cereal_bars, rusk")
    times = [float(c[0].split()[0]) for c in recorder.captions]
    assert times == sorted(times) and times[-1] == pytest.approx(result.sim_time_s, abs=0.6)
    strip = frame_strip(recorder, strip_moments(timeline), tmp_path / "strip.png")
    from PIL import Image

    with Image.open(strip) as image:
        assert image.width == 160 * 4  # deferred, soy milk done, cereal bars done, rusk done with the end
    assert [c.split("  ", 1)[1] for _, c in strip_moments(timeline)][:2] == ["cereal_bars deferred: not visible", "soy_milk done (right arm)"]


def test_the_caption_font_keeps_spaces():
    face = font(14)
    from PIL import Image, ImageDraw

    draw = ImageDraw.Draw(Image.new("RGB", (10, 10)))
    assert draw.textlength("lift soy_milk", font=face) > draw.textlength("liftsoy_milk", font=face) + 2


def test_unknown_camera_is_one_line(capsys):
    with pytest.raises(SystemExit) as e:
        main(["mission", "cleanup", "--record", "x.gif", "--camera", "side"])
    assert e.value.code == 2


def _cli(*argv, env=None, **kw):
    env = {**os.environ, "PYTHONPATH": str(ROOT), **(env or {})}
    return subprocess.Popen([sys.executable, "-m", "tasks.cli", "mission", "cleanup", *argv], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def _old_frames(folder: pathlib.Path, n: int = 200) -> None:
    folder.mkdir()
    for i in range(n):
        (folder / f"frame_{i:05d}.png").write_bytes(b"old")


def test_record_dir_killed_at_any_moment_holds_the_old_frames_or_the_new_ones(tmp_path):
    """kill -9 at random moments of a run: the folder is the old run's, whole, or the new run's, whole."""
    out = tmp_path / "frames"
    _old_frames(out)
    reference = tmp_path / "reference"
    wall = time.perf_counter()
    p = _cli("--demos", *SYNTHETIC, "--camera", "overview", "--record", str(reference), "--json")
    p.communicate(timeout=300)
    wall = time.perf_counter() - wall
    new = len(list(reference.glob("frame_*.png")))
    assert new >= 20
    rng = random.Random(11)
    outcomes = set()
    # once while frames are being written, seen on disk (a delay alone misses it when the machine's load
    # changed since the reference run), then at random moments from start-up to past the swap
    for delay in [None] + sorted(rng.uniform(0.3, 1.1) * wall for _ in range(4)):
        p = _cli("--demos", *SYNTHETIC, "--camera", "overview", "--record", str(out), "--json")
        if delay is None:
            deadline = time.monotonic() + 300
            while not any(d.glob("frame_*.png") for d in tmp_path.glob(f".{out.name}.*.tmp")) and time.monotonic() < deadline:
                time.sleep(0.01)
        else:
            time.sleep(delay)
        p.send_signal(signal.SIGKILL)
        p.communicate(timeout=60)
        names = sorted(f.name for f in out.iterdir())
        contents = {f.read_bytes() == b"old" for f in out.iterdir()}
        if contents == {True}:
            assert len(names) == 200
            outcomes.add("old")
        else:
            assert contents == {False} and names == [f"frame_{i:05d}.png" for i in range(new)]
            outcomes.add("new")
            shutil.rmtree(out)
            _old_frames(out)
    assert "old" in outcomes  # killed while filming at least once, and the old frames survived


@pytest.fixture
def small_disk(tmp_path):
    """A 400 kB tmpfs mounted in the test's own folder (skipped where mounting is impossible)."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=400k", "tmpfs", str(mnt)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip() or r.returncode}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


@pytest.mark.parametrize("target", ["frames", "run.gif"])
def test_record_on_a_full_disk_is_one_line_and_leaves_the_old_output(small_disk, target):
    out = small_disk / target
    if target == "frames":
        _old_frames(out, 3)
    else:
        out.write_bytes(b"old gif")
    p = _cli("--demos", *SYNTHETIC, "--record", str(out), "--json")
    _, err = p.communicate(timeout=300)
    assert p.returncode == 2, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert err.startswith(f"ttm mission: error: --record {out}") and "No space left on device" in err
    if target == "frames":
        assert sorted(f.read_bytes() for f in out.iterdir()) == [b"old"] * 3
    else:
        assert out.read_bytes() == b"old gif"
    assert sorted(f.name for f in small_disk.iterdir()) == [target]  # no temporary left behind


@pytest.mark.parametrize("backend", ["osmesa", "glx", "no_such_backend"])
def test_an_opengl_backend_that_cannot_start_is_one_line_with_the_fix(tmp_path, backend):
    if backend == "osmesa" and any(pathlib.Path(d, "libOSMesa.so.8").exists() for d in ("/usr/lib/x86_64-linux-gnu", "/usr/lib")):
        pytest.skip("OSMesa is installed here, so it starts")
    env = {"MUJOCO_GL": backend, "PYOPENGL_PLATFORM": "", "DISPLAY": ""}
    p = _cli("--record", str(tmp_path / "run.gif"), env=env)
    out, err = p.communicate(timeout=300)
    assert p.returncode == 2, err[-2000:]
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert f"MUJOCO_GL={backend}" in err and "MUJOCO_GL=egl" in err and "xvfb-run" in err
    assert "mission" not in out  # refused before the run
    assert not (tmp_path / "run.gif").exists()


def test_a_display_that_cannot_open_is_one_line_with_the_fix():
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    env.update(DISPLAY=":4321", PYTHONPATH=str(ROOT))  # nothing listens there
    r = subprocess.run([sys.executable, "-m", "tasks.cli", "mission", "cleanup", "--viewer"], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 2, r.stderr[-2000:]
    err = r.stderr.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert err.startswith("ttm mission: error: --viewer") and "xvfb-run" in err
