"""Reading run folders: stopped runs replay what they hold, broken ones are one clear error."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gcs_bridge.replay import ReplayError, load_run
from tests.gcs_bridge.replay.helpers import stopped_run


def test_an_interrupted_run_replays_its_minutes(tmp_path):
    run = load_run(stopped_run(tmp_path / "run", 12, abort=True))
    assert run.status == "interrupted"
    assert len(run.minutes) == 12 and run.maps["fire"].shape[0] == 12
    assert run.notes == ("interrupted run (stopped by SIGINT): replaying its 12 whole minutes",)
    assert len(run.tracks) == 2 and run.tracks[0].t[-1] == 11


def test_a_killed_run_replays_the_minutes_both_timeline_and_maps_hold(tmp_path):
    folder = stopped_run(tmp_path / "run", 17, abort=False)
    assert len((folder / "timeline.csv").read_text().splitlines()) == 18  # 17 minutes written
    run = load_run(folder)
    assert run.status == "running"
    assert len(run.minutes) == 10  # maps.npz was last checkpointed after minute 9
    assert "replaying its 10 whole minutes" in run.notes[0]


def test_a_finished_run_has_no_notes(short_run):
    run = load_run(short_run)
    assert run.notes == () and run.status == "escaped" and len(run.minutes) == 25


def _set_summary(folder, **changes):
    summary = json.loads((folder / "summary.json").read_text())
    summary.update(changes)
    (folder / "summary.json").write_text(json.dumps(summary))


def _edit_timeline(folder, old, new):
    path = folder / "timeline.csv"
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))


def _save_maps(folder, **replace):
    with np.load(folder / "maps.npz") as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays.update(replace)
    for k in [k for k, v in arrays.items() if v is None]:
        del arrays[k]
    np.savez(folder / "maps.npz", **arrays)


BREAKAGES = {
    "no summary": (
        lambda f: (f / "summary.json").unlink(),
        "is not a run folder (no summary.json)",
    ),
    "no maps": (lambda f: (f / "maps.npz").unlink(), "is not a run folder (no maps.npz)"),
    "summary not JSON": (
        lambda f: (f / "summary.json").write_text("{ not json"),
        "summary.json is not valid JSON",
    ),
    "summary a list": (
        lambda f: (f / "summary.json").write_text("[1, 2]"),
        "must hold a JSON object",
    ),
    "unknown case": (lambda f: _set_summary(f, case=9), "scenario cannot be loaded"),
    "unknown spread": (lambda f: _set_summary(f, spread="glacial"), "scenario cannot be loaded"),
    "scenario file gone": (
        lambda f: _set_summary(f, case=None, scenario_file=str(f / "gone.toml")),
        "gone.toml",
    ),
    "no scenario": (
        lambda f: _set_summary(f, case=None, scenario_file=None),
        "neither a 'case' nor",
    ),
    "timeline column missing": (
        lambda f: _edit_timeline(f, "planned_drops", "planned"),
        "has no column planned_drops",
    ),
    "timeline minutes out of order": (
        lambda f: _edit_timeline(f, "\n1,", "\n7,"),
        "line 3: t_min should be 1",
    ),
    "unknown drop type": (lambda f: _edit_timeline(f, "line_", "zigzag_"), "is not NAME@ROW,COL"),
    "malformed drones": (  # read from the timeline when there is no tracks.csv
        lambda f: (f / "tracks.csv").unlink() or _edit_timeline(f, '"0,0,3;', '"0,0;'),
        "drones '0,0;",
    ),
    "maps not npz": (
        lambda f: (f / "maps.npz").write_bytes(b"PK\x03\x04 torn"),
        "not a readable .npz",
    ),
    "maps a single array": (
        lambda f: (
            np.save(f / "maps.npz.npy", np.zeros(3)) or (f / "maps.npz.npy").replace(f / "maps.npz")
        ),
        "not an .npz archive",
    ),
    "maps missing a stack": (lambda f: _save_maps(f, uncertainty=None), "no uncertainty stack"),
    "maps of another grid": (
        lambda f: _save_maps(f, fire=np.zeros((25, 50, 50), np.uint8)),
        "has shape (25, 50, 50)",
    ),
    "empty timeline": (
        lambda f: (f / "timeline.csv").write_text(
            (f / "timeline.csv").read_text().splitlines()[0] + "\n"
        ),
        "holds no whole minute",
    ),
}


@pytest.mark.parametrize("breakage", BREAKAGES)
def test_a_broken_run_folder_is_one_clear_error(run_copy, breakage):
    damage, says = BREAKAGES[breakage]
    damage(run_copy)
    with pytest.raises(ReplayError) as err:
        load_run(run_copy)
    message = str(err.value)
    assert says in message
    assert "\n" not in message and str(run_copy) in message


def test_a_file_is_not_a_run_folder(tmp_path):
    (tmp_path / "x.gif").write_bytes(b"GIF89a")
    with pytest.raises(ReplayError, match=r"x\.gif is not a folder"):
        load_run(tmp_path / "x.gif")
