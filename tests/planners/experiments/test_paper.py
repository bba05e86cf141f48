from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from planners.experiments.paper import beside_the_paper, paper_cells
from planners.experiments.sweepdata import SweepData
from tests.planners.experiments.test_tables import _row

PAPER = (
    Path(__file__).resolve().parents[3].parent / "shared/paper/hierarchical-wildfire-teaming.tex"
)
LABELS = {
    "Firefighting Technique": "firefighting",
    "Immediate Suppression": "immediate",
    "Localized Destruction Minimization": "ldm",
    "Global Destruction Minimization": "gdm",
}
SPREADS = ("moderate", "rapid", "ultrarapid")
CELL = re.compile(r"(\\textbf\{)?\s*([\d.]+)\s*\$\\pm\$\s*([\d.]+)")


def _tex_cells(tex: str, caption: str) -> dict[tuple[int, str, str], tuple[float, float, bool]]:
    """The cells of the paper's table with ``caption``, read from its LaTeX rows: a case's
    block starts at its firefighting row (Table 4 names the case on the block's second row)."""
    body = tex[tex.index(caption) : tex.index(r"\end{tabular}", tex.index(caption))]
    out, case = {}, 0
    for line in body.splitlines():
        cols = [c.strip() for c in line.split("&")]
        label = next((c for c in cols[:2] if c in LABELS), None)
        if label is None:
            continue
        case += LABELS[label] == "firefighting"
        cells = cols[cols.index(label) + 1 :]
        for spread, cell in zip(SPREADS, cells, strict=True):
            bold, mean, ci = CELL.search(cell).groups()
            out[(case, spread, LABELS[label])] = (float(mean), float(ci), bold is not None)
    return out


@pytest.mark.skipif(not PAPER.exists(), reason="the paper's source is beside the project only")
@pytest.mark.parametrize(
    ("experiment", "caption", "cells"),
    [
        ("suppression", "Suppression Performance (Final Destruction), Case 1", 12),
        ("joint", "Joint Surveillance-Suppression Performance", 48),
    ],
)
def test_the_published_tables_are_transcribed_as_the_paper_prints_them(
    experiment, caption, cells
) -> None:
    tex = _tex_cells(PAPER.read_text(), caption)
    ours = {k: tuple(v) for k, v in paper_cells(experiment).items()}
    assert len(ours) == cells
    assert ours == tex


def _sweep(means: dict[str, float], runs: int = 20) -> SweepData:
    rng = np.random.default_rng(3)
    rows = [
        {**_row(m, "moderate", r, float(v + rng.normal(0, 20))), "episode_id": f"joint/{m}/{r}"}
        for m, v in means.items()
        for r in range(runs)
    ]
    return SweepData("joint", rows)


def test_ours_beside_the_papers_cells_counts_where_significance_agrees() -> None:
    # Case 1 moderate in the paper: GDM bold, LDM not
    table = beside_the_paper(_sweep({"firefighting": 600, "immediate": 1200, "ldm": 100,
                                     "gdm": 100}))  # fmt: skip
    lines = table.splitlines()
    assert lines[0] == "| Case | Method | Moderate: ours | paper |"
    ldm = next(line for line in lines if "| Localized" in line)
    gdm = next(line for line in lines if "| Global" in line)
    assert ldm.count("**") == 2 and "444.48 ± 151.70 |" in ldm  # ours bold, the paper's not
    assert gdm.count("**") == 4  # both bold
    assert lines[-1].startswith("Significance marked alike (both bold or neither) in 1 of 2 ")


def test_incomplete_cells_say_their_runs_and_are_not_compared() -> None:
    table = beside_the_paper(_sweep({"firefighting": 600, "immediate": 1200, "ldm": 100}, 5))
    assert "(5 runs)" in table
    assert " in 0 of 0 " in table


def test_no_section_for_an_experiment_the_paper_does_not_tabulate() -> None:
    assert beside_the_paper(SweepData("dispatch", [_row("ldm-ed", "rapid", 0, 1.0)])) is None
