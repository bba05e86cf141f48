"""Action-space restriction (ASR) for the suppression planner, and the drop action ids.

The full action space is every drop type aimed at every cell (5 x 10,000 in the paper). An
action id is ``(row * cols + col) * n_types + kind``. The ASR methods admit aim cells:

1. the cells burning in the belief (cuts the space by 90-95 % on a grown fire);
2. the share ``(100 - Q) %`` of burning cells furthest from the fire origin, the fire's
   exterior and head (99 % or more); with ``widening`` w > 1 the same number of cells is
   drawn at random from the ``w (100 - Q) %`` furthest, so cells not quite furthest out
   (another fire region) can be suppressed too;
3. the cells of ASR 2 inside two arcs of ``arc_deg`` around the origin, one toward the
   highest-value area, one toward the fire head (the furthest burning cell), recomputed
   from each belief so they move with the fire; if none qualify, ASR 2's cells.

Every admitted cell carries all the scenario's drop types.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planners import constants
from sim.drops import Drop
from sim.scenario import Scenario

__all__ = ["ASRConfig", "action_ids", "admitted_cells", "decode"]

_PAPER = constants.PAPER["asr"]


@dataclass(frozen=True)
class ASRConfig:
    """ASR method (paper: 2), quantile Q (paper: 90), widening, arc width (paper: 60 deg);
    defaults from sim/data/planners.toml ``[asr]``."""

    method: int = _PAPER["method"]
    quantile: float = _PAPER["quantile"]
    widening: float = _PAPER["widening"]
    arc_deg: float = _PAPER["arc_deg"]

    def __post_init__(self) -> None:
        if self.method not in (1, 2, 3):
            raise ValueError(f"ASR method must be 1, 2 or 3, got {self.method}")
        if not 0.0 <= self.quantile < 100.0:
            raise ValueError(f"quantile must be in [0, 100), got {self.quantile}")
        if self.widening < 1.0:
            raise ValueError(f"widening must be >= 1, got {self.widening}")


def admitted_cells(
    burning: np.ndarray, scenario: Scenario, config: ASRConfig, rng: np.random.Generator
) -> np.ndarray:
    """(n, 2) aim cells admitted by the configured ASR method for a burning map."""
    cells = np.argwhere(burning)
    if config.method == 1 or len(cells) == 0:
        return cells
    origin = np.asarray(scenario.fire_origin)
    dist = np.hypot(*(cells - origin).T)
    order = np.argsort(-dist, kind="stable")
    keep = max(1, math.ceil(len(cells) * (100.0 - config.quantile) / 100.0))
    pool = order[: min(len(cells), max(keep, math.ceil(keep * config.widening)))]
    chosen = pool if len(pool) == keep else np.sort(rng.choice(pool, keep, replace=False))
    if config.method == 2:
        return cells[np.sort(chosen)]
    head = cells[order[0]]
    centres = [head]
    if scenario.areas:
        best = max(scenario.areas, key=lambda a: a.value)
        centres.append(np.asarray(best.centre))
    picked = cells[np.sort(chosen)]
    inside = np.zeros(len(picked), dtype=bool)
    for centre in centres:
        inside |= _within_arc(picked, origin, np.asarray(centre, float), config.arc_deg)
    return picked[inside] if inside.any() else picked


def _within_arc(
    cells: np.ndarray, origin: np.ndarray, toward: np.ndarray, arc_deg: float
) -> np.ndarray:
    """Cells seen from ``origin`` within arc_deg / 2 of the direction to ``toward``."""
    v = toward - origin
    if not np.any(v):
        return np.ones(len(cells), dtype=bool)
    rel = cells - origin
    ang = np.arctan2(rel[:, 0], rel[:, 1]) - math.atan2(v[0], v[1])
    ang = (ang + np.pi) % (2 * np.pi) - np.pi
    return np.abs(np.degrees(ang)) <= arc_deg / 2


def action_ids(cells: np.ndarray, scenario: Scenario) -> np.ndarray:
    """Every drop type at every cell: ids ``(row * cols + col) * n_types + kind``."""
    n_types = len(scenario.suppression.drops)
    flat = cells[:, 0].astype(np.int64) * scenario.cols + cells[:, 1]
    return (flat[:, None] * n_types + np.arange(n_types)[None]).ravel()


def decode(action: int, scenario: Scenario) -> Drop:
    n_types = len(scenario.suppression.drops)
    flat, kind = divmod(int(action), n_types)
    row, col = divmod(flat, scenario.cols)
    return Drop(row, col, kind)
