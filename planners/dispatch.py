"""Early dispatch (the paper's Algorithm 5): call a second S-70 when the fire will not hold.

Every ``sample_every_min`` minutes (d_T: when t mod d_T = 0) the planner records the ring
radius of the belief B_t (:func:`sim.metrics.ring_radius_m`), regresses the ring radius at
``target_t_min`` (the end of initial attack, t = 120) on that history and recommends
dispatch, once, when t is past ``time_threshold_min`` and the prediction exceeds
``ring_threshold_m``. The regressor is any callable ``(t, radius, t_target, rng) ->
predicted radius``; least squares on a line is the default (the paper's choice for Case 1),
and a learned model plugs in the same way.

The constants live in sim/data/planners.toml ``[dispatch]``. The paper gives no thresholds;
ours are derived from the unsuppressed ring distributions per spread class by
``python -m planners.experiments.rings`` (sim/data/dispatch-rings.toml, docs/results.md):
the ring threshold is the 95th percentile of an unsuppressed moderate fire's ring at
t = 120, so that, as in the paper, a moderate fire does not trigger dispatch and a fire one
helicopter is losing faster than an unattacked moderate fire does; the time threshold is
the minute from which the linear prediction of the unsuppressed ring is within 10 % of the
final ring in 90 % of runs (the paper: "stabilizes to within 10 % ... around 20 minutes").
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from planners import constants
from sim.episode import View
from sim.metrics import ring_radius_m

__all__ = ["DispatchConfig", "EarlyDispatch", "Regressor", "linear_regression"]

#: (t_min, ring radius m, target minute, rng) -> predicted ring radius m at the target
Regressor = Callable[[np.ndarray, np.ndarray, float, np.random.Generator], float]


def linear_regression(
    t: np.ndarray, radius: np.ndarray, t_target: float, rng: np.random.Generator
) -> float:
    """Least-squares line through the ring history, evaluated at ``t_target``."""
    if len(t) < 2 or np.ptp(t) == 0:
        return float(radius[-1]) if len(radius) else 0.0
    slope, intercept = np.polyfit(t.astype(float), radius.astype(float), 1)
    return float(slope * t_target + intercept)


_PAPER = constants.PAPER["dispatch"]


@dataclass(frozen=True)
class DispatchConfig:
    """Algorithm 5's constants; defaults from sim/data/planners.toml ``[dispatch]``."""

    time_threshold_min: float = _PAPER["time_threshold_min"]
    ring_threshold_m: float = _PAPER["ring_threshold_m"]
    target_t_min: float = _PAPER["target_t_min"]
    min_points: int = _PAPER["min_points"]
    sample_every_min: int = _PAPER["sample_every_min"]


class EarlyDispatch:
    """``decide(view) -> (dispatch?, info)``; recommends at most once per episode (until
    ``view.dispatch_t`` is set); a minute decided again replaces its sample of R."""

    def __init__(
        self,
        config: DispatchConfig,
        rng: np.random.Generator,
        regressor: Regressor = linear_regression,
    ) -> None:
        self.config = config
        self.rng = rng
        self.regressor = regressor
        self.history: list[tuple[int, float]] = []  # R: (t, ring radius m of B_t)

    def predict(self, history: Sequence[tuple[int, float]]) -> float:
        t = np.array([h[0] for h in history], dtype=float)
        r = np.array([h[1] for h in history], dtype=float)
        return self.regressor(t, r, self.config.target_t_min, self.rng)

    def decide(self, view: View) -> tuple[bool, dict[str, Any]]:
        cfg = self.config
        if view.t % cfg.sample_every_min != 0:
            return False, {}
        sc = view.scenario
        radius = ring_radius_m(view.belief.burning, sc.fire_origin, sc.cell_m)
        if self.history and self.history[-1][0] == view.t:
            self.history.pop()
        self.history.append((view.t, radius))
        if len(self.history) < cfg.min_points:
            return False, {}
        predicted = self.predict(self.history)
        fire = (
            view.dispatch_t is None
            and view.t > cfg.time_threshold_min
            and predicted > cfg.ring_threshold_m
        )
        info = {"dispatch_predicted_ring_m": round(predicted, 3), "dispatch_recommended": fire}
        return fire, info
