"""``wildfire-gcs experiment sensitivity``: one experiment per value, tables and a figure."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from gcs_bridge.cli import main

TINY = ["--runs", "2", "--minutes", "16", "--iterations", "4", "--workers", "1",
        "--no-progress", "--spreads", "moderate"]


@pytest.fixture(scope="module")
def swept(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("sens")
    out = root / "gamma_full"
    args = ["experiment", "sensitivity", "--param", "suppression.gamma_full", "--values",
            "5,20", "--methods", "firefighting,immediate,ldm,gdm", *TINY, "--out", str(out)]
    assert main(args) == 0
    return out


def test_each_value_runs_in_its_own_resumable_folder(swept: Path, capsys):
    values = swept.parent / "values"
    assert sorted(p.name for p in values.iterdir()) == ["default", "suppression.gamma_full=5"]
    for folder in values.iterdir():
        assert (folder / "tables.md").exists() and (folder / "results.csv").exists()
    # a rerun finds everything done
    args = ["experiment", "sensitivity", "--param", "suppression.gamma_full", "--values",
            "5,20", "--methods", "firefighting,immediate,ldm,gdm", *TINY, "--out", str(swept)]
    assert main(args) == 0
    assert "0 episodes run" in capsys.readouterr().out


def test_results_csv_holds_every_episode_of_every_value(swept: Path):
    with (swept / "results.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 * 2 * 4
    assert {r["value"] for r in rows} == {"5", "20"}
    assert {r["param"] for r in rows} == {"suppression.gamma_full"}


def test_the_value_changes_the_model_the_episodes_ran(swept: Path):
    with (swept / "results.csv").open() as f:
        rows = list(csv.DictReader(f))
    by = {(r["value"], r["method"], r["run"]): r for r in rows}
    # same seeds under both values; the firefighting baseline drops the same line either way,
    # so any difference is the constant's
    assert by[("5", "firefighting", "0")]["seed"] == by[("20", "firefighting", "0")]["seed"]
    assert '"suppression.gamma_full": 5' in by[("5", "ldm", "0")]["extra"]


def test_tables_give_each_method_per_value_and_the_welch_verdicts(swept: Path):
    text = (swept / "tables.md").read_text()
    assert "| Method | `suppression.gamma_full` = 5 | `suppression.gamma_full` = 20 |" in text
    for label in ("Firefighting Technique", "Immediate Suppression",
                  "Localized Destruction Minimization", "Global Destruction Minimization"):
        assert f"| {label} |" in text
    assert "| *LDM beats both baselines* |" in text and "| *GDM beats both baselines* |" in text
    assert (swept / "sensitivity.png").stat().st_size > 0


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--param", "suppression.gama_full", "--values", "1,2"], "is not a field"),
        (["--param", "suppression.gamma_full", "--values", "1,x"], "gamma_full=x] must be an"),
        (["--param", "suppression.gamma_full", "--values", "1,1"], "listed twice"),
        (["--param", "suppression.gamma_full"], "needs --param KEY and --values"),
        (["--values", "1,2"], "needs --param KEY and --values"),
    ],
)
def test_bad_sensitivity_input_is_one_line_and_exit_2(tmp_path, capsys, args, message):
    code = main(["experiment", "sensitivity", *TINY, "--out", str(tmp_path / "s"), *args])
    err = capsys.readouterr().err
    assert code == 2 and message in err and err.count("\n") == 1


def test_param_and_values_belong_to_sensitivity_only(tmp_path, capsys):
    code = main(["experiment", "suppression", *TINY, "--param", "x.y", "--values", "1"])
    assert code == 2 and "belong to `experiment sensitivity`" in capsys.readouterr().err
