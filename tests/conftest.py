"""Shared test set-up: headless rendering, and a clean py_trees blackboard around every test."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import py_trees  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture(autouse=True)
def _clean_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()
