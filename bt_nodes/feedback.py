"""The admissible-subtask selector's feedback messages: what runs, what is retried, why nothing can run.

A deadlock names every pending child: a child with no pending predecessor has failed for good (how often,
why, after how many deferrals); any other waits for its nearest pending predecessors, for example
``"deadlock: cereal_bars failed 3 times (not visible); rusk waits for soy_milk"``.
"""

from __future__ import annotations

import typing

from bt_nodes.constraints import Compiled


def plural(n: int, word: str) -> str:
    """``"1 arm"``, ``"2 arms"``."""
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def done_message(done: typing.Sequence[str]) -> str:
    """Every child done, in the order they became done."""
    return f"all {plural(len(done), 'subtask')} done: {', '.join(done)}"


def running_message(running: typing.Iterable[str], held: typing.Mapping[str, float | None], reasons: typing.Mapping[str, str]) -> str:
    """The running children, then the held-back ones with their reasons (a ``held`` time of None: deferred)."""
    parts = [f"{' and '.join(running)} running"]
    deferred = [f"{n} ({reasons[n]})" for n, t in held.items() if t is None]
    failed = [f"{n} ({reasons[n]})" for n, t in held.items() if t is not None]
    if deferred:
        parts.append("deferred: " + ", ".join(deferred))
    if failed:
        parts.append("failed: " + ", ".join(failed))
    return "; ".join(parts)


def retrying_message(later: typing.Iterable[str], held: typing.Mapping[str, float | None],
                     reasons: typing.Mapping[str, str], now: float) -> str:
    """The children that run again in a later tick: at their retry time, or in the next tick."""
    def one(n: str) -> str:
        retry = held.get(n)
        when = f"at {retry:g}" if retry is not None and retry > now else "next tick"
        return f"{n} {when} ({reasons[n]})" if n in reasons else f"{n} {when}"

    return "retrying " + ", ".join(one(n) for n in later)


def deadlock_message(compiled: Compiled, done: typing.Container[str], attempts: typing.Mapping[str, int],
                     deferrals: typing.Mapping[str, int], reasons: typing.Mapping[str, str],
                     key: typing.Callable[[str], typing.Any]) -> str:
    """Why no pending child can ever run again, each pending child named (``key``: the preference order)."""
    pending_set = {n for n in compiled.names if n not in done}
    pending = sorted(pending_set, key=lambda n: (len(compiled.before[n] & pending_set), key(n)))
    parts = []
    waiting = {n for n in pending if (compiled.before[n] & pending_set)}
    for n in pending:  # a pending child with no pending predecessor has failed for good
        if n not in waiting:
            k, d = attempts.get(n, 0), deferrals.get(n, 0)
            after = f" after {plural(d, 'deferral')}" if d else ""
            parts.append(f"{n} failed {plural(k, 'time')} ({reasons.get(n, 'no reason')}){after}")
    for n in pending:
        if n not in waiting:
            continue
        waits = (compiled.before[n] & pending_set) - {n}
        nearest = [a for a in waits if not any(a in compiled.before[b] for b in waits if b != a)] or list(waits)
        cycle = " (a cycle in the constraints)" if n in compiled.before[n] else ""
        parts.append(f"{n} waits for {', '.join(sorted(nearest, key=key)) or 'itself'}{cycle}")
    return "deadlock: " + "; ".join(parts)
