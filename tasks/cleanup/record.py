"""Recording a run headless: the overview camera with the robot's head camera inset and a caption,
written as a GIF, an MP4 or a folder of PNG files; and the strip of panels at the selector's events.

The caption says the simulated time, what runs on which arm and the selector's latest event
(``0.5 s: cereal_bars deferred: not visible``), read from a :class:`tasks.report.timeline.Timeline`
fed by the mission's tick records. Text is drawn with Pillow's bundled font (no system font needed).
"""

from __future__ import annotations

import ctypes
import functools
import importlib.util
import ctypes.util
import io
import os
import pathlib
import shutil
import tempfile
import typing
import warnings

import numpy as np

from ttm.errors import InputError
from ttm.files import write_atomic

#: Frames per second of the recording, in simulated time.
FPS = 10.0
#: What ``--camera`` may film: the overview alone, the head camera alone, or the overview with the head inset.
CAMERAS = ("both", "overview", "head")
#: The head camera's inset, as a fraction of the frame's width and height.
INSET = 0.375

GL_FIX = ("run headless with MUJOCO_GL=egl (Debian: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri libopengl0), "
          "or under a virtual display: xvfb-run -a ttm ...")


@functools.cache
def font(size: int):
    """A scalable font at ``size`` pixels that keeps spaces, needing no system font: matplotlib's bundled
    DejaVu Sans where matplotlib is installed (wider spaces, easier to read small), else Pillow's own."""
    from PIL import ImageFont

    spec = importlib.util.find_spec("matplotlib")  # found without importing matplotlib, which is slow
    if spec is not None and spec.origin:
        dejavu = pathlib.Path(spec.origin).parent / "mpl-data" / "fonts" / "ttf" / "DejaVuSans.ttf"
        if dejavu.is_file():
            return ImageFont.truetype(str(dejavu), size)
    return ImageFont.load_default(size=size)


def open_renderers(model, cameras: typing.Sequence[tuple[str, int, int]], flag: str) -> dict:
    """One offscreen renderer per (camera, width, height).

    Raises:
        InputError: in one line with the fix when the OpenGL backend (``MUJOCO_GL``) cannot start.
    """
    backend = os.environ.get("MUJOCO_GL", "egl")
    with warnings.catch_warnings(record=True) as said:  # GLFW's complaints, folded into the one line below
        warnings.simplefilter("always")
        try:
            from robot_sim.camera_frames import FrameRenderer

            return {name: FrameRenderer(model, name, w, h) for name, w, h in cameras}
        except KeyError:
            raise
        except Exception as e:  # noqa: BLE001 -- OpenGL start-up fails with many types (RuntimeError, FatalError, NullFunctionError, ImportError)
            raise InputError(f"{flag}: cannot start OpenGL with MUJOCO_GL={backend} ({start_error(e, said)}); {GL_FIX}") from None
        finally:
            for w in said:
                if not str(w.message).startswith(("(655", "b'")):  # keep warnings that are not GLFW's
                    warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def start_error(error: BaseException, said: typing.Sequence[warnings.WarningMessage] = ()) -> str:
    """What went wrong when a window or an OpenGL context could not start, in a few words."""
    first = next((str(w.message) for w in said), "") or str(error) or type(error).__name__
    return first.splitlines()[0].replace("b'", "").strip("' ")[:160]


class FrameSampler:
    """Renders the robot's cameras every ``1/fps`` simulated seconds (call it after every tick).

    Args:
        cameras: (camera, width, height) to render.
        fps: frames per simulated second.
        flag: the command-line flag to name in errors.

    Attributes:
        times: the simulated time of each frame, from :meth:`open` (the start of the mission).
    """

    def __init__(self, cameras: typing.Sequence[tuple[str, int, int]], fps: float = FPS, flag: str = "--record"):
        self.cameras, self.fps, self.flag = tuple(cameras), fps, flag
        self.times: list[float] = []
        self._renderers: dict | None = None
        self._start = 0.0
        self._next = 0.0

    def open(self, robot) -> None:
        """Start the renderers now (so a broken OpenGL is reported before the run) and the clock at ``robot.time``."""
        if self._renderers is None:
            self._renderers = open_renderers(robot.model, self.cameras, self.flag)
            self._start = self._next = robot.time

    def __call__(self, robot) -> None:
        """Render a frame when the next one is due in simulated time."""
        if self._renderers is None:
            self.open(robot)
        if robot.time + 1e-9 < self._next:
            return
        assert self._renderers is not None
        views = {name: r.render(robot.data) for name, r in self._renderers.items()}
        self.times.append(robot.time - self._start)
        self._next += 1.0 / self.fps
        self.take(views)

    def take(self, views: dict[str, np.ndarray]) -> None:
        """Keep the frame of each camera (overridden)."""
        raise NotImplementedError

    def close(self) -> None:
        """Release the renderers."""
        for r in (self._renderers or {}).values():
            r.close()
        self._renderers = None


def compose(views: dict[str, np.ndarray], caption: typing.Sequence[str] = ()) -> np.ndarray:
    """One frame: the overview (or the head view alone) with the head view inset top right, and the caption."""
    from PIL import Image, ImageDraw

    main = views.get("overview", views.get("head"))
    image = Image.fromarray(main)
    w, h = image.size
    if "overview" in views and "head" in views:
        inset = Image.fromarray(views["head"])
        x = w - inset.width - 6
        image.paste((255, 255, 255), (x - 2, 4, x + inset.width + 2, 6 + inset.height + 2))
        image.paste(inset, (x, 6))
        ImageDraw.Draw(image).text((x + 4, 8), "head camera", fill="white", font=font(max(9, h // 32)))
    if caption:
        size = max(10, h // 26)
        band = Image.new("RGBA", (w, (size + 4) * len(caption) + 6), (0, 0, 0, 160))
        draw = ImageDraw.Draw(band)
        for i, line in enumerate(caption):
            draw.text((6, 3 + i * (size + 4)), line, fill="white", font=font(size))
        image = image.convert("RGBA")
        image.alpha_composite(band, (0, h - band.height))
        image = image.convert("RGB")
    return np.asarray(image)


def _exchange(a: pathlib.Path, b: pathlib.Path) -> bool:
    """Swap two paths in one step (Linux renameat2 RENAME_EXCHANGE); False where the system cannot."""
    libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
    renameat2 = getattr(libc, "renameat2", None)
    if renameat2 is None:
        return False
    at_fdcwd, rename_exchange = -100, 2
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (22, 38, 95):  # EINVAL, ENOSYS, EOPNOTSUPP: the file system or kernel cannot
        return False
    raise OSError(err, os.strerror(err), str(b))


class Recorder(FrameSampler):
    """Films the mission and writes the film at the end.

    Args:
        target: ``out.gif`` (needs pillow), ``out.mp4`` (needs imageio with its ffmpeg plugin), or a folder
            for ``frame_00000.png``, ... (needs pillow). A folder is filled as a fresh hidden sibling and
            swapped in when the run ends, so it always holds one whole run: the old or the new.
        fps: frames per simulated second.
        speed: playback speed (2: twice as fast as the simulation).
        width, height: frame size in pixels (at most 640 x 480).
        camera: ``both`` (the overview with the head camera inset), ``overview`` or ``head``.
        timeline: where captions come from (a :class:`tasks.report.timeline.Timeline` fed as the tree
            runs); None films without captions.

    Attributes:
        frames: the composed frames (GIF and MP4; a folder's are on disk).
        captions: each frame's caption lines, as drawn.
        count: frames recorded.

    Raises:
        InputError: when the writer for ``target`` is not installed, the folder of a file does not exist,
            or ``camera`` is unknown.
    """

    def __init__(self, target: str | os.PathLike, fps: float = FPS, speed: float = 1.0, width: int = 512,
                 height: int = 384, camera: str = "both", timeline=None):
        self.target = pathlib.Path(target)
        self.kind = self.target.suffix.lower().lstrip(".") if self.target.suffix else "dir"
        if self.kind not in ("gif", "mp4", "dir"):
            raise InputError(f"--record {target}: give a .gif or .mp4 file or a folder")
        if camera not in CAMERAS:
            raise InputError(f"--camera {camera}: choose one of {', '.join(CAMERAS)}")
        try:
            if self.kind == "mp4":
                import imageio.v3  # noqa: F401
            import PIL.Image  # noqa: F401
        except ImportError:
            need = "imageio and imageio-ffmpeg" if self.kind == "mp4" else "pillow"
            raise InputError(f"--record {target}: writing {self.kind} needs {need} (pip install 'ttm[media]')") from None
        if self.kind != "dir" and not self.target.parent.is_dir():
            raise InputError(f"--record {target}: the folder {self.target.parent} does not exist")
        if self.kind == "dir" and self.target.exists() and not self.target.is_dir():
            raise InputError(f"--record {target}: a file of that name exists; give a folder, a .gif or a .mp4")
        if self.kind == "dir" and not self.target.parent.is_dir():
            raise InputError(f"--record {target}: the folder {self.target.parent} does not exist")
        inset = (max(32, round(width * INSET)), max(24, round(height * INSET)))
        cameras = {"both": [("overview", width, height), ("head", *inset)], "overview": [("overview", width, height)],
                   "head": [("head", width, height)]}[camera]
        super().__init__(cameras, fps, flag=f"--record {target}")
        self.speed, self.width, self.height, self.camera, self.timeline = speed, width, height, camera, timeline
        self.frames: list[np.ndarray] = []
        self.captions: list[list[str]] = []
        self.count = 0
        self._fresh: pathlib.Path | None = None

    def open(self, robot) -> None:
        """Start the renderers and, for a folder, make its fresh sibling (checking that it can be written)."""
        super().open(robot)
        if self.kind == "dir" and self._fresh is None:
            try:
                self._fresh = pathlib.Path(tempfile.mkdtemp(prefix=f".{self.target.name}.", suffix=".tmp", dir=self.target.parent))
            except OSError as e:
                raise InputError(f"--record {self.target}: cannot write in {self.target.parent}: {e.strerror}") from None

    def take(self, views: dict[str, np.ndarray]) -> None:
        caption = self.timeline.caption(self.times[-1]) if self.timeline is not None else []
        caption = caption or [f"{self.times[-1]:5.1f} s"]
        frame = compose(views, caption)
        self.captions.append(caption)
        self.count += 1
        if self.kind != "dir":
            self.frames.append(frame)
            return
        from PIL import Image

        assert self._fresh is not None
        try:
            Image.fromarray(frame).save(self._fresh / f"frame_{self.count - 1:05d}.png", compress_level=1)
        except OSError as e:
            self.abort()
            raise InputError(f"--record {self.target}: cannot write frame {self.count - 1}: {e.strerror or e}") from None

    def abort(self) -> None:
        """Give up: remove the fresh folder, leave the target as it was."""
        self.close()
        if self._fresh is not None:
            shutil.rmtree(self._fresh, ignore_errors=True)
            self._fresh = None

    def write(self) -> pathlib.Path:
        """Write the frames collected (a folder: swap the fresh one in); returns the file or folder written.

        Raises:
            InputError: when nothing was rendered, or the disk is full (the target is left as it was).
        """
        self.close()
        if not self.count:
            self.abort()
            raise InputError(f"--record {self.target}: no frames were rendered")
        try:
            if self.kind == "mp4":
                import imageio.v3 as iio

                write_atomic(self.target, iio.imwrite("<bytes>", self.frames, extension=".mp4", fps=self.fps * self.speed))
            elif self.kind == "gif":
                from PIL import Image

                images = [Image.fromarray(f) for f in self.frames]
                gif = io.BytesIO()
                images[0].save(gif, format="GIF", save_all=True, append_images=images[1:],
                               duration=round(1000 / (self.fps * self.speed)), loop=0, optimize=True)
                write_atomic(self.target, gif.getvalue())
            else:
                self._swap_in()
        except OSError as e:
            self.abort()
            raise InputError(f"--record {self.target}: {e.strerror or e}") from None
        return self.target

    def _swap_in(self) -> None:
        assert self._fresh is not None
        fresh, self._fresh = self._fresh, None
        fresh.chmod(0o777 & ~_umask())
        if not self.target.exists():
            fresh.rename(self.target)
        elif _exchange(fresh, self.target):  # fresh now holds the old frames
            shutil.rmtree(fresh)
        else:  # two renames: a crash between them leaves the old frames in a hidden sibling, never a mix
            old = pathlib.Path(tempfile.mkdtemp(prefix=f".{self.target.name}.", suffix=".old", dir=self.target.parent))
            old.rmdir()
            self.target.rename(old)
            fresh.rename(self.target)
            shutil.rmtree(old)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def strip_moments(timeline) -> list[tuple[float, str]]:
    """The strip's panels: one per tick in which the selector learnt something (starts aside), captioned by
    what happened then."""
    moments: dict[int, tuple[float, list[str]]] = {}
    for e in timeline.events:
        if e.kind != "started":
            moments.setdefault(e.tick, (e.time, []))[1].append(str(e))
    return [(t, f"{t:.1f} s  " + "; ".join(texts)) for t, texts in moments.values()]


def frame_strip(recorder: Recorder, at: list[tuple[float, str]], path: str | os.PathLike, columns: int = 0) -> pathlib.Path:
    """Panels of the recorded frames at the times in ``at``, each captioned below, written as one PNG.

    Args:
        recorder: a GIF or MP4 recorder that has filmed the run (its frames are in memory).
        at: (time, caption) per panel; each shows the first frame at or after its time.
        path: the PNG to write (atomically).
        columns: panels per row (default: all in one row).
    """
    from PIL import Image, ImageDraw

    frames, times = recorder.frames, recorder.times
    h, w = frames[0].shape[:2]
    columns = columns or len(at)
    rows = -(-len(at) // columns)
    size = max(11, h // 24)
    label = 2 * (size + 6) + 4
    strip = Image.new("RGB", (w * columns, (h + label) * rows), "white")
    draw = ImageDraw.Draw(strip)
    for i, (t, caption) in enumerate(at):
        k = next((j for j, tj in enumerate(times) if tj >= t - 1e-6), len(times) - 1)
        x, y = (i % columns) * w, (i // columns) * (h + label)
        strip.paste(Image.fromarray(frames[k]), (x, y))
        lines = _wrap(caption, draw, font(size), w - 12)
        for n, line in enumerate(lines[:2]):
            draw.text((x + 6, y + h + 4 + n * (size + 6)), line, fill="black", font=font(size))
    out = io.BytesIO()
    strip.save(out, format="PNG", optimize=True)
    write_atomic(pathlib.Path(path), out.getvalue())
    return pathlib.Path(path)


def _wrap(text: str, draw, face, width: int) -> list[str]:
    lines, line = [], ""
    for word in text.split(" "):
        trial = f"{line} {word}" if line else word
        if line and draw.textlength(trial, font=face) > width:
            lines.append(line)
            line = word
        else:
            line = trial
    return [*lines, line]
