"""``--viewer`` on a real (virtual) display: the passive viewer opens on the overview camera with a text
overlay, follows the run at real time, stays open after the end (or closes at once with --viewer-exit)."""

import json
import os
import pathlib
import shutil
import struct
import subprocess
import sys
import time

import numpy as np
import pytest

from tasks.cleanup import DEMONSTRATIONS

SYNTHETIC = sorted(str(p) for p in DEMONSTRATIONS.glob("synthetic_*.json"))  # a 2 s run: the deadlock
ROOT = pathlib.Path(__file__).resolve().parents[2]
needs_xvfb = pytest.mark.skipif(shutil.which("xvfb-run") is None or shutil.which("Xvfb") is None,
                                reason="needs Xvfb (apt-get install xvfb xauth)")


def _env(**extra):
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY")}
    return {**env, "PYTHONPATH": str(ROOT), **extra}


@needs_xvfb
def test_viewer_exit_closes_at_the_end_cleanly():
    r = subprocess.run(
        ["xvfb-run", "-a", "-s", "-screen 0 1280x1024x24 +extension GLX +render",
         sys.executable, "-m", "tasks.cli", "mission", "cleanup", "--viewer", "--viewer-exit", "--demos", *SYNTHETIC, "--json"],
        capture_output=True, text=True, env=_env(), timeout=120, cwd=ROOT,
    )
    assert r.returncode == 1, r.stderr[-2000:]  # the mission's own verdict, not a crash (139)
    result = json.loads(r.stdout)
    assert result["message"].startswith("deadlock")
    assert result["wall_time_s"] >= 0.8 * result["sim_time_s"]  # the viewer paces the run at real time


def _screen(path: pathlib.Path) -> np.ndarray:
    """The RGB pixels of Xvfb's ``-fbdir`` screen file (XWD: a big-endian header, a colour map, then BGRX rows)."""
    data = path.read_bytes()
    header = struct.unpack(">25I", data[:100])
    header_size, width, height, bits, line, ncolors = header[0], header[4], header[5], header[11], header[12], header[19]
    assert bits == 32
    rows = np.frombuffer(data, np.uint8, line * height, header_size + 12 * ncolors).reshape(height, line)
    return rows[:, : width * 4].reshape(height, width, 4)[..., 2::-1]


@needs_xvfb
def test_the_viewer_shows_the_table_and_stays_open_after_the_end(tmp_path):
    display = f":{90 + os.getpid() % 800}"
    xvfb = subprocess.Popen(["Xvfb", display, "-screen", "0", "1280x1024x24", "+extension", "GLX", "+render",
                             "-fbdir", str(tmp_path), "-nolisten", "tcp"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 20
        while not (tmp_path / "Xvfb_screen0").exists() and time.time() < deadline:
            time.sleep(0.1)
        mission = subprocess.Popen([sys.executable, "-m", "tasks.cli", "mission", "cleanup", "--viewer", "--demos", *SYNTHETIC, "--json"],
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env(DISPLAY=display), cwd=ROOT)
        try:
            line = mission.stderr.readline()  # blocks until the mission has ended
            assert "the viewer stays open" in line, line + mission.stderr.read()[-2000:]
            time.sleep(1.0)
            assert mission.poll() is None  # still open: the window waits to be closed
            screen = _screen(tmp_path / "Xvfb_screen0").astype(int)
        finally:
            mission.terminate()
            mission.communicate(timeout=30)
    finally:
        xvfb.terminate()
        xvfb.wait(timeout=30)
    lit = np.argwhere(screen.sum(axis=2) > 30)
    (top, left), (bottom, right) = lit.min(axis=0), lit.max(axis=0)
    assert right - left > 400 and bottom - top > 300, "no window on the screen"
    cy, cx = (top + bottom) // 2, (left + right) // 2
    centre = screen[cy - 40:cy + 40, cx - 60:cx + 60].reshape(-1, 3)
    r, g, b = centre.T
    table = (r > g + 15) & (g > b + 10) & (r > 90)  # the table top's warm brown, not the floor's grey or the sky's black
    # the table with the objects on it (MuJoCo's default free camera showed the pedestal and a table leg here)
    assert table.mean() > 0.2, f"the window's centre is not the table (mean colour {centre.mean(axis=0)})"
    assert (centre.min(axis=1) > 170).mean() > 0.02  # and the white soy milk on it
    text = screen[top:top + 30, left:left + 400]
    assert (text.min(axis=2) > 200).sum() > 50  # white overlay text along the top
