"""Planner benchmarks: cold decisions at states from real episodes, and a joint episode.

- ``surveillance_decision`` and ``suppression_decision``: one 1000-iteration decision
  (surveillance at depth 3; suppression LDM at depth 2, RO 10, ASR 2, Q 90; no time limit)
  at each state of tests/planners/data/golden_decisions.npz: beliefs, uncertainty maps,
  drone cells and drop minutes recorded in real joint episodes of all four cases (see
  tests/planners/golden.py). One planner per recorded episode decides at its states in the
  episode's order, each state once, so every decision is timed cold as the first decision
  of a minute is in an episode (no cache warmed at those drone cells or that belief); the
  kernels are compiled before, by planners then discarded. The headline is the median over
  the states; the figure per state is an extra field.
- ``episode_joint``: one full 120-minute joint episode (Case 1 rapid, seed 2, uncertainty
  surveillance + LDM, 1000 iterations, no time limit) after a warm-up episode: the wall
  time, and every decision's time as timeline.csv records it.
"""

from __future__ import annotations

import resource
import statistics
import time
from typing import Any

import numpy as np

from benchmarks._common import Result
from planners import make_controller
from planners.mcts import MCTSConfig
from planners.suppression import SuppressionConfig, SuppressionPlanner
from planners.surveillance import SurveillanceConfig, SurveillancePlanner
from sim.episode import View, run_episode
from sim.scenario import load_case
from sim.world import World
from tests.planners.golden import GoldenState, load


def _cold(kind: str, reward: str) -> tuple[list[float], dict[str, float]]:
    """One decision per recorded state, by one planner per episode in the episode's order:
    the first decision at each state's drone cells and belief, as an episode makes it."""
    states = [s for s in load() if s.kind == kind]
    planners: dict[tuple, Any] = {}
    jobs = []
    for s in states:
        key = (s.case, s.spread, s.seed)
        if key not in planners:
            planners[key] = _planner(kind, s, reward)
        jobs.append((s, planners[key], World.create(s.scenario(), s.seed).model.frozen(s.t)))
    _decide(kind, *jobs[0])  # compile
    for key in planners:  # fresh caches after the warm-up
        s = next(x for x in states if (x.case, x.spread, x.seed) == key)
        planners[key] = _planner(kind, s, reward)
    samples, per_state = [], {}
    for s, _, model in jobs:
        planner = planners[(s.case, s.spread, s.seed)]
        start = time.perf_counter()
        _decide(kind, s, planner, model)
        elapsed = time.perf_counter() - start
        samples.append(elapsed)
        per_state[f"case{s.case}_{s.spread}_seed{s.seed}_t{s.t}_s"] = elapsed
    return samples, per_state


def _planner(kind: str, state: GoldenState, reward: str) -> Any:
    sc = state.scenario()
    rng = np.random.default_rng(state.planner_seed)
    if kind == "surveillance":
        cfg = SurveillanceConfig(reward=reward, mcts=MCTSConfig(1000, None, 3))
        return SurveillancePlanner(sc, cfg, rng)
    return SuppressionPlanner(sc, SuppressionConfig(reward=reward, mcts=MCTSConfig(1000, None, 2)),
                              rng)


def _decide(kind: str, state: GoldenState, planner: Any, model: Any) -> None:
    if kind == "surveillance":
        assert state.drones is not None
        planner.plan(state.belief(), state.drones, model, state.t)
        return
    view = View(t=state.t, scenario=planner.scenario, belief=state.belief(),
                drones=state.drones, model=model, helicopters=state.n_drops,
                next_drop_t=state.next_drop_t, ring_history=(), pending_drops=())
    planner.plan(view, state.n_drops)


def _episode(quick: bool) -> Result:
    sc = load_case(1, "rapid")
    run_episode(sc, 1, make_controller(sc, 1, iterations=50, time_limit_s=0), minutes=25)
    minutes = 30 if quick else 120
    start = time.perf_counter()
    result = run_episode(sc, 2, make_controller(sc, 2, iterations=1000, time_limit_s=0),
                         minutes=minutes)
    wall = time.perf_counter() - start
    times = {k: [float(r[k]) for r in result.timeline if k in r]
             for k in ("surveillance_time_s", "suppression_time_s")}
    surv, supp = times["surveillance_time_s"], times["suppression_time_s"]
    extra = {
        "case": 1, "spread": "rapid", "seed": 2, "iterations": 1000,
        "minutes": int(result.summary["minutes"]), "status": result.summary["status"],
        "surveillance_decisions": len(surv), "suppression_decisions": len(supp),
        "surveillance_mean_s": statistics.mean(surv) if surv else None,
        "suppression_mean_s": statistics.mean(supp) if supp else None,
        "surveillance_time_s": surv, "suppression_time_s": supp,
        "max_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }
    extra["note"] = (
        f"{extra['minutes']} min, {len(surv)} surveillance decisions (mean "
        f"{extra['surveillance_mean_s']:.4f} s), {len(supp)} suppression decisions (mean "
        f"{extra['suppression_mean_s']:.4f} s); peak memory {extra['max_rss_mb']:.0f} MB; "
        "every decision's time in the JSON"
    )
    return Result("episode_joint", "s", [wall], goal=None, extra=extra)


def _summary(name: str, goal: float, samples: list[float], per_state: dict) -> Result:
    kind = name.split("_")[0]
    ts = [s.t for s in load() if s.kind == kind]
    note = (f"cold 1000-iteration decisions at {len(samples)} states from real joint episodes "
            f"(cases 1-4, t = {min(ts)}-{max(ts)} min): {min(samples):.4f}-{max(samples):.4f} s, "
            f"{1000 / statistics.median(samples):.0f} iterations/s at the median")
    return Result(name, "s", samples, goal=goal, extra={**per_state, "note": note})


def run(quick: bool = False) -> list[Result]:
    surv, surv_states = _cold("surveillance", "uncertainty")
    supp, supp_states = _cold("suppression", "ldm")
    return [
        _summary("surveillance_decision", 0.1, surv, surv_states),
        _summary("suppression_decision", 0.5, supp, supp_states),
        _episode(quick),
    ]
