"""The performance table is generated from every result file (benchmarks/table.py)."""

from __future__ import annotations

import json

import pytest

from benchmarks.table import BEGIN, END, table, update


def _result(tmp_path, name, **fields):
    data = {"name": name, "unit": "s", "median": 1.0, "goal": None, "reference": None,
            "ratio": None, "date": "2026-12-15T20:00:00+00:00", **fields}
    (tmp_path / f"{name}.json").write_text(json.dumps(data))


def test_every_result_file_gets_a_row_known_or_not(tmp_path):
    _result(tmp_path, "surveillance_decision", median=0.031, goal=0.1, note="cold decisions")
    _result(tmp_path, "someone_elses_benchmark", unit="ms", median=12.5)
    _result(tmp_path, "planner_speed_vs_reference", unit="ratio", median=3.2, goal=4.0)
    text = table(tmp_path)
    assert text.count("\n") == 2 + 3 - 1
    assert "`someone_elses_benchmark` | 12.5 ms | - |" in text
    assert "0.031 s | <= 0.1 s (met) | - | cold decisions | 2026-12-15 |" in text
    assert "3.2x | >= 4x (not met)" in text


def test_the_reference_and_ratio_are_shown_beside_the_median(tmp_path):
    _result(tmp_path, "world_minute", unit="us", median=30.0, goal=50.0, reference=300.0,
            ratio=10.0)
    assert "| 30 us | <= 50 us (met) | 300 us (10.00x) |" in table(tmp_path)


def test_update_replaces_only_the_text_between_the_markers(tmp_path):
    _result(tmp_path, "fire_step_b1", unit="us", median=20.0)
    doc = tmp_path / "performance.md"
    doc.write_text(f"intro\n{BEGIN}\nold table\n{END}\nafter\n")
    update(doc, tmp_path)
    text = doc.read_text()
    assert text.startswith("intro\n") and text.endswith(f"{END}\nafter\n")
    assert "old table" not in text and "`fire_step_b1`" in text
    doc.write_text("no markers")
    with pytest.raises(SystemExit):
        update(doc, tmp_path)
