"""``--viewer`` on a real (virtual) display: the passive viewer opens, follows the run and closes cleanly."""

import json
import os
import shutil
import subprocess
import sys

import pytest

from tasks.cleanup import DEMONSTRATIONS


@pytest.mark.skipif(shutil.which("xvfb-run") is None, reason="needs Xvfb (apt-get install xvfb xauth)")
def test_viewer_under_xvfb_runs_and_exits_cleanly():
    synthetic = sorted(str(p) for p in DEMONSTRATIONS.glob("synthetic_*.json"))  # a 2 s run: the deadlock
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY")}
    r = subprocess.run(
        ["xvfb-run", "-a", "-s", "-screen 0 1280x1024x24 +extension GLX +render",
         sys.executable, "-m", "tasks.cli", "mission", "cleanup", "--viewer", "--demos", *synthetic, "--json"],
        capture_output=True, text=True, env=env, timeout=120,
    )
    assert r.returncode == 1, r.stderr[-2000:]  # the mission's own verdict, not a crash (139)
    result = json.loads(r.stdout)
    assert result["message"].startswith("deadlock")
    assert result["wall_time_s"] >= 0.8 * result["sim_time_s"]  # the viewer paces the run at real time
