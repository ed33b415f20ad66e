"""Run the benchmarks: ``python -m benchmarks [--quick] [--only NAME]``."""

import argparse
import importlib
import os
import pkgutil
import platform
import sys

import benchmarks


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__)
    parser.add_argument("--quick", action="store_true", help="smaller sizes, for a smoke run")
    parser.add_argument("--only", action="append", default=[], help="run only bench_NAME (repeatable)")
    args = parser.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    names = sorted(m.name for m in pkgutil.iter_modules(benchmarks.__path__) if m.name.startswith("bench_"))
    if args.only:
        names = [n for n in names if n.removeprefix("bench_") in args.only or n in args.only]
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, {platform.platform()}")
    rows = []
    for name in names:
        print(f"running {name} ...", file=sys.stderr, flush=True)
        rows += [(name.removeprefix("bench_"), r) for r in importlib.import_module(f"benchmarks.{name}").run(args.quick)]
    width = max((len(r.name) for _, r in rows), default=10)
    print(f"\n{'benchmark':<12} {'measure':<{width}}  {'value':>24}  {'target':<18} met")
    for group, r in rows:
        met = {True: "yes", False: "NO", None: ""}[r.met]
        print(f"{group:<12} {r.name:<{width}}  {r.value:>24}  {r.target:<18} {met}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
