"""What the reading layer costs: a 2 MB demonstrations file (3,000 demonstrations of 10 segments over
30,000 actions, the issue's big input) parsed by ``ttm.files.parse_json`` (limits, duplicate keys, big
integers) against plain ``json.loads``, and read whole by ``load_demonstrations`` (every field checked).
Best of several runs."""

from __future__ import annotations

import json
import pathlib
import random
import tempfile

from benchmarks import Row
from benchmarks.bench_core import _best
from ttm.demonstration import load_demonstrations
from ttm.files import parse_json


def _file(n_demos: int, folder: pathlib.Path) -> pathlib.Path:
    rng = random.Random(0)
    demos = [{"format": "ttm-demonstration/1", "name": f"d{k}", "tracks": {"left": [
        {"action": "lift", "object": f"o{rng.randrange(30_000)}", "start": i, "end": i + 0.5} for i in range(10)]}}
        for k in range(n_demos)]
    path = folder / "demos.json"
    path.write_text(json.dumps(demos))
    return path


def run(quick: bool) -> list[Row]:
    n, repeat = (300, 2) if quick else (3000, 5)
    with tempfile.TemporaryDirectory() as tmp:
        path = _file(n, pathlib.Path(tmp))
        text = path.read_text()
        plain = _best(lambda: json.loads(text), repeat)
        checked = _best(lambda: parse_json(text, str(path)), repeat)
        whole = _best(lambda: load_demonstrations(path), repeat)
    mb = len(text) / 1e6
    return [
        Row(f"parse {mb:.1f} MB: parse_json / json.loads", f"{checked * 1e3:.0f} / {plain * 1e3:.0f} ms ({checked / plain:.1f}x)"),
        Row(f"load_demonstrations, {n} demonstrations ({mb:.1f} MB)", f"{whole * 1e3:.0f} ms", "< 2 s", whole < 2),
    ]
