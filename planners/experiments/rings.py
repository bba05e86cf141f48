"""The unsuppressed ring distributions per spread class, and the early-dispatch thresholds.

``python -m planners.experiments.rings [--runs N] [--case C] [--out FILE]`` lets ``N`` Case
``C`` fires burn unattacked for the whole horizon at each spread class (the scenario's own
fuel and wind draws, seeds 0..N-1, no early stop at the grid edge) and records the ring
radius (:func:`sim.metrics.ring_radius_m`) every ``d_T`` minutes, as Algorithm 5 samples it.
It writes (default sim/data/dispatch-rings.toml):

- per spread: percentiles of the ring radius at the horizon, and ``settle_min``, the first
  minute T from which the linear prediction (the planners' own regressor on the samples up
  to T) is within 10 % of the final ring in 90 % of runs, at every later sample;
- the derived thresholds: ``ring_threshold_m`` = the 95th percentile of the moderate ring
  at the horizon (a moderate fire, even unattacked, stays under it, so as in the paper it
  does not trigger dispatch), ``time_threshold_min`` = the largest ``settle_min`` of the
  spreads that exceed the ring threshold (from then on their predictions can be trusted).

sim/data/planners.toml ``[dispatch]`` carries these two values; a test checks they agree.
The run is deterministic (seeded) and takes a few seconds.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from planners.dispatch import DispatchConfig, linear_regression
from sim.metrics import ring_radius_m
from sim.rng import generator
from sim.scenario import SPREADS, load_case
from sim.world import World

__all__ = ["derive", "ring_series", "settle_minute", "write_toml"]

PERCENTILES = (5, 25, 50, 75, 95)
TOLERANCE = 0.10  # the paper: the prediction "stabilizes to within 10 % of the final outcome"
SHARE = 0.90  # ... in this share of runs


def ring_series(case: int, spread: str, runs: int, every: int) -> tuple[np.ndarray, np.ndarray]:
    """(minutes, rings (runs, len(minutes))): unsuppressed ring radius every ``every`` min."""
    scenario = load_case(case, spread)
    horizon = scenario.timeline.minutes
    minutes = np.arange(0, horizon + 1, every)
    rings = np.zeros((runs, len(minutes)))
    for run in range(runs):
        world = World.create(scenario, run)
        rng = generator(scenario.key, run, "fire")
        state = world.ignition()
        for t in range(horizon + 1):
            if t % every == 0:
                rings[run, t // every] = ring_radius_m(
                    state.burning, scenario.fire_origin, scenario.cell_m
                )
            if t < horizon:
                state = world.model.step(state, t, rng)
    return minutes, rings


def settle_minute(minutes: np.ndarray, rings: np.ndarray, min_points: int) -> int | None:
    """The first sample minute from which the prediction of the final ring stays within
    ``TOLERANCE`` of it in ``SHARE`` of runs (None if it never does)."""
    horizon = float(minutes[-1])
    rng = np.random.default_rng(0)  # the linear regressor draws nothing
    ok = np.zeros((rings.shape[0], len(minutes)), dtype=bool)
    for run, ring in enumerate(rings):
        final = ring[-1]
        for k in range(min_points - 1, len(minutes)):
            pred = linear_regression(minutes[: k + 1], ring[: k + 1], horizon, rng)
            ok[run, k] = final > 0 and abs(pred - final) <= TOLERANCE * final
    good = ok.mean(axis=0) >= SHARE
    for k in range(len(minutes)):
        if good[k:].all() and k >= min_points - 1:
            return int(minutes[k])
    return None


def derive(case: int, runs: int, spreads: Sequence[str] = SPREADS) -> dict[str, object]:
    """The distributions and the thresholds (see the module docstring)."""
    cfg = DispatchConfig()
    out: dict[str, object] = {"case": case, "runs": runs, "sample_every_min": cfg.sample_every_min}
    per: dict[str, dict[str, object]] = {}
    for spread in spreads:
        minutes, rings = ring_series(case, spread, runs, cfg.sample_every_min)
        final = rings[:, -1]
        per[spread] = {
            "ring_at_horizon_mean_m": round(float(final.mean()), 2),
            **{f"ring_at_horizon_p{p}_m": round(float(np.percentile(final, p)), 2)
               for p in PERCENTILES},
            "settle_min": settle_minute(minutes, rings, cfg.min_points),
        }
    ring = float(per["moderate"]["ring_at_horizon_p95_m"])  # type: ignore[arg-type]
    faster = [s for s in spreads if float(per[s]["ring_at_horizon_p50_m"]) > ring]  # type: ignore[arg-type]
    settles = [per[s]["settle_min"] for s in faster if per[s]["settle_min"] is not None]
    out["ring_threshold_m"] = math.ceil(ring)
    out["time_threshold_min"] = int(max(settles)) if settles else None  # type: ignore[arg-type]
    out["spreads"] = per
    return out


def write_toml(result: dict[str, object], path: Path) -> None:
    lines = [
        "# Written by `python -m planners.experiments.rings`: do not edit by hand.",
        "# Unsuppressed ring radius (m) at the horizon per spread class, and the early-dispatch",
        "# thresholds derived from them (copied into sim/data/planners.toml [dispatch]).",
        f"case = {result['case']}",
        f"runs = {result['runs']}",
        f"sample_every_min = {result['sample_every_min']}",
        f"ring_threshold_m = {result['ring_threshold_m']}",
        f"time_threshold_min = {result['time_threshold_min']}",
    ]
    for spread, values in result["spreads"].items():  # type: ignore[attr-defined]
        lines += ["", f"[spreads.{spread}]"]
        for key, value in values.items():
            lines.append(f"{key} = {'nan' if value is None else value}")
    path.write_text("\n".join(lines) + "\n")


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=100)
    p.add_argument("--case", type=int, default=1)
    p.add_argument("--out", type=Path, default=Path("sim/data/dispatch-rings.toml"))
    args = p.parse_args(argv)
    result = derive(args.case, args.runs)
    write_toml(result, args.out)
    print(f"ring_threshold_m = {result['ring_threshold_m']}, "
          f"time_threshold_min = {result['time_threshold_min']} -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
