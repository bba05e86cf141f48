"""Early dispatch (the paper's Algorithm 5): call a second S-70 when the fire will not hold.

At every drop minute the runner records the belief's ring radius (``View.ring_history``).
A regression over that history predicts the ring radius at ``target_t_min`` (the end of
initial attack, t = 120); when the minute is past ``time_threshold_min`` and the prediction
exceeds ``ring_threshold_m`` the planner recommends dispatch, once. The regressor is any
callable ``(t, radius, t_target, rng) -> predicted radius``; least squares on a line is the
default (the paper's choice for Case 1), and a learned model plugs in the same way.

The thresholds are ours: the paper gives none. Unsuppressed Case 1 fires reach about 40 m
(moderate) and 60 m (rapid) at t = 120 while a contained fire stays under about 20 m, and
the linear prediction settles within 10 % around t = 20-40 min (the paper's Fig. 14), so
30 m after minute 25 separates fires one helicopter is losing early enough for the second
(on station 10 min after the call) to matter.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from sim.episode import View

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


@dataclass(frozen=True)
class DispatchConfig:
    time_threshold_min: float = 25.0
    ring_threshold_m: float = 30.0
    target_t_min: float = 120.0
    min_points: int = 3


class EarlyDispatch:
    """``decide(view) -> (dispatch?, info)``; recommends at most once per episode."""

    def __init__(
        self,
        config: DispatchConfig,
        rng: np.random.Generator,
        regressor: Regressor = linear_regression,
    ) -> None:
        self.config = config
        self.rng = rng
        self.regressor = regressor
        self.dispatched_t: int | None = None

    def predict(self, history: tuple[tuple[int, float], ...]) -> float:
        t = np.array([h[0] for h in history], dtype=float)
        r = np.array([h[1] for h in history], dtype=float)
        return self.regressor(t, r, self.config.target_t_min, self.rng)

    def decide(self, view: View) -> tuple[bool, dict[str, Any]]:
        history = view.ring_history
        if not history or history[-1][0] != view.t:  # not a drop minute
            return False, {}
        if len(history) < self.config.min_points:
            return False, {}
        predicted = self.predict(history)
        cfg = self.config
        fire = (
            self.dispatched_t is None
            and view.t > cfg.time_threshold_min
            and predicted > cfg.ring_threshold_m
        )
        if fire:
            self.dispatched_t = view.t
        info = {"dispatch_predicted_ring_m": round(predicted, 3), "dispatch_recommended": fire}
        return fire, info
