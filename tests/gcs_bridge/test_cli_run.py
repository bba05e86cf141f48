"""`wildfire-gcs run --no-mavlink --no-zenoh`: the files of shared/interfaces.md."""

from __future__ import annotations

import csv
import json

import numpy as np

from gcs_bridge.cli import main

SUMMARY_FIELDS = {
    "resources_destroyed",
    "burning_cells",
    "burned_cells",
    "ring_radius_m",
    "status",
    "drops",
    "early_dispatch_t_min",
    "belief_accuracy",
    "belief_accuracy_burning",
    "min_drone_separation_m",
    "keepout_incursions",
    "wall_time_s",
    "case",
    "spread",
    "seed",
    "surveillance",
    "suppression",
    "versions",
}


def test_run_writes_summary_timeline_maps_and_a_picture(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(
        [
            "run",
            "--no-mavlink",
            "--no-zenoh",
            "--case",
            "1",
            "--spread",
            "moderate",
            "--surveillance",
            "none",
            "--suppression",
            "none",
            "--seed",
            "3",
            "--minutes",
            "25",
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    assert code == 0
    assert f"output: {out}" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary.keys() >= SUMMARY_FIELDS
    assert summary["status"] in ("suppressed", "contained", "escaped")
    assert summary["case"] == 1 and summary["seed"] == 3
    with (out / "timeline.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [int(r["t_min"]) for r in rows] == list(range(25))
    with np.load(out / "maps.npz") as maps:
        for name in ("fire", "belief", "uncertainty", "fuel"):
            assert maps[name].shape == (25, 100, 100)
        assert maps["resources"].shape == (100, 100) and maps["elevation"].shape == (100, 100)
    assert (out / "final_maps.png").stat().st_size > 10_000
    assert (out / "timeline.png").stat().st_size > 10_000


def _without_timing(path):
    with path.open() as f:
        return [
            {k: v for k, v in row.items() if not k.endswith("_time_s")} for row in csv.DictReader(f)
        ]


def test_the_same_run_twice_gives_the_same_timeline_and_decisions(tmp_path):
    for name in ("a", "b"):
        main(
            [
                "run",
                "--no-mavlink",
                "--no-zenoh",
                "--case",
                "3",
                "--seed",
                "11",
                "--minutes",
                "22",
                "--iterations",
                "60",
                "--out",
                str(tmp_path / name),
                "--no-progress",
            ]
        )
    a = _without_timing(tmp_path / "a" / "timeline.csv")
    assert a == _without_timing(tmp_path / "b" / "timeline.csv")
    assert any(row["suppression_action"] for row in a)  # the default planners decided


def test_a_run_stopped_midway_keeps_its_minutes_and_says_it_was_interrupted(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "stopped"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "gcs_bridge",
            "run",
            "--no-mavlink",
            "--no-zenoh",
            "--seed",
            "2",
            "--out",
            str(out),
            "--no-progress",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    timeline = out / "timeline.csv"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if timeline.exists() and len(timeline.read_text().splitlines()) > 12:
            break
        time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    rows = _without_timing(timeline)
    assert len(rows) >= 11
    assert summary["minutes_done"] == len(rows)
    with np.load(out / "maps.npz") as maps:
        assert maps["fire"].shape[0] >= 10  # checkpointed every 10 minutes


def test_a_run_on_zenoh_ends_with_what_it_published(tmp_path, capsys):
    from tests.gcs_bridge.bus.conftest import free_port

    out = tmp_path / "run"
    listen = f"tcp/127.0.0.1:{free_port()}"
    args = ["run", "--no-mavlink", "--surveillance", "none", "--suppression", "none",
            "--minutes", "3", "--zenoh-listen", listen, "--out", str(out),
            "--no-progress"]  # fmt: skip
    assert main(args) == 0
    z = json.loads((out / "summary.json").read_text())["zenoh"]
    sent = sum(v for k, v in z.items() if k.startswith("published_"))
    assert z["published_belief"] == 3 and sent > 3
    lines = capsys.readouterr().out.splitlines()
    zenoh = f"Zenoh: {sent} messages published, 0 acknowledgements received"
    assert lines[-2:] == [zenoh, f"output: {out}"]
