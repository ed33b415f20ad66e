"""Offscreen frames of the world (headless: ``MUJOCO_GL=egl`` renders on the CPU through Mesa).

``MUJOCO_GL`` is read when mujoco is first imported, so the default below only helps when this module is
imported before anything else imports mujoco; commands that render set it themselves first.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402


class FrameRenderer:
    """RGB frames from one of the model's cameras.

    Args:
        model: the compiled world (its offscreen buffer bounds the frame size, 640 x 480).
        camera: ``overview`` (the whole table) or ``head`` (what the robot sees).
        width, height: frame size in pixels.
    """

    def __init__(self, model: mujoco.MjModel, camera: str = "overview", width: int = 480, height: int = 360):
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            raise KeyError(f"no camera {camera!r} in the model")
        self.camera = camera
        self._renderer = mujoco.Renderer(model, height, width)

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """The current frame, ``height x width x 3`` uint8."""
        self._renderer.update_scene(data, camera=self.camera)
        return self._renderer.render().copy()

    def close(self) -> None:
        self._renderer.close()
