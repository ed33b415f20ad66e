"""Demonstrations: tracks (one per hand) of action segments, read from JSON or KIT bimacs files.

An action is its verb plus its object, ``"lift soy_milk"`` (just the verb without an object). Hands are
kept here and abstracted away by the model. Every reader validates fully before it returns, so bad input
raises :class:`DemonstrationError` naming the file, the demonstration and the segment, and nothing is
half-read.
"""

from __future__ import annotations

import json
import os
import pathlib
import warnings
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping

from ttm.action import action_name
from ttm.errors import InputError
from ttm.files import Invalid, array, fields, name as checked_name, number, read_json, shown, write_atomic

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

MAX_WEIGHT = 1e6
"""The largest weight of one demonstration. Models count weights in fixed point (``ttm.model``), exactly
in any order up to a summed weight of 2**53 units of 1e-6 (about 9e9), so a million per demonstration
leaves room for thousands of them; a heavier one is refused."""
MAX_TIME = 1e9
"""Segment times lie within +-1e9 s (32 years): the relations' arithmetic stays exact far beyond any
recording."""
MAX_FPS = 1e6
"""The largest frame rate accepted for bimacs takes."""


class DemonstrationError(InputError):
    """Invalid demonstration input; the message names the file, demonstration and segment."""

    def __init__(self, message: str, file: str | None = None, demo: str | None = None, segment: str | None = None):
        self.file, self.demo, self.segment, self.reason = file, demo, segment, message
        where = [p for p in (file, demo and f"demonstration {demo!r}", segment) if p]
        super().__init__(": ".join([*where, message]) if where else message)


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
        if not (abs(self.start) <= MAX_TIME and abs(self.end) <= MAX_TIME):  # also false for NaN
            raise DemonstrationError(f"{self.verb!r}: time outside +-{MAX_TIME:g} s ({self.start}, {self.end})")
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
        try:
            name = checked_name(name, "'name'", spaces=True)
        except Invalid as e:
            raise DemonstrationError(str(e), file, fallback) from None
        if d.get("format") != DEMONSTRATION_FORMAT:
            got = "no 'format' key" if "format" not in d else f"format {shown(d['format'])}"
            raise DemonstrationError(f"unknown format tag ({got}; expected {DEMONSTRATION_FORMAT!r})", file, name)
        try:
            fields(d, ("format",), ("name", "weight", "tracks"))
        except Invalid as e:
            raise DemonstrationError(str(e), file, name) from None
        weight = _check_weight(d.get("weight", 1.0), file, name)
        if "tracks" not in d:
            raise DemonstrationError("missing key 'tracks' (an object of track name -> segments)", file, name)
        tracks = d["tracks"]
        if not isinstance(tracks, dict) or not tracks:
            raise DemonstrationError(f"'tracks' must be a non-empty object of track name -> segments, got {shown(tracks)}", file, name)
        parsed = {}
        for track, items in tracks.items():
            where = f"track {shown(track)}"
            try:
                checked_name(track, "a track name")
                array(items, where)
            except Invalid as e:
                raise DemonstrationError(str(e), file, name) from None
            segments = tuple(_parse_segment(item, file, name, f"{where}, segment {i}") for i, item in enumerate(items))
            parsed[track] = _check_track(segments, file, name, track)
        return cls(name=name, tracks=parsed, weight=weight)


def _parse_segment(item: Any, file: str | None, demo: str, where: str) -> Segment:
    try:
        fields(item, ("action", "start", "end"), ("object",), "a segment object")
        verb = checked_name(item["action"], "'action'")
        obj = item.get("object")
        obj = None if obj is None else checked_name(obj, "'object'")
        start, end = (float(number(item[key], repr(key), -MAX_TIME, MAX_TIME)) for key in ("start", "end"))
    except Invalid as e:
        raise DemonstrationError(str(e), file, demo, where) from None
    if end <= start:
        raise DemonstrationError(f"end <= start ({end} <= {start})", file, demo, where)
    return Segment(start, end, verb, obj)


def _check_weight(weight: Any, file: str | None, demo: str) -> float:
    if isinstance(weight, (int, float)) and not isinstance(weight, bool) and weight < 0:
        raise DemonstrationError(f"negative weight ({weight})", file, demo)
    try:
        return float(number(weight, "'weight'", 0, MAX_WEIGHT))
    except Invalid as e:
        raise DemonstrationError(str(e), file, demo) from None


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


def demonstration_files(path: str | pathlib.Path) -> list[pathlib.Path]:
    """The files a path stands for: itself, or a folder's ``.json`` files (recursively, in name order).

    Raises:
        DemonstrationError: for a missing path or a folder without ``.json`` files.
    """
    path = pathlib.Path(path)
    if path.is_dir():
        files = sorted(p for p in path.rglob("*.json") if p.is_file())
        if not files:
            raise DemonstrationError("no .json files in this directory", str(path))
        return files
    if not path.exists():
        raise DemonstrationError("no such file or directory", str(path))
    return [path]


def check_distinct(paths: Iterable[str | pathlib.Path]) -> None:
    """Refuse inputs that name one file twice (directly or through folders): it would count twice.

    Raises:
        DemonstrationError: naming the file and both ways it was given.
    """
    seen: dict[str, str] = {}
    for path in paths:
        for file in demonstration_files(path):
            key = os.path.realpath(file)
            if key in seen:
                via = "" if seen[key] == str(path) else f" (through {seen[key]} and {path})"
                raise DemonstrationError(f"given twice{via}; every demonstration counts once", str(file))
            seen[key] = str(path)


def load_demonstrations(path: str | pathlib.Path) -> list[Demonstration]:
    """Every demonstration in a ``ttm-demonstration/1`` file (one object or an array) or directory.

    A directory is read recursively, files in name order. All of it is validated before anything is
    returned.

    Raises:
        DemonstrationError: for the first invalid file, demonstration or segment.
    """
    demos: list[Demonstration] = []
    for file in demonstration_files(path):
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
    try:
        number(fps, "fps", 0, MAX_FPS, above=True)
    except Invalid as e:
        raise DemonstrationError(str(e), file, name) from None
    if not isinstance(d, dict):
        raise DemonstrationError("expected a JSON object with 'right_hand' and 'left_hand'", file, name)
    try:
        fields(d, (), _BIMACS_KEYS)
    except Invalid as e:
        raise DemonstrationError(str(e), file, name) from None
    hands = [k for k in _BIMACS_HANDS if k in d]
    if not hands:
        raise DemonstrationError("missing key 'right_hand' / 'left_hand'", file, name)
    labels = _bimacs_labels(d, hands, file, name)
    skip = set(skip)
    tracks: dict[str, tuple[Segment, ...]] = {}
    for hand in hands:
        seq = d[hand]
        segments = []
        for i in range(0, len(seq) - 1, 2):
            where = f"{hand}, segment {i // 2}"
            f0, act, f1 = seq[i], seq[i + 1], seq[i + 2]
            try:
                for f in (f0, f1):
                    number(f, "a frame", 0, MAX_TIME)
            except Invalid as e:
                raise DemonstrationError(str(e), file, name, where) from None
            if act is None:
                warnings.warn(f"{file or name}: {where}: null action id skipped", stacklevel=2)
                continue
            if isinstance(act, bool) or not isinstance(act, int) or not 0 <= act < len(BIMACS_ACTIONS):
                raise DemonstrationError(f"unknown action id {shown(act)} (0..{len(BIMACS_ACTIONS) - 1})", file, name, where)
            verb = BIMACS_ACTIONS[act]
            if verb in skip:
                continue
            if f1 <= f0:
                raise DemonstrationError(f"end <= start (frames {f1} <= {f0})", file, name, where)
            if not (abs(f0 / fps) <= MAX_TIME and abs(f1 / fps) <= MAX_TIME):
                raise DemonstrationError(f"frames {f0}..{f1} at {fps:g} fps lie beyond {MAX_TIME:g} s", file, name, where)
            obj = _bimacs_object(labels[hand][i // 2] if hand in labels else None, file, name, where)
            segments.append(Segment(f0 / fps, f1 / fps, verb, obj))
        tracks[hand.removesuffix("_hand")] = _check_track(tuple(segments), file, name, hand)
    return Demonstration(name=name, tracks=tracks)


_BIMACS_HANDS = ("left_hand", "right_hand")
_BIMACS_KEYS = (*_BIMACS_HANDS, "objects")


def _bimacs_labels(d: dict, hands: list[str], file: str | None, demo: str) -> dict[str, list]:
    """The hands' sequences checked, and their ``objects`` labels: an object of hand -> one label per segment."""
    for hand in hands:
        seq = d[hand]
        if not isinstance(seq, list) or len(seq) < 3 or len(seq) % 2 == 0:
            raise DemonstrationError(f"{hand!r} must be [f0, a0, f1, ..., fN] (odd length >= 3), got {shown(seq)}", file, demo)
    objects = d.get("objects")
    if objects is None:
        return {}
    try:
        fields(objects, (), hands, "an object of hand -> one object label per segment")
    except Invalid as e:
        absent = [h for h in _BIMACS_HANDS if h not in hands and isinstance(objects, dict) and h in objects]
        if absent:
            raise DemonstrationError(f"objects: labels for {absent[0]!r}, which the take does not have", file, demo) from None
        raise DemonstrationError(f"objects: {e}", file, demo) from None
    for hand, labels in objects.items():
        n = len(d[hand]) // 2
        if not isinstance(labels, list):
            raise DemonstrationError(f"objects: {hand!r} must be an array of {n} labels, got {shown(labels)}", file, demo)
        if len(labels) != n:
            raise DemonstrationError(f"objects: {hand!r} has {len(labels)} labels for {n} segments (one per segment)", file, demo)
    return objects


def _bimacs_object(label: Any, file: str | None, demo: str, where: str) -> str | None:
    if label is None:
        return None
    if isinstance(label, int) and not isinstance(label, bool) and 0 <= label < len(BIMACS_OBJECTS):
        return BIMACS_OBJECTS[label]
    try:
        return checked_name(label, "object label")
    except Invalid:
        raise DemonstrationError(f"unknown object label {shown(label)} (an id 0..{len(BIMACS_OBJECTS) - 1} or a name)",
                                 file, demo, where) from None


def load_bimacs(path: str | pathlib.Path, fps: float = BIMACS_FPS) -> list[Demonstration]:
    """Every bimacs ground-truth take in a file or directory (recursively), named by its relative path.

    Raises:
        DemonstrationError: for the first malformed file or take.
    """
    root = pathlib.Path(path)
    demos = []
    for file in demonstration_files(root):
        name = str(file.relative_to(root).with_suffix("")) if root.is_dir() else file.stem
        demos.append(bimacs_from_dict(read_json(file, "bimacs ground truth", DemonstrationError), name, fps, str(file)))
    return demos
