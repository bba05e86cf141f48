"""Planner speed inside real episodes, against an older commit measured in the same run.

``planner_speed_vs_reference``: the reference commit (:data:`REFERENCE`, the code of issue
11's measurements) is exported with ``git archive`` into a temporary folder; then rounds
alternate (reference, ours; ours, reference; ...), each running
``benchmarks/decision_times.py`` in a fresh process on that tree: joint Case 1 rapid
episodes (uncertainty + LDM, 1000 iterations, no time limit), seeds 2 and 3, the first 60
minutes, after a warm-up episode that compiles the kernels (compilation excluded). A
round's figure is the mean of ``surveillance_time_s`` (and of ``suppression_time_s``) over
its decisions, as timeline.csv records them; the speed-up is the reference's over ours,
per round, and the headline is the median over rounds (``planner_speed_vs_reference`` for
surveillance, ``suppression_speed_vs_reference`` for suppression, one run for both).
Alternating rounds in one run keeps the shared machine's load (2 cores, other jobs) out of
the ratio as far as possible.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from io import BytesIO
from pathlib import Path

from benchmarks._common import Result

REFERENCE = "20f39de"
ROOT = Path(__file__).resolve().parent.parent
SCRIPT = Path(__file__).resolve().parent / "decision_times.py"
GOALS = {"surveillance_time_s": 4.0, "suppression_time_s": 2.5}


def export(commit: str, into: Path) -> Path:
    """The tree of ``commit`` (git archive) under ``into``."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", "--format=tar", commit],
        check=True, capture_output=True,
    ).stdout
    with tarfile.open(fileobj=BytesIO(archive)) as tar:
        tar.extractall(into, filter="data")
    return into


def decision_times(tree: Path, minutes: int, seeds: list[int]) -> dict[str, list[float]]:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    done = subprocess.run(
        [sys.executable, str(SCRIPT), str(minutes), *map(str, seeds)],
        cwd=tree, env=env, check=True, capture_output=True, text=True,
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def run(quick: bool = False) -> list[Result]:
    rounds, minutes, seeds = (1, 30, [2]) if quick else (2, 60, [2, 3])
    per_round: dict[str, list[tuple[float, float]]] = {k: [] for k in GOALS}
    counts = dict.fromkeys(GOALS, 0)
    with tempfile.TemporaryDirectory(prefix="wildfire-reference-") as tmp:
        reference = export(REFERENCE, Path(tmp))
        for r in range(rounds):
            order = (reference, ROOT) if r % 2 == 0 else (ROOT, reference)
            measured = {tree: decision_times(tree, minutes, seeds) for tree in order}
            for key in GOALS:
                ref, ours = measured[reference][key], measured[ROOT][key]
                per_round[key].append((statistics.mean(ref), statistics.mean(ours)))
                counts[key] += len(ours)
    ratios = {k: [ref / ours for ref, ours in v] for k, v in per_round.items()}
    extra: dict[str, object] = {
        "reference_commit": REFERENCE,
        "case": 1, "spread": "rapid", "seeds": seeds, "minutes": minutes, "rounds": rounds,
        "iterations": 1000,
    }
    for key, goal in GOALS.items():
        planner = key.split("_")[0]
        extra[f"{planner}_ratio"] = statistics.median(ratios[key])
        extra[f"{planner}_goal_ratio"] = goal
        extra[f"{planner}_mean_s"] = statistics.median(o for _, o in per_round[key])
        extra[f"{planner}_reference_mean_s"] = statistics.median(r for r, _ in per_round[key])
        extra[f"{planner}_decisions"] = counts[key]
    s, p = extra["surveillance_ratio"], extra["suppression_ratio"]
    extra["note"] = (
        f"in-episode decisions, Case 1 rapid seeds {seeds}, first {minutes} min: surveillance "
        f"{extra['surveillance_reference_mean_s']:.4f} -> {extra['surveillance_mean_s']:.4f} s "
        f"({s:.2f}x, goal 4x), suppression {extra['suppression_reference_mean_s']:.4f} -> "
        f"{extra['suppression_mean_s']:.4f} s ({p:.2f}x, goal 2.5x), against {REFERENCE} "
        f"in alternating rounds of one run"
    )
    return [
        Result("planner_speed_vs_reference", "ratio", ratios["surveillance_time_s"],
               goal=GOALS["surveillance_time_s"], extra=extra),
        Result("suppression_speed_vs_reference", "ratio", ratios["suppression_time_s"],
               goal=GOALS["suppression_time_s"], extra=extra),
    ]
