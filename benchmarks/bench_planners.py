"""Planner benchmarks: one surveillance decision and one suppression decision.

Each is timed on the belief of an unsuppressed Case 1 moderate fire at t = 0, 60 and
120 min (the uncertainty map grown minute by minute over the fire, no observations), with
the paper's budgets: surveillance 1000 iterations at depth 3, suppression (LDM) 1000
iterations at depth 2 with RO = 10, ASR 2, Q 90, no time limit. The headline figure is the
median over all three times and repeats; per-time medians and iterations per second go in
the extra fields. Goals from the issue: 0.1 s and 0.5 s; the paper's caps were 30 s
(60-800 iterations) and 120 s.
"""

from __future__ import annotations

import statistics

import numpy as np

from benchmarks._common import Result, repeat
from planners.mcts import MCTSConfig
from planners.suppression import SuppressionConfig, SuppressionPlanner
from planners.surveillance import SurveillanceConfig, SurveillancePlanner
from sim.belief import Belief, grow_uncertainty
from sim.episode import View
from sim.scenario import load_case
from sim.world import World

TIMES = (0, 60, 120)
DRONES = ((3, 3, 3), (6, 6, 3))


def _beliefs() -> tuple[World, dict[int, Belief]]:
    scenario = load_case(1, "moderate")
    world = World.create(scenario, seed=0)
    rng = np.random.default_rng(0)
    state = world.ignition()
    u = np.zeros(scenario.shape)
    nothing = np.zeros(scenario.shape, dtype=bool)
    out = {}
    for t in range(max(TIMES) + 1):
        if t in TIMES:
            out[t] = Belief(state.burning.copy(), state.fuel.copy(), u.copy())
        u = grow_uncertainty(u, state.burning, nothing, scenario)
        if t < scenario.timeline.minutes - 1:
            state = world.model.step(state, t, rng)
    return world, out


def _result(name: str, goal: float, timed: dict[int, tuple[list[float], int]]) -> Result:
    samples = [s for runs, _ in timed.values() for s in runs]
    extra = {}
    for t, (runs, iterations) in timed.items():
        median = statistics.median(runs)
        extra[f"t{t}_median_s"] = median
        extra[f"t{t}_iterations_per_s"] = iterations / median
    return Result(name, "s", samples, goal=goal, extra=extra)


def run(quick: bool = False) -> list[Result]:
    runs = 2 if quick else 7
    world, beliefs = _beliefs()
    scenario = world.scenario
    surveillance = SurveillancePlanner(
        scenario,
        SurveillanceConfig(mcts=MCTSConfig(iterations=1000, time_limit_s=None, depth=3)),
        np.random.default_rng(0),
    )
    suppression = SuppressionPlanner(
        scenario,
        SuppressionConfig(mcts=MCTSConfig(iterations=1000, time_limit_s=None, depth=2)),
        np.random.default_rng(0),
    )
    surv: dict[int, tuple[list[float], int]] = {}
    supp: dict[int, tuple[list[float], int]] = {}
    for t, belief in beliefs.items():
        model = world.model.frozen(t)

        def survey(belief: Belief = belief, model=model, t: int = t) -> None:
            surveillance.plan(belief, DRONES, model, t)

        view = View(t=t, scenario=scenario, belief=belief, drones=DRONES, model=model,
                    helicopters=1, next_drop_t=t + 1, ring_history=(), pending_drops=())

        def suppress(view: View = view) -> None:
            suppression.plan(view, 1)

        survey()  # warm the compiled kernels and the caches
        surv[t] = (repeat(survey, runs), 1000)
        suppress()
        supp[t] = (repeat(suppress, runs), 1000)
    return [
        _result("surveillance_decision", 0.1, surv),
        _result("suppression_decision", 0.5, supp),
    ]
