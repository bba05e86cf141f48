"""tracks.csv (telemetry fixes, several a minute) replaces the timeline's cells when present."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from gcs_bridge.replay import ReplayError, load_run, make_frame
from gcs_bridge.replay.frames import TRAIL_MIN, series
from sim.airspace import distance_to_aoa_m
from sim.drops import axis_of_advance

HEADER = ["t_min", "sysid", "lat", "lon", "alt_m", "row", "col", "level"]


def _write_tracks(folder, fixes):
    with (folder / "tracks.csv").open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(HEADER)
        for t, sysid, row, col, level in fixes:
            writer.writerow([t, sysid, 21.0, -158.0, 100.0, row, col, level])


def _circling(minutes=25, per_minute=4):
    """Drone 1 circles the grid centre, drone 2 climbs along row 8: fractional positions."""
    fixes = []
    for k in range(minutes * per_minute):
        t = 5 + k / per_minute
        a = 2 * np.pi * k / 40
        fixes.append((t, 1, 4.5 + 3 * np.sin(a), 4.5 + 3 * np.cos(a), 2.25))
        fixes.append((t, 2, 8.0, 0.5 + k / 20, min(6.0, k / 15)))
    return [f for f in fixes if f[0] < minutes]


def test_tracks_csv_gives_the_last_fix_at_or_before_each_minute(run_copy):
    fixes = _circling()
    _write_tracks(run_copy, reversed(fixes))  # order in the file does not matter
    run = load_run(run_copy)
    assert run.tracks_from == "tracks.csv"
    assert [t.name for t in run.tracks] == ["U1", "U2"]
    for t in (5, 11, 24):
        frame = make_frame(run, t)
        for drone, sysid in zip(frame.drones, (1, 2), strict=True):
            last = max((f for f in fixes if f[1] == sysid and f[0] <= t), key=lambda f: f[0])
            assert drone.position == pytest.approx(last[2:])
            # the trail holds the fixes of the last minutes (TRAIL_MIN), several per minute
            recent = [f for f in fixes if f[1] == sysid and t - TRAIL_MIN < f[0] <= t]
            assert len(drone.trail_xy) == len(recent)
    before = make_frame(run, 4)
    assert all(d.position is None for d in before.drones)


def test_fractional_levels_become_altitudes_and_fixes_after_the_run_are_dropped(run_copy):
    fixes = _circling()
    _write_tracks(run_copy, [*fixes, (40.0, 1, 0.0, 0.0, 0.0)])
    run = load_run(run_copy)
    s = series(run)
    air = run.scenario.airspace
    t1, alt1 = s.altitude[0]
    assert t1.max() < 25
    assert alt1 == pytest.approx(air.level0_alt_m + 2.25 * air.cell_m)
    assert len(t1) == sum(1 for f in fixes if f[1] == 1)


def test_a_telemetry_fix_on_the_flown_axis_is_an_incursion(run_copy):
    run = load_run(run_copy)
    t = run.drop_minutes[0]
    (r0, c0), (r1, c1) = axis_of_advance(run.minutes[t].drops[0], run.scenario)
    per = run.scenario.airspace.cell_m / run.scenario.cell_m  # fire cells per airspace cell
    on_axis = ((r0 + r1) / 2 / per - 0.45, (c0 + c1) / 2 / per - 0.45, 3.0)
    corners = [(0.0, 0.0, 6.0), (0.0, 9.0, 6.0), (9.0, 0.0, 6.0), (9.0, 9.0, 6.0)]
    away = max(corners, key=lambda p: distance_to_aoa_m(p, ((r0, c0), (r1, c1)), run.scenario))
    _write_tracks(run_copy, [(t - 0.5, 1, *on_axis), (t - 0.5, 2, *away)])
    frame = make_frame(load_run(run_copy), t)
    assert [d.in_keepout for d in frame.drones] == [True, False]
    assert not any(d.in_keepout for d in make_frame(load_run(run_copy), t - 1).drones)


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("t_min,sysid,row,col\n1,1,2,3\n", "no column level"),
        (",".join(HEADER) + "\n1,1,21,-158,100,two,3,4\n", "line 2"),
        (",".join(HEADER) + "\n1,1,21,-158,100,nan,3,4\n", "not finite"),
    ],
)
def test_a_broken_tracks_csv_is_one_clear_error(run_copy, text, says):
    (run_copy / "tracks.csv").write_text(text)
    with pytest.raises(ReplayError, match=says) as err:
        load_run(run_copy)
    assert "tracks.csv" in str(err.value) and "\n" not in str(err.value)
