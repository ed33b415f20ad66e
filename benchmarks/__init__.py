"""Benchmarks: ``python -m benchmarks`` runs every ``bench_*`` module and prints one table.

Each module defines ``run(quick: bool) -> list[Row]``. Targets are reported next to what was measured,
never asserted: speed belongs here, not in the tests.
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class Row:
    """One measured figure: what was measured, the value with its unit, the target, and whether it was met."""

    name: str
    value: str
    target: str = ""
    met: bool | None = None
