"""Statistics of a sweep: success rate with its Wilson interval, failures by first reason, success by object
count, by number of deferrals, and the wall-time distribution. Plain functions over records."""

from __future__ import annotations

import math
import typing
from collections import defaultdict
from dataclasses import dataclass

from tasks.sweep.sweep import Record

def wilson(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (95% for the default ``z``); (0, 1) for ``n`` 0."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def _history(record: Record, status: str) -> list[dict[str, typing.Any]]:
    """The selector's attempt records of the mission (its ``history``) with this status."""
    return [a for a in record.mission.get("history", []) if a.get("status") == status]


def deferrals(record: Record) -> int:
    """How often the selector deferred a subtask to wait for the world (``not visible``, ``blocked``)."""
    return len(_history(record, "deferred"))


def attempts(record: Record) -> int:
    """The attempts the mission spent: those that succeeded or failed (waits and preemptions aside)."""
    return len(_history(record, "success")) + len(_history(record, "failure"))


def first_reason(record: Record) -> str:
    """Why a failed mission failed, as a group: the reason of its first failed attempt, else of its first
    deferral, without the object it names (``blocked: soy_milk on top`` is ``blocked``); without either,
    the head of its message (``timeout``, ``error``, ``deadlock``), or ``not in the box`` when every
    subtask succeeded but an object is not in the box. Empty for a success."""
    if record.success:
        return ""
    why = (_history(record, "failure") or _history(record, "deferred"))[:1]
    if why:
        return str(why[0].get("reason", "")).split(":", 1)[0] or "failure without a reason"
    head = str(record.mission.get("message", "")).split(":", 1)[0]
    return head if head in ("timeout", "error", "deadlock") else "not in the box"


@dataclass(frozen=True)
class Rate:
    """Successes out of n, with the 95% Wilson interval."""

    successes: int
    n: int

    @property
    def rate(self) -> float:
        return self.successes / self.n if self.n else 0.0

    @property
    def interval(self) -> tuple[float, float]:
        return wilson(self.successes, self.n)


@dataclass(frozen=True)
class DeferralRow:
    """Missions with one number of deferrals: how many, how many succeeded, mean simulated time and attempts."""

    deferrals: int
    rate: Rate
    sim_time_s: float
    attempts: float


@dataclass(frozen=True)
class Statistics:
    """Everything the summary, the plot and the report show.

    Attributes:
        overall: successes out of all missions.
        reasons: failed missions per first reason, most frequent first, each with its records.
        by_objects: success per object count.
        by_deferrals: per number of deferrals.
        wall_times: sorted wall-clock seconds per mission.
        errors: missions that raised or were lost.
    """

    overall: Rate
    reasons: list[tuple[str, list[Record]]]
    by_objects: dict[int, Rate]
    by_deferrals: list[DeferralRow]
    wall_times: list[float]
    errors: int


def statistics(records: typing.Sequence[Record]) -> Statistics:
    """The statistics of a sweep's records."""
    failed: dict[str, list[Record]] = defaultdict(list)
    for r in records:
        if not r.success:
            failed[first_reason(r)].append(r)
    reasons = sorted(failed.items(), key=lambda kv: (-len(kv[1]), kv[0]))
    by_objects = {n: Rate(sum(r.success for r in rs), len(rs)) for n, rs in sorted(_group(records, lambda r: r.objects).items())}
    rows = []
    for d, rs in sorted(_group(records, deferrals).items()):
        rows.append(DeferralRow(d, Rate(sum(r.success for r in rs), len(rs)),
                                sum(r.mission.get("sim_time_s", 0.0) for r in rs) / len(rs),
                                sum(attempts(r) for r in rs) / len(rs)))
    return Statistics(Rate(sum(r.success for r in records), len(records)), reasons, by_objects, rows,
                      sorted(r.wall_time_s for r in records), sum(r.error for r in records))


def _group(records: typing.Iterable[Record], key: typing.Callable[[Record], int]) -> dict[int, list[Record]]:
    out: dict[int, list[Record]] = defaultdict(list)
    for r in records:
        out[key(r)].append(r)
    return out
