"""The clean-up scenario of the paper (Section V-C): scene, demonstrations, skills and the mission.

``random_scene(seed, objects=None)`` generates a scene of the user's kind with demonstrations for it
(:mod:`tasks.cleanup.generator`); it is imported on first use, so that importing this package does not
load MuJoCo before the command line has chosen its rendering backend.
"""

from __future__ import annotations

import pathlib
import typing

HERE = pathlib.Path(__file__).parent
SCENE = HERE / "scene.json"
DEMONSTRATIONS = HERE / "demonstrations"

if typing.TYPE_CHECKING:
    from tasks.cleanup.generator import RandomScene


def random_scene(seed: int, objects: int | None = None) -> "RandomScene":
    """The random clean-up scene of ``seed`` (see :func:`tasks.cleanup.generator.random_scene`)."""
    from tasks.cleanup.generator import random_scene as generate

    return generate(seed, objects)


def __getattr__(name: str):
    if name == "RandomScene":
        from tasks.cleanup.generator import RandomScene

        return RandomScene
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
