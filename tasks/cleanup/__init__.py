"""The clean-up scenario of the paper (Section V-C): scene, demonstrations, skills and the mission."""

import pathlib

HERE = pathlib.Path(__file__).parent
SCENE = HERE / "scene.json"
DEMONSTRATIONS = HERE / "demonstrations"
