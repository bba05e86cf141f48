"""The output folder of a run: summary.json, timeline.csv, maps.npz and figures.

Written as the run goes so that nothing is lost when the process dies: summary.json is
written at the start (status ``running``) and replaced at the end, every minute's row is
appended to timeline.csv and flushed, and maps.npz is checkpointed every few minutes
(written to a temporary file and renamed, so a reader never sees half a file).
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from sim.episode import MinuteRecord
from sim.scenario import Scenario

#: timeline.csv columns, in order. Decision columns are empty when a planner is not used.
TIMELINE_COLUMNS = (
    "t_min",
    "burning_cells",
    "burned_cells",
    "resources_destroyed",
    "ring_radius_m",
    "belief_accuracy",
    "belief_accuracy_burning",
    "wind_from_deg",
    "wind_mps",
    "helicopters",
    "drones",
    "drops",
    "planned_drops",
    "surveillance_action",
    "surveillance_iterations",
    "surveillance_depth",
    "surveillance_time_s",
    "suppression_action",
    "suppression_iterations",
    "suppression_depth",
    "suppression_time_s",
    "dispatch_recommended",
    "dispatch_predicted_ring_m",
)

#: fire map codes in maps.npz
UNBURNED, BURNING, BURNED = 0, 1, 2


def write_json_atomic(path: Path, data: dict[str, Any]) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=_json_default) + "\n")
    os.replace(tmp, path)


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} to JSON")


class RunWriter:
    """Appends a run's outputs to ``out`` as the minutes go by."""

    def __init__(self, out: Path, scenario: Scenario, settings: dict[str, Any], every: int = 10):
        self.out = out
        self.scenario = scenario
        self.settings = settings
        self.every = every
        out.mkdir(parents=True, exist_ok=True)
        write_json_atomic(out / "summary.json", {**settings, "status": "running"})
        self._csv_file = (out / "timeline.csv").open("w", newline="")
        self._csv = csv.DictWriter(self._csv_file, TIMELINE_COLUMNS, extrasaction="ignore")
        self._csv.writeheader()
        self._stacks: dict[str, list[np.ndarray]] = {
            "fire": [],
            "belief": [],
            "uncertainty": [],
            "fuel": [],
            "belief_fuel": [],
        }
        self._drones: list[np.ndarray] = []
        self.last: MinuteRecord | None = None

    def __call__(self, record: MinuteRecord) -> None:
        self._csv.writerow({k: _cell(v) for k, v in record.metrics.items()})
        self._csv_file.flush()
        truth = record.truth
        fire = np.where(truth.burning, BURNING, np.where(truth.ignited, BURNED, UNBURNED))
        self._stacks["fire"].append(fire.astype(np.uint8))
        self._stacks["belief"].append(record.belief.burning.astype(np.uint8))
        self._stacks["uncertainty"].append(
            np.round(record.belief.uncertainty * 255).astype(np.uint8)
        )
        self._stacks["fuel"].append(truth.fuel.astype(np.int16))
        self._stacks["belief_fuel"].append(record.belief.fuel.astype(np.int16))
        drones = (
            np.full((2, 3), -1, dtype=np.int16)
            if record.drones is None
            else np.array(record.drones)
        )
        self._drones.append(drones.astype(np.int16))
        self.last = record
        if (record.t + 1) % self.every == 0:
            self.write_maps()

    def write_maps(self) -> None:
        if not self._drones:
            return
        arrays = {k: np.stack(v) for k, v in self._stacks.items()}
        tmp = self.out / "maps.tmp.npz"
        np.savez_compressed(
            tmp,
            **arrays,
            drones=np.stack(self._drones),
            resources=self.scenario.resources,
            elevation=self.scenario.elevation,
        )
        os.replace(tmp, self.out / "maps.npz")

    def finish(self, summary: dict[str, Any]) -> None:
        self._csv_file.close()
        self.write_maps()
        write_json_atomic(self.out / "summary.json", {**self.settings, **summary})

    def abort(self, reason: str) -> None:
        """Record an interrupted run: what was written stays, the summary says why."""
        if not self._csv_file.closed:
            self._csv_file.close()
        self.write_maps()
        minutes = 0 if self.last is None else self.last.t + 1
        write_json_atomic(
            self.out / "summary.json",
            {**self.settings, "status": "interrupted", "reason": reason, "minutes_done": minutes},
        )


def _cell(value: Any) -> Any:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, np.generic):
        return value.item()
    return value
