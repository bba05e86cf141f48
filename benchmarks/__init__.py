"""Benchmarks: ``python -m benchmarks [name ...]`` (``make bench``).

Each ``bench_<name>.py`` module here has ``run(quick: bool) -> list[Result]``; results are
written to ``benchmarks/results/<result.name>.json`` in the schema of shared/interfaces.md
and summarised in docs/performance.md by :mod:`benchmarks.table`, generated from those files.
"""
