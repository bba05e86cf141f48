from __future__ import annotations

import numpy as np

from planners.experiments.sweepdata import SweepData
from planners.experiments.tables import (
    bold_methods,
    dispatch_table,
    format_cell,
    metric_table,
    write_tables,
)

rng = np.random.default_rng(7)
BASELINES = ("firefighting", "immediate")


def test_bold_only_when_beating_both_baselines() -> None:
    samples = {
        "firefighting": rng.normal(600, 50, 20),
        "immediate": rng.normal(1200, 50, 20),
        "ldm": rng.normal(120, 50, 20),  # beats both
        "gdm": rng.normal(900, 50, 20),  # beats immediate only
    }
    assert bold_methods(samples, BASELINES) == {"ldm"}


def test_not_bold_when_the_difference_is_not_significant() -> None:
    samples = {
        "firefighting": rng.normal(600, 300, 5),
        "immediate": rng.normal(610, 300, 5),
        "ldm": rng.normal(550, 300, 5),
    }
    assert bold_methods(samples, BASELINES) == set()


def test_higher_is_better_flips_the_direction() -> None:
    samples = {"myopic": rng.normal(0.6, 0.01, 10), "uncertainty": rng.normal(0.8, 0.01, 10)}
    assert bold_methods(samples, ("myopic",), lower_is_better=False) == {"uncertainty"}
    assert bold_methods(samples, ("myopic",), lower_is_better=True) == set()


def test_baselines_are_never_bold_and_no_baseline_means_no_bold() -> None:
    samples = {"firefighting": rng.normal(1, 0.1, 10), "ldm": rng.normal(5, 0.1, 10)}
    assert bold_methods(samples, ("firefighting",)) == set()
    assert bold_methods({"ldm": samples["ldm"]}, BASELINES) == set()


def test_cell_format() -> None:
    assert format_cell([1.0, 3.0]) == "2.00 ± 12.71"
    assert format_cell([1.0, 3.0], bold=True) == "**2.00 ± 12.71**"
    assert format_cell([2.0]) == "2.00"
    assert format_cell([]) == "—"


def _row(method: str, spread: str, run: int, value: float) -> dict[str, str]:
    return {
        "episode_id": f"suppression/case1/{spread}/{method}/run{run}",
        "case": "1",
        "spread": spread,
        "method": method,
        "run": str(run),
        "resources_destroyed": repr(value),
        "horizon_min": "120",
    }


def test_table_layout_and_bold_in_the_papers_shape() -> None:
    means = {"firefighting": 600, "immediate": 1200, "ldm": 120, "gdm": 650}
    rows = [
        _row(m, s, r, float(v + rng.normal(0, 30)))
        for m, v in means.items()
        for s in ("moderate", "rapid")
        for r in range(20)
    ]
    table = metric_table(SweepData("suppression", rows), "resources_destroyed", True)
    lines = table.splitlines()
    assert lines[0] == "| Case | Method | Moderate Fire Spread | Rapid Fire Spread |"
    labels = [line.split(" | ")[1] for line in lines[2:]]
    assert labels == [
        "*Baselines*",
        "Firefighting Technique",
        "Immediate Suppression",
        "*Our Methods*",
        "Localized Destruction Minimization",
        "Global Destruction Minimization",
    ]
    ldm, gdm = lines[6], lines[7]
    assert ldm.count("**") == 4  # bold at both spreads
    assert "**" not in gdm


def test_dispatch_table_counts_calls_and_their_mean_minute() -> None:
    rows = [
        {**_row("ldm-ed", "rapid", r, 10.0), "early_dispatch": "true", "early_dispatch_t_min": t}
        for r, t in enumerate(["30", "", "40"])
    ]
    table = dispatch_table(SweepData("dispatch", rows))
    assert table.splitlines()[-1].endswith("| 2/3, t = 35 min |")


def test_surveillance_caption_says_accuracy_is_the_episodes_mean(tmp_path) -> None:
    rows = [
        {
            **_row(m, "moderate", r, 0.0),
            "episode_id": f"surveillance/case1/moderate/{m}/run{r}",
            "belief_accuracy_burning": repr(float(0.8 + rng.normal(0, 0.01))),
            "belief_accuracy": repr(float(0.99 + rng.normal(0, 0.001))),
            "iterations": "1000",
            "time_limit_s": "",
            "early_dispatch": "false",
        }
        for m in ("uncertainty", "myopic")
        for r in range(3)
    ]
    text = write_tables(SweepData("surveillance", rows), tmp_path).read_text()
    assert "averaged over the episode's minutes" in text
    assert "at the end of the episode" not in text
