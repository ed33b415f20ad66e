"""The mission report: one self-contained HTML page to debug a run in a browser.

It shows, on one tick slider: a timeline of the attempts per arm (coloured by outcome, the reason on
hover, a click jumps there), the behaviour tree at that tick with every node's status and the selector's
marks (``done #1``, ``deferred: not visible; attempt 1/3``, ``waits for soy_milk``), the overview and head
camera frames of that moment, the learned structure (subtasks, threads, the precedence DAG) with the done
and running subtasks highlighted, the selector's events, and the summary. Scripts, styles, data and frames
(JPEG) are inlined: the page needs no network and no other file.

Build it live (``ttm mission cleanup --report run.html``: :class:`Report` is fed the tick records and
:class:`ReportFrames` films the run) or afterwards from a tick log and a recording (``ttm report run.jsonl
--record frames/ -o run.html``: :func:`from_log`).
"""

from __future__ import annotations

import base64
import html
import io
import json
import os
import pathlib
import typing

import numpy as np

from bt_nodes.display import marks
from tasks.cleanup.record import FPS, FrameSampler
from tasks.report.timeline import Record, Timeline, selector_node
from ttm.errors import InputError
from ttm.files import write_atomic

_STATIC = pathlib.Path(__file__).parent
#: Report frames per simulated second and their sizes: small enough for a 5 MB page of the default mission.
REPORT_FPS = 5.0
OVERVIEW_SIZE = (384, 288)
HEAD_SIZE = (192, 144)


def jpeg(frame: np.ndarray, quality: int = 72) -> str:
    """A frame as a ``data:`` URL of a JPEG."""
    from PIL import Image

    out = io.BytesIO()
    Image.fromarray(frame).convert("RGB").save(out, format="JPEG", quality=quality, optimize=True)
    return "data:image/jpeg;base64," + base64.b64encode(out.getvalue()).decode("ascii")


class ReportFrames(FrameSampler):
    """Films the overview and head cameras for the report page, kept as JPEG (call it after every tick)."""

    def __init__(self, fps: float = REPORT_FPS, flag: str = "--report"):
        super().__init__([("overview", *OVERVIEW_SIZE), ("head", *HEAD_SIZE)], fps, flag=flag)
        self.frames: list[dict[str, typing.Any]] = []

    def take(self, views: dict[str, np.ndarray]) -> None:
        self.frames.append({"t": round(self.times[-1], 3), **{name: jpeg(v) for name, v in views.items()}})


class Report:
    """Collects what the page shows, record by record (feed it every tick record in order)."""

    def __init__(self) -> None:
        self.timeline = Timeline()
        self.nodes: list[dict[str, typing.Any]] = []
        self.times: list[float] = []
        self.ticks: list[int] = []
        self.changes: list[list[typing.Any]] = []
        self.selector: list[list[typing.Any]] = []
        self._index: dict[str, int] = {}
        self._last: dict[int, list[str]] = {}
        self._last_selector: typing.Any = None
        self._first: Record | None = None

    def add(self, record: Record) -> None:
        """Take the next tick record."""
        self.timeline.add(record)
        if self._first is None:
            self._first = record
            self._shape(record)
        behaviours, extra = record["behaviours"], marks(record)
        changed = {}
        for i, node in behaviours.items():
            k = self._index.get(i)
            if k is None:
                continue
            state = [node["status"], node.get("message", ""), extra.get(i, "")]
            if self._last.get(k) != state:
                changed[k] = self._last[k] = state
        self.ticks.append(record["tick"])
        self.times.append(round(self.timeline.time, 4))
        if changed:
            self.changes.append([len(self.ticks) - 1, changed])
        found = selector_node(record)
        if found is not None:
            s = found[1]["data"]["Subtasks"]
            state = {"done": s["done"], "running": s["running"], "deferred": s["deferred"]}
            if state != self._last_selector:
                self.selector.append([len(self.ticks) - 1, state])
                self._last_selector = state

    def _shape(self, record: Record) -> None:
        """The tree's nodes in display order (depth first), with depth and kind."""
        behaviours = record["behaviours"]

        def visit(i: str, depth: int) -> None:
            node = behaviours[i]
            self._index[i] = len(self.nodes)
            self.nodes.append({"name": node["name"], "kind": node.get("data", {}).get("Kind", "behaviour"), "depth": depth})
            for c in node.get("children", ()):
                visit(c, depth + 1)

        visit(record["root"], 0)

    def structure_from_log(self) -> dict[str, typing.Any]:
        """The subtasks (with the threads of their tree), and the selector's precedence, from the first record."""
        if self._first is None or (found := selector_node(self._first)) is None:
            return {"subtasks": [], "precedence": []}
        behaviours, (_, node) = self._first["behaviours"], found

        def leaves(i: str) -> list[str]:
            n = behaviours[i]
            kids = n.get("children", [])
            return [x for c in kids for x in leaves(c)] if kids else [n["name"]]

        subtasks = []
        for c in node.get("children", ()):
            child = behaviours[c]
            parallel = child.get("data", {}).get("Kind") == "parallel"
            threads = [leaves(t) for t in child.get("children", [])] if parallel else [leaves(c)]
            threads = [[a for a in t if not a.startswith("acquire")] for t in threads]
            subtasks.append({"name": child["name"], "kind": {1: "unimanual", 2: "bimanual"}.get(len(threads), "multimanual"),
                             "threads": threads})
        return {"subtasks": subtasks, "precedence": node["data"]["Subtasks"]["precedence"]}

    def summary_from_log(self) -> dict[str, typing.Any]:
        """Success, the selector's last word and the subtasks done, as far as a tick log tells."""
        last = self.timeline.latest
        state = self._last_selector or {"done": []}
        finished = [e for e in self.timeline.events if e.kind == "finished"]
        root = self._last.get(0, ["INVALID", "", ""])
        return {"success": root[0] == "SUCCESS", "message": finished[-1].reason if finished else (last and str(last)) or root[1],
                "completed": list(state["done"]), "ticks": len(self.ticks),
                "sim_time_s": self.times[-1] if self.times else 0.0}

    def data(self, summary: dict[str, typing.Any], structure: dict[str, typing.Any], frames: list[dict[str, typing.Any]]) -> dict[str, typing.Any]:
        """Everything the page's script reads."""
        return {
            "unit": self.timeline.unit,
            "summary": summary,
            "structure": structure,
            "nodes": self.nodes,
            "ticks": self.ticks,
            "times": self.times,
            "changes": self.changes,
            "selector": self.selector,
            "spans": [{"subtask": s.subtask, "attempt": s.attempt, "arms": s.arms, "start": s.start,
                       "end": s.end if s.end is not None else (self.times[-1] if self.times else s.start),
                       "start_index": self.ticks.index(s.start_tick) if s.start_tick in self.ticks else 0,
                       "end_index": self.ticks.index(s.end_tick) if s.end_tick in self.ticks else len(self.ticks) - 1,
                       "outcome": s.outcome, "reason": s.reason} for s in self.timeline.all_spans()],
            "events": [{"index": self.ticks.index(e.tick) if e.tick in self.ticks else 0, "time": e.time, "kind": e.kind,
                        "text": str(e)} for e in self.timeline.events],
            "frames": frames,
        }

    def html(self, summary: dict[str, typing.Any], structure: dict[str, typing.Any],
             frames: list[dict[str, typing.Any]], title: str = "mission report") -> str:
        """The page."""
        if not self.ticks:
            raise InputError("the report has no tick records")
        payload = json.dumps(self.data(summary, structure, frames), separators=(",", ":")).replace("</", "<\\/")
        page = (_STATIC / "page.html").read_text(encoding="utf-8")
        for key, value in (("TITLE", html.escape(title)), ("CSS", (_STATIC / "report.css").read_text(encoding="utf-8")),
                           ("JS", (_STATIC / "report.js").read_text(encoding="utf-8")), ("DATA", payload)):
            page = page.replace(f"/*{key}*/", value)
        return page

    def write(self, path: str | os.PathLike, summary, structure, frames, title: str = "mission report") -> pathlib.Path:
        """Write the page atomically."""
        write_atomic(pathlib.Path(path), self.html(summary, structure, frames, title))
        return pathlib.Path(path)


def structure_dict(structure) -> dict[str, typing.Any]:
    """A :class:`ttm.structure.TaskStructure` as the page draws it (precedence as the transitive reduction)."""
    return {
        "subtasks": [{"name": s.name, "kind": s.kind, "threads": [list(t) for t in s.threads]} for s in structure.subtasks],
        "precedence": [list(e) for e in structure.precedence_graph(names=True).edges],
    }


def recorded_frames(path: str | os.PathLike, fps: float = FPS) -> list[dict[str, typing.Any]]:
    """The frames of a recording (``--record`` output: a folder of PNGs, a GIF or an MP4), at ``fps``.

    Raises:
        InputError: naming the recording when it cannot be read.
    """
    p = pathlib.Path(path)
    try:
        from PIL import Image

        if p.is_dir():
            files = sorted(p.glob("frame_*.png"))
            if not files:
                raise InputError(f"--record {p}: no frame_*.png in the folder")
            step = max(1, round(fps / REPORT_FPS))
            out = []
            for k in range(0, len(files), step):
                with Image.open(files[k]) as im:
                    out.append({"t": round(k / fps, 3), "overview": jpeg(_fit(np.asarray(im.convert("RGB"))))})
            return out
        if p.suffix.lower() == ".gif":
            out, t = [], 0.0
            with Image.open(p) as im:
                for k in range(getattr(im, "n_frames", 1)):
                    im.seek(k)
                    if not out or t - out[-1]["t"] >= 1 / REPORT_FPS - 1e-6:
                        out.append({"t": round(t, 3), "overview": jpeg(_fit(np.asarray(im.convert("RGB"))))})
                    t += im.info.get("duration", 1000 / fps) / 1000
            return out
        if p.suffix.lower() == ".mp4":
            import imageio.v3 as iio

            frames = iio.imread(p)
            step = max(1, round(fps / REPORT_FPS))
            return [{"t": round(k / fps, 3), "overview": jpeg(_fit(frames[k]))} for k in range(0, len(frames), step)]
    except InputError:
        raise
    except (OSError, ValueError) as e:
        raise InputError(f"--record {p}: cannot read the recording: {getattr(e, 'strerror', None) or e}") from None
    raise InputError(f"--record {p}: give a folder of frames, a .gif or a .mp4")


def _fit(frame: np.ndarray) -> np.ndarray:
    """A frame shrunk to the report's overview width."""
    from PIL import Image

    image = Image.fromarray(frame)
    if image.width > OVERVIEW_SIZE[0]:
        image = image.resize((OVERVIEW_SIZE[0], round(image.height * OVERVIEW_SIZE[0] / image.width)))
    return np.asarray(image)


def from_log(records: typing.Iterable[Record], recording: str | os.PathLike | None = None, fps: float = FPS) -> tuple[Report, dict, dict, list]:
    """A report of a tick log (and a recording): the report, its summary, structure and frames."""
    report = Report()
    for record in records:
        report.add(record)
    frames = recorded_frames(recording, fps) if recording else []
    return report, report.summary_from_log(), report.structure_from_log(), frames
