"""Demonstrations: tracks (one per hand) of action segments, read from JSON or KIT bimacs files.

An action is its verb plus its object, ``"lift soy_milk"`` (just the verb without an object). Hands are
kept here and abstracted away by the model. Every reader validates fully before it returns, so bad input
raises :class:`DemonstrationError` naming the file, the demonstration and the segment, and nothing is
half-read.
"""

from __future__ import annotations

import json
import math
import pathlib
import warnings
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping

from ttm.errors import InputError
from ttm.files import read_json, write_atomic

DEMONSTRATION_FORMAT = "ttm-demonstration/1"

BIMACS_ACTIONS = (
    "idle", "approach", "retreat", "lift", "place", "hold", "pour", "cut", "hammer", "saw", "stir", "screw",
    "drink", "wipe",
)
"""KIT Bimanual Actions Dataset action ids, in id order."""

BIMACS_OBJECTS = (
    "bowl", "knife", "screwdriver", "cutting_board", "whisk", "hammer", "bottle", "cup", "banana", "cereals",
    "sponge", "wood", "saw", "hard_drive", "left_hand", "right_hand",
)
"""KIT Bimanual Actions Dataset object ids, in id order."""

BIMACS_FPS = 30.0


class DemonstrationError(InputError):
    """Invalid demonstration input; the message names the file, demonstration and segment."""

    def __init__(self, message: str, file: str | None = None, demo: str | None = None, segment: str | None = None):
        self.file, self.demo, self.segment, self.reason = file, demo, segment, message
        where = [p for p in (file, demo and f"demonstration {demo!r}", segment) if p]
        super().__init__(": ".join([*where, message]) if where else message)


def action_name(verb: str, obj: str | None) -> str:
    """The model's name of an action: ``"lift soy_milk"``, or just the verb without an object."""
    return f"{verb} {obj}" if obj else verb


def split_action(name: str) -> tuple[str, str | None]:
    """``"lift soy_milk"`` -> ``("lift", "soy_milk")``; ``"idle"`` -> ``("idle", None)``."""
    verb, _, obj = name.partition(" ")
    return verb, (obj or None)


@dataclass(frozen=True, order=True)
class Segment:
    """One action performed by one hand over ``[start, end)`` seconds."""

    start: float
    end: float
    verb: str
    object: str | None = None
    action: str = field(init=False, compare=False, repr=False)
    """The model's name of the action, ``verb object``."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.start) and math.isfinite(self.end)):
            raise DemonstrationError(f"{self.verb!r}: non-finite time ({self.start}, {self.end})")
        if self.end <= self.start:
            raise DemonstrationError(f"{self.verb!r}: end <= start ({self.end} <= {self.start})")
        object.__setattr__(self, "action", action_name(self.verb, self.object))

    @property
    def duration(self) -> float:
        return self.end - self.start

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"action": self.verb}
        if self.object:
            d["object"] = self.object
        d.update(start=self.start, end=self.end)
        return d


@dataclass(frozen=True)
class Demonstration:
    """A multi-track demonstration (``left``/``right`` for a person; more tracks are allowed).

    Attributes:
        name: identifies the demonstration in messages and files.
        tracks: per track, its segments in time order; segments of one track never overlap.
        weight: how much the demonstration counts in a model (>= 0).
    """

    name: str
    tracks: Mapping[str, tuple[Segment, ...]]
    weight: float = 1.0

    def __post_init__(self) -> None:
        _check_weight(self.weight, None, self.name)
        tracks = {t: _check_track(tuple(segs), None, self.name, t) for t, segs in self.tracks.items()}
        object.__setattr__(self, "tracks", tracks)  # time-ordered, whatever order they came in

    @property
    def segments(self) -> list[tuple[str, Segment]]:
        """All ``(track, segment)`` pairs, by start time, then track."""
        return sorted(((t, s) for t, segs in self.tracks.items() for s in segs), key=lambda p: (p[1].start, p[0]))

    @property
    def actions(self) -> set[str]:
        return {s.action for segs in self.tracks.values() for s in segs}

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": DEMONSTRATION_FORMAT,
            "name": self.name,
            "weight": self.weight,
            "tracks": {t: [s.to_dict() for s in segs] for t, segs in self.tracks.items()},
        }

    @classmethod
    def from_dict(cls, d: Any, file: str | None = None, index: int | None = None) -> "Demonstration":
        """Parse one ``ttm-demonstration/1`` object.

        Raises:
            DemonstrationError: naming the file, the demonstration and the segment at fault.
        """
        fallback = f"#{index}" if index is not None else (pathlib.Path(file).stem if file else None)
        if not isinstance(d, dict):
            raise DemonstrationError(f"expected a JSON object, got {type(d).__name__}", file, fallback)
        name = d.get("name", fallback or "demonstration")
        if not isinstance(name, str):
            raise DemonstrationError(f"'name' must be a string, got {name!r}", file, fallback)
        if d.get("format") != DEMONSTRATION_FORMAT:
            got = "no 'format' key" if "format" not in d else f"format {d['format']!r}"
            raise DemonstrationError(f"unknown format tag ({got}; expected {DEMONSTRATION_FORMAT!r})", file, name)
        weight = _check_weight(d.get("weight", 1.0), file, name)
        if "tracks" not in d:
            raise DemonstrationError("missing key 'tracks' (an object of track name -> segments)", file, name)
        tracks = d["tracks"]
        if not isinstance(tracks, dict) or not tracks:
            raise DemonstrationError(f"'tracks' must be a non-empty object of track name -> segments, got {tracks!r}", file, name)
        parsed = {}
        for track, items in tracks.items():
            if not isinstance(items, list):
                raise DemonstrationError(f"track {track!r} must be a list of segments", file, name)
            segments = tuple(_parse_segment(item, file, name, f"track {track!r}, segment {i}") for i, item in enumerate(items))
            parsed[track] = _check_track(segments, file, name, track)
        return cls(name=name, tracks=parsed, weight=weight)


def _parse_segment(item: Any, file: str | None, demo: str, where: str) -> Segment:
    if not isinstance(item, dict):
        raise DemonstrationError(f"a segment must be an object, got {item!r}", file, demo, where)
    for key in ("action", "start", "end"):
        if key not in item:
            raise DemonstrationError(f"missing key {key!r}", file, demo, where)
    verb, obj = item["action"], item.get("object")
    if not isinstance(verb, str) or not verb.strip() or " " in verb.strip():
        raise DemonstrationError(f"'action' must be a verb without spaces, got {verb!r}", file, demo, where)
    if obj is not None and (not isinstance(obj, str) or not obj.strip() or " " in obj.strip()):
        raise DemonstrationError(f"'object' must be a name without spaces, got {obj!r}", file, demo, where)
    times = []
    for key in ("start", "end"):
        v = item[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise DemonstrationError(f"{key!r} must be a number of seconds, got {v!r}", file, demo, where)
        if not math.isfinite(v):
            raise DemonstrationError(f"{key!r} is not finite ({v})", file, demo, where)
        times.append(float(v))
    start, end = times
    if end <= start:
        raise DemonstrationError(f"end <= start ({end} <= {start})", file, demo, where)
    return Segment(start, end, verb.strip(), obj.strip() if obj else None)


def _check_weight(weight: Any, file: str | None, demo: str) -> float:
    if isinstance(weight, bool) or not isinstance(weight, (int, float)) or not math.isfinite(weight):
        raise DemonstrationError(f"'weight' must be a finite number, got {weight!r}", file, demo)
    if weight < 0:
        raise DemonstrationError(f"negative weight ({weight})", file, demo)
    return float(weight)


def _check_track(segments: tuple[Segment, ...], file: str | None, demo: str, track: str) -> tuple[Segment, ...]:
    ordered = tuple(sorted(segments))
    for a, b in zip(ordered, ordered[1:]):
        if b.start < a.end:
            raise DemonstrationError(
                f"overlapping segments in one track: {a.action!r} [{a.start}, {a.end}) and "
                f"{b.action!r} [{b.start}, {b.end})",
                file, demo, f"track {track!r}",
            )
    return ordered


# --------------------------------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------------------------------


def _files(path: pathlib.Path) -> list[pathlib.Path]:
    if path.is_dir():
        files = sorted(p for p in path.rglob("*.json") if p.is_file())
        if not files:
            raise DemonstrationError("no .json files in this directory", str(path))
        return files
    if not path.exists():
        raise DemonstrationError("no such file or directory", str(path))
    return [path]


def load_demonstrations(path: str | pathlib.Path) -> list[Demonstration]:
    """Every demonstration in a ``ttm-demonstration/1`` file (one object or an array) or directory.

    A directory is read recursively, files in name order. All of it is validated before anything is
    returned.

    Raises:
        DemonstrationError: for the first invalid file, demonstration or segment.
    """
    demos: list[Demonstration] = []
    for file in _files(pathlib.Path(path)):
        data = read_json(file, "demonstrations", DemonstrationError)
        items = data if isinstance(data, list) else [data]
        if not items:
            raise DemonstrationError("empty array: no demonstrations", str(file))
        demos.extend(Demonstration.from_dict(d, str(file), i if isinstance(data, list) else None) for i, d in enumerate(items))
    return demos


def save_demonstrations(demos: Iterable[Demonstration], path: str | pathlib.Path) -> None:
    """Write demonstrations as one JSON array, atomically."""
    write_atomic(path, json.dumps([d.to_dict() for d in demos], indent=1) + "\n")


def bimacs_from_dict(
    d: Any, name: str, fps: float = BIMACS_FPS, file: str | None = None, skip: Iterable[str] = ("idle",)
) -> Demonstration:
    """A demonstration from one KIT bimacs ground-truth take.

    ``{"right_hand": [f0, a0, f1, a1, ..., fN], "left_hand": [...]}``: frame boundaries at even positions,
    action ids at odd ones; segment i spans frames ``[f_i, f_{i+1})``. Optional object labels go in
    ``"objects": {"right_hand": [o0, o1, ...]}``, one per segment, as ids or names (null for none).
    Segments whose action is in ``skip`` (default: idle) are dropped; a null action id is skipped with a
    warning.

    Raises:
        DemonstrationError: for a malformed take.
    """
    if fps <= 0 or not math.isfinite(fps):
        raise DemonstrationError(f"fps must be positive, got {fps}", file, name)
    if not isinstance(d, dict):
        raise DemonstrationError("expected a JSON object with 'right_hand' and 'left_hand'", file, name)
    hands = [k for k in ("left_hand", "right_hand") if k in d]
    if not hands:
        raise DemonstrationError("missing key 'right_hand' / 'left_hand'", file, name)
    objects = d.get("objects") or {}
    skip = set(skip)
    tracks: dict[str, tuple[Segment, ...]] = {}
    for hand in hands:
        seq = d[hand]
        if not isinstance(seq, list) or len(seq) < 3 or len(seq) % 2 == 0:
            raise DemonstrationError(f"{hand!r} must be [f0, a0, f1, ..., fN] (odd length >= 3)", file, name)
        labels = objects.get(hand) if isinstance(objects, dict) else None
        segments = []
        for i in range(0, len(seq) - 1, 2):
            where = f"{hand}, segment {i // 2}"
            f0, act, f1 = seq[i], seq[i + 1], seq[i + 2]
            for f in (f0, f1):
                if isinstance(f, bool) or not isinstance(f, (int, float)) or not math.isfinite(f):
                    raise DemonstrationError(f"frame must be a number, got {f!r}", file, name, where)
            if act is None:
                warnings.warn(f"{file or name}: {where}: null action id skipped", stacklevel=2)
                continue
            if isinstance(act, bool) or not isinstance(act, int) or not 0 <= act < len(BIMACS_ACTIONS):
                raise DemonstrationError(f"unknown action id {act!r} (0..{len(BIMACS_ACTIONS) - 1})", file, name, where)
            verb = BIMACS_ACTIONS[act]
            if verb in skip:
                continue
            if f1 <= f0:
                raise DemonstrationError(f"end <= start (frames {f1} <= {f0})", file, name, where)
            obj = _bimacs_object(labels[i // 2] if labels and i // 2 < len(labels) else None, file, name, where)
            segments.append(Segment(f0 / fps, f1 / fps, verb, obj))
        tracks[hand.removesuffix("_hand")] = _check_track(tuple(segments), file, name, hand)
    return Demonstration(name=name, tracks=tracks)


def _bimacs_object(label: Any, file: str | None, demo: str, where: str) -> str | None:
    if label is None:
        return None
    if isinstance(label, int) and not isinstance(label, bool) and 0 <= label < len(BIMACS_OBJECTS):
        return BIMACS_OBJECTS[label]
    if isinstance(label, str) and label.strip() and " " not in label.strip():
        return label.strip()
    raise DemonstrationError(f"unknown object label {label!r}", file, demo, where)


def load_bimacs(path: str | pathlib.Path, fps: float = BIMACS_FPS) -> list[Demonstration]:
    """Every bimacs ground-truth take in a file or directory (recursively), named by its relative path.

    Raises:
        DemonstrationError: for the first malformed file or take.
    """
    root = pathlib.Path(path)
    demos = []
    for file in _files(root):
        name = str(file.relative_to(root).with_suffix("")) if root.is_dir() else file.stem
        demos.append(bimacs_from_dict(read_json(file, "bimacs ground truth", DemonstrationError), name, fps, str(file)))
    return demos
