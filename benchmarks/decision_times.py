"""In-episode decision times of one code tree, printed as JSON (run as a script).

``python benchmarks/decision_times.py MINUTES SEED [SEED ...]`` with the tree to measure
first on ``PYTHONPATH``: joint episodes of Case 1 rapid (uncertainty surveillance + LDM,
1000 iterations, no time limit) for the first MINUTES minutes, after a short warm-up episode
that compiles the numba kernels. Prints ``{"surveillance_time_s": [...],
"suppression_time_s": [...], "wall_s": [...]}``: every decision's time as timeline.csv
records it. It uses only the API that commit 20f39de already had, so the same script times
the reference tree and this one (benchmarks/bench_planner_speed.py).
"""

from __future__ import annotations

import json
import sys
import time


def main(argv: list[str]) -> None:
    from planners import make_controller
    from sim.episode import run_episode
    from sim.scenario import load_case

    minutes, seeds = int(argv[0]), [int(s) for s in argv[1:]]
    sc = load_case(1, "rapid")
    run_episode(sc, 1, make_controller(sc, 1, iterations=50, time_limit_s=0), minutes=25)
    out: dict[str, list[float]] = {"surveillance_time_s": [], "suppression_time_s": [],
                                   "wall_s": []}
    for seed in seeds:
        start = time.perf_counter()
        controller = make_controller(sc, seed, iterations=1000, time_limit_s=0)
        result = run_episode(sc, seed, controller, minutes=minutes)
        out["wall_s"].append(time.perf_counter() - start)
        for row in result.timeline:
            for key in ("surveillance_time_s", "suppression_time_s"):
                if key in row:
                    out[key].append(float(row[key]))
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1:])
