"""The README speaks to users: every Python block runs as pasted, it points at no file outside the
repository, and .gitignore covers what its examples write."""

import os
import pathlib
import re
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
BLOCKS = re.findall(r"^```python\n(.*?)^```", README, re.S | re.M)


def test_the_readme_has_python_blocks():
    assert len(BLOCKS) >= 2


@pytest.mark.parametrize("block", BLOCKS, ids=[f"block{i + 1}" for i in range(len(BLOCKS))])
def test_every_python_block_runs_as_pasted(block, tmp_path):
    """Each block alone, in a fresh interpreter, from a folder that looks like the repository's root."""
    for name in ("tasks", "ttm", "bt_nodes", "robot_sim"):
        (tmp_path / name).symlink_to(ROOT / name)
    env = {**os.environ, "PYTHONPATH": str(tmp_path), "MUJOCO_GL": "egl"}
    r = subprocess.run([sys.executable, "-c", block], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]


def test_the_readme_points_at_nothing_outside_the_repository():
    assert "../" not in README
    for target in re.findall(r"\]\(([^)#]+)\)", README):  # every link and picture is a file of the repository
        if not target.startswith(("http://", "https://")):
            assert (ROOT / target).exists(), target


def test_gitignore_covers_what_the_examples_write():
    """The files that the README's example commands (not the synopsis' placeholders) and Python blocks write
    in the repository's root."""
    ignored = set((ROOT / ".gitignore").read_text().split())
    commands = [line.removeprefix("$ ") for block in re.findall(r"^```(?:bash|text)\n(.*?)^```", README, re.S | re.M)
                for line in block.splitlines() if line.startswith(("ttm ", "$ ttm ")) and not re.search(r"\b[A-Z_]{3,}\b", line)]
    commands += re.findall(r"`(ttm [^`]+)`", README) + BLOCKS
    outputs = r"(?:-o|--json|--plot|--report|--tree-log|--record|save\()\s*\"?([\w.]+\.(?:json|jsonl|html|png|svg|gif|mp4))\b"
    written = {w for c in commands for w in re.findall(outputs, c)}
    assert {"run.jsonl", "run.html", "muesli.json"} <= written
    assert sorted(w for w in written if f"/{w}" not in ignored) == []
