"""Waypoint item rules and fence construction."""

import numpy as np
import pytest

from mission import (
    Command,
    FencePlan,
    Frame,
    IncidentFrame,
    MissionType,
    PlanError,
    airspace_mission,
    aoa_exclusion,
    fence_params,
    mission_positions,
    operating_area,
    point_in_polygon,
    polygon_to_local,
    waypoint_mission,
)
from mission.geometry import polygon_self_intersects

INCIDENT = IncidentFrame(39.5, -121.6, 300.0)
CELLS = [(0, 0, 0), (4, 5, 2), (9, 9, 6)]


def test_ardupilot_mission_has_home_at_seq_zero_and_one_current_item():
    items = airspace_mission(INCIDENT, CELLS)
    assert [i.seq for i in items] == list(range(4))
    assert sum(i.current for i in items) == 1
    home = items[0]
    assert home.frame == Frame.GLOBAL
    assert (home.lat_deg, home.lon_deg, home.z) == pytest.approx((39.5, -121.6, 300.0))
    for item in items[1:]:
        assert item.command == Command.NAV_WAYPOINT
        assert item.frame == Frame.GLOBAL_RELATIVE_ALT_INT
        assert item.param2 == 2.0


def test_px4_mission_starts_with_the_first_waypoint():
    items = airspace_mission(INCIDENT, CELLS, flavour="px4", acceptance_radius_m=3.0)
    assert len(items) == 3
    assert items[0].current == 1
    assert items[0].z == 20.0
    assert all(i.param2 == 3.0 for i in items)


def test_takeoff_item_precedes_waypoints():
    items = airspace_mission(INCIDENT, CELLS, takeoff_alt_m=25.0)
    assert items[1].command == Command.NAV_TAKEOFF
    assert items[1].z == 25.0
    assert [i.command for i in items[2:]] == [Command.NAV_WAYPOINT] * 3


def test_waypoints_are_at_cell_centres_and_levels():
    items = airspace_mission(INCIDENT, CELLS)
    for (row, col, level), (lat, lon, z) in zip(CELLS, mission_positions(items), strict=True):
        r, c, k = INCIDENT.geodetic_to_airspace(lat, lon, z)
        assert (r, c, k) == pytest.approx(
            (row, col, level), abs=1e-3
        )  # 1e-7 deg quantisation: ~1 cm


def test_cells_outside_the_airspace_are_rejected():
    with pytest.raises(ValueError, match="outside"):
        airspace_mission(INCIDENT, [(10, 0, 0)])


def test_ardupilot_mission_needs_home():
    with pytest.raises(ValueError, match="home"):
        waypoint_mission([(39.5, -121.6, 20.0)])


def test_aoa_exclusion_contains_the_buffered_segment_and_is_valid():
    start, end = INCIDENT.fire_to_geodetic(50, 0), INCIDENT.fire_to_geodetic(50, 99)
    poly = aoa_exclusion(INCIDENT.local, start, end, 20.0)
    local = polygon_to_local(INCIDENT.local, poly.vertices)
    assert not poly.inclusion
    assert not polygon_self_intersects(local)
    a, b = polygon_to_local(INCIDENT.local, [start, end])
    t = np.linspace(0, 1, 50)[:, None]
    rng = np.random.default_rng(1)
    ang = rng.uniform(0, 2 * np.pi, 50)
    pts = a + t * (b - a) + 19.9 * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    assert point_in_polygon(pts, local).all()


def test_fence_items_carry_vertex_counts_and_round_trip():
    keepout = aoa_exclusion(INCIDENT.local, (20, -100), (180, -100), 15.0, metres=True)
    plan = FencePlan((keepout, operating_area(INCIDENT)))
    items = plan.to_items()
    assert all(i.mission_type == MissionType.FENCE for i in items)
    excl = [i for i in items if i.command == Command.NAV_FENCE_POLYGON_VERTEX_EXCLUSION]
    assert len(excl) == 12
    assert {i.param1 for i in excl} == {12.0}
    incl = [i for i in items if i.command == Command.NAV_FENCE_POLYGON_VERTEX_INCLUSION]
    assert {i.param1 for i in incl} == {4.0}
    assert FencePlan.from_items(items) == plan


def test_operating_area_contains_the_fire_grid_with_margin():
    area = operating_area(INCIDENT, margin_m=50.0)
    local = polygon_to_local(INCIDENT.local, area.vertices)
    assert point_in_polygon(np.array([[-49.0, 49.0], [249.0, -249.0]]), local).all()
    assert not point_in_polygon(np.array([-51.0, 0.0]), local)


def test_fence_items_with_wrong_vertex_count_are_rejected():
    items = FencePlan((operating_area(INCIDENT),)).to_items()
    broken = [*items[:3]]
    with pytest.raises(PlanError, match="vertex count"):
        FencePlan.from_items(broken)


def test_fence_params_set_the_altitude_limit():
    params = fence_params(140.0)
    assert params["FENCE_ALT_MAX"] == 140.0
    assert params["FENCE_ENABLE"] == 1.0
