"""``--set KEY=VALUE`` on ``wildfire-gcs run``: applied, recorded, and checked (exit 2)."""

from __future__ import annotations

import json

import pytest

from gcs_bridge.cli import main

FAST = ["--no-mavlink", "--no-zenoh", "--no-progress", "--surveillance", "none",
        "--suppression", "none", "--minutes", "3"]


def test_set_overrides_are_applied_and_recorded_in_summary_json(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", *FAST, "--out", str(out),
                 "--set", "suppression.gamma_full=10",
                 "--set", "spread.moderate.p0=0.055",
                 "--set", "planner.suppression.rollout=20"])
    assert code == 0, capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    text = json.dumps(summary)
    assert '"suppression.gamma_full": 10' in text
    assert '"spread.moderate.p0": 0.055' in text
    assert '"planner.suppression.rollout": 20' in text


@pytest.mark.parametrize(
    ("item", "message"),
    [
        ("suppression.gama_full=10", "--set: [suppression.gama_full] is not a field"),
        ("suppression.gamma_full=ten", "[suppression.gamma_full=ten] must be an integer"),
        ("planner.suppression.rollout=0", "[planner.suppression.rollout=0] must be in [1, 200]"),
        ("planner.surveilance.tau1=2", "did you mean planner.surveillance?"),
        ("gamma_full", "must be KEY=VALUE"),
    ],
)
def test_a_bad_set_item_exits_2_with_one_line_naming_it(tmp_path, capsys, item, message):
    code = main(["run", *FAST, "--out", str(tmp_path / "bad"), "--set", item])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err and err.count("\n") == 1 and "Traceback" not in err
