"""Recording a run headless: frames from the overview camera, written as a GIF, an MP4 or PNG files."""

from __future__ import annotations

import io
import os
import pathlib

from ttm.errors import InputError
from ttm.files import write_atomic

#: Frames per second of the recording, in simulated time.
FPS = 10.0


class Recorder:
    """Collects frames while the mission runs (call it after every tick) and writes them at the end.

    Args:
        target: ``out.gif`` (needs pillow), ``out.mp4`` (needs imageio with its ffmpeg plugin), or a folder
            for ``frame_00000.png``, ... (needs pillow).
        fps: frames per simulated second.
        speed: playback speed (2: twice as fast as the simulation).
        width, height: frame size in pixels (at most 640 x 480).
        camera: the model camera to render from.

    Raises:
        InputError: when the writer for ``target`` is not installed or the folder of a file does not exist.
    """

    def __init__(self, target: str | os.PathLike, fps: float = FPS, speed: float = 1.0, width: int = 512, height: int = 384, camera: str = "overview"):
        self.target = pathlib.Path(target)
        self.kind = self.target.suffix.lower().lstrip(".") if self.target.suffix else "dir"
        if self.kind not in ("gif", "mp4", "dir"):
            raise InputError(f"--record {target}: give a .gif or .mp4 file or a folder")
        try:
            if self.kind == "mp4":
                import imageio.v3  # noqa: F401
            else:
                import PIL.Image  # noqa: F401
        except ImportError:
            need = "imageio and imageio-ffmpeg" if self.kind == "mp4" else "pillow"
            raise InputError(f"--record {target}: writing {self.kind} needs {need} (pip install 'ttm[media]')") from None
        if self.kind != "dir" and not self.target.parent.is_dir():
            raise InputError(f"--record {target}: the folder {self.target.parent} does not exist")
        if self.kind == "dir" and self.target.exists() and not self.target.is_dir():
            raise InputError(f"--record {target}: a file of that name exists; give a folder, a .gif or a .mp4")
        self.fps, self.speed, self.width, self.height, self.camera = fps, speed, width, height, camera
        self.frames: list = []
        self.times: list[float] = []
        self._renderer = None
        self._next = 0.0

    def __call__(self, robot) -> None:
        """Render a frame when the next one is due in simulated time."""
        if robot.time + 1e-9 < self._next:
            return
        if self._renderer is None:
            from robot_sim.render import FrameRenderer

            self._renderer = FrameRenderer(robot.model, self.camera, self.width, self.height)
            self._next = robot.time
        self.frames.append(self._renderer.render(robot.data))
        self.times.append(robot.time)
        self._next += 1.0 / self.fps

    def write(self) -> pathlib.Path:
        """Write the frames collected; returns the file or folder written."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if not self.frames:
            raise InputError(f"--record {self.target}: no frames were rendered")
        if self.kind == "mp4":
            import imageio.v3 as iio

            write_atomic(self.target, iio.imwrite("<bytes>", self.frames, extension=".mp4", fps=self.fps * self.speed))
            return self.target
        from PIL import Image

        images = [Image.fromarray(f) for f in self.frames]
        if self.kind == "gif":
            gif = io.BytesIO()
            images[0].save(gif, format="GIF", save_all=True, append_images=images[1:], duration=round(1000 / (self.fps * self.speed)), loop=0, optimize=True)
            write_atomic(self.target, gif.getvalue())
            return self.target
        self.target.mkdir(parents=True, exist_ok=True)
        for old in self.target.glob("frame_*.png"):  # frames of an earlier, longer run would mix in
            old.unlink()
        for i, image in enumerate(images):
            image.save(self.target / f"frame_{i:05d}.png")
        return self.target


def frame_strip(frames, times: list[float], at: list[tuple[float, str]], path: str | os.PathLike) -> pathlib.Path:
    """A row of the frames nearest to the times in ``at``, each captioned, written as one PNG.

    Args:
        frames: RGB frames (``height x width x 3``) as collected by :class:`Recorder`.
        times: the simulated time of each frame.
        at: (time, caption) per panel.
        path: the PNG to write.
    """
    from PIL import Image, ImageDraw

    h, w = frames[0].shape[:2]
    strip = Image.new("RGB", (w * len(at), h + 22), "white")
    draw = ImageDraw.Draw(strip)
    for i, (t, caption) in enumerate(at):
        k = min(range(len(times)), key=lambda j: abs(times[j] - t))
        strip.paste(Image.fromarray(frames[k]), (i * w, 22))
        draw.text((i * w + 6, 5), f"{times[k]:.1f} s  {caption}", fill="black")
    strip.save(path)
    return pathlib.Path(path)
