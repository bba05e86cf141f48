"""Run the benchmarks: ``python -m benchmarks [--quick] [name ...]``."""

from __future__ import annotations

import argparse
import importlib
import pkgutil

import benchmarks
from benchmarks import table
from benchmarks._common import write


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks")
    parser.add_argument("names", nargs="*", help="bench_<name> modules to run (default: all)")
    parser.add_argument("--quick", action="store_true", help="fewer runs, for a smoke test")
    args = parser.parse_args()
    modules = sorted(
        m.name[len("bench_") :]
        for m in pkgutil.iter_modules(benchmarks.__path__)
        if m.name.startswith("bench_")
    )
    for name in args.names or modules:
        module = importlib.import_module(f"benchmarks.bench_{name}")
        for result in module.run(quick=args.quick):
            path = write(result)
            goal = f" (goal {result.goal:g})" if result.goal is not None else ""
            print(f"{result.name}: median {result.median:.6g} {result.unit}{goal} -> {path.name}")
    table.update()  # docs/performance.md's table from every result file


if __name__ == "__main__":
    main()
