"""The bt_nodes tests import their fake robot, ``bt_fakes``, from this folder (pytest runs with importlib)."""

import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).parent))
