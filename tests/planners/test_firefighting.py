"""The firefighting technique: wet-lines first, nearest the fire first, then the head."""

from __future__ import annotations

import numpy as np

from planners.firefighting import FirefightingPlanner, head_drop, line_kind, wet_line
from sim.belief import Belief
from sim.drops import Drop, drop_cells
from sim.episode import View


def view_of(scenario, burning, t=14):
    belief = Belief(burning, np.full(scenario.shape, 15, np.int16), np.zeros(scenario.shape))
    return View(
        t=t,
        scenario=scenario,
        belief=belief,
        drones=None,
        model=None,
        helicopters=1,
        next_drop_t=t + 1,
        ring_history=(),
        pending_drops=(),
    )


def fire_at(scenario, rows, cols):
    burning = np.zeros(scenario.shape, bool)
    burning[rows[0] : rows[1], cols[0] : cols[1]] = True
    return burning


def test_line_kind_picks_the_nearest_axis(case1):
    names = {name: case1.suppression.drop_index(name) for name in ("line_ns", "line_ew")}
    assert line_kind(case1, 0.0) == names["line_ns"]
    assert line_kind(case1, 180.0) == names["line_ns"]
    assert line_kind(case1, 95.0) == names["line_ew"]
    assert line_kind(case1, 270.0) == names["line_ew"]


def test_wet_line_lies_outside_the_area_on_the_sides_facing_the_fire(case1):
    area = case1.areas[0]  # rows 30-39, cols 62-71
    burning = fire_at(case1, (48, 52), (48, 52))  # south-west of it
    drops = wet_line(area, burning, case1)
    ns, ew = case1.suppression.drop_index("line_ns"), case1.suppression.drop_index("line_ew")
    west = [d for d in drops if d.kind == ns]
    south = [d for d in drops if d.kind == ew]
    assert west and south and len(west) + len(south) == len(drops)
    for d in drops:
        full, partial = drop_cells(d, case1)
        cells = np.vstack([full, partial])
        inside = (
            (cells[:, 0] >= 30) & (cells[:, 0] <= 39) & (cells[:, 1] >= 62) & (cells[:, 1] <= 71)
        )
        assert not inside.any()
    assert all(d.col < 62 for d in west)
    assert all(d.row > 39 for d in south)
    covered = set()
    for d in west:
        covered |= {int(r) for r in drop_cells(d, case1)[0][:, 0]}
    assert set(range(30, 40)) <= covered
    dist = [min(np.hypot(*(np.argwhere(burning) - (d.row, d.col)).T)) for d in drops]
    assert dist == sorted(dist)


def test_drops_go_to_the_wet_line_first_then_to_the_head(case1):
    burning = fire_at(case1, (48, 52), (48, 52))
    planner = FirefightingPlanner(case1)
    view = view_of(case1, burning)
    expected = wet_line(case1.areas[0], burning, case1)
    got = [planner.plan(view, 1)[0][0] for _ in expected]
    assert got == expected
    (head,), _ = planner.plan(view, 1)
    assert head == head_drop(burning, case1)


def test_head_drop_crosses_the_direction_of_spread(case1):
    east = fire_at(case1, (49, 51), (49, 70))
    drop = head_drop(east, case1)
    assert drop.col == 69
    assert drop.kind == case1.suppression.drop_index("line_ns")
    north = fire_at(case1, (20, 51), (49, 51))
    drop = head_drop(north, case1)
    assert drop.row == 20
    assert drop.kind == case1.suppression.drop_index("line_ew")


def test_second_helicopter_takes_the_next_furthest_uncovered_cell(case1):
    planner = FirefightingPlanner(case1)
    planner.queue = []
    burning = fire_at(case1, (49, 51), (30, 70))
    drops, info = planner.plan(view_of(case1, burning), 2)
    assert len(drops) == 2
    assert {drops[0].col, drops[1].col} == {69, 30}
    assert info["suppression_action"].count("@") == 2


def test_a_drop_whose_keepout_cannot_be_cleared_is_held_and_the_wet_line_waits(case1):
    planner = FirefightingPlanner(case1)
    planner.queue = [Drop(10, 10, 1), Drop(12, 10, 1)]
    burning = fire_at(case1, (49, 51), (30, 70))
    refused = []

    def feasible(drops):
        refused.append(drops)
        return drops[-1] != Drop(12, 10, 1)

    drops, _ = planner.plan(view_of(case1, burning), 2, feasible)
    assert drops == (Drop(10, 10, 1),)  # the second helicopter holds
    assert planner.queue == [Drop(12, 10, 1)]  # still the next wet-line drop
    assert refused[-1] == (Drop(10, 10, 1), Drop(12, 10, 1))  # judged with the first
    assert planner.plan(view_of(case1, burning), 1, lambda drops: False)[0] == ()
