"""tables.md and the figures of a sweep folder, from its saved files alone.

The modules point one way: :mod:`~planners.experiments.sweepdata` reads the folder,
:mod:`~planners.experiments.tables` and :mod:`~planners.experiments.figures` render it, and
this module, above both, writes them.
"""

from __future__ import annotations

from pathlib import Path

from planners.experiments.figures import write_figures
from planners.experiments.paper import beside_the_paper
from planners.experiments.sweepdata import SweepData, load
from planners.experiments.tables import write_tables

__all__ = ["SweepData", "load", "write_report"]  # SweepData, load: re-exported for old imports


def write_report(folder: Path, experiment: str) -> list[Path]:
    """tables.md and the experiment's PNG figures in ``folder``; returns the paths written."""
    data = load(folder, experiment)
    if not data.rows:
        return []
    beside = beside_the_paper(data)
    appendix = [] if beside is None else [("Beside the paper (its means, 95 % CI, bold)", beside)]
    return [write_tables(data, Path(folder), appendix), *write_figures(data, Path(folder))]
