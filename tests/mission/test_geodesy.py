"""Geodesy: grid <-> WGS84 round trips and known distances."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mission import IncidentFrame, LocalFrame, distance_m
from mission.geodesy import WGS84_A, WGS84_F

E2 = WGS84_F * (2 - WGS84_F)
INCIDENT = IncidentFrame(39.5, -121.6, 300.0)


def radii(lat_deg):
    s = math.sin(math.radians(lat_deg))
    n = WGS84_A / math.sqrt(1 - E2 * s * s)
    m = WGS84_A * (1 - E2) / (1 - E2 * s * s) ** 1.5
    return m, n


def test_grid_north_west_corner_is_the_origin():
    lat, lon = INCIDENT.fire_to_geodetic(-0.5, -0.5)
    assert lat == pytest.approx(39.5, abs=1e-12)
    assert lon == pytest.approx(-121.6, abs=1e-12)


def test_fire_grid_is_200_m_square_in_the_tangent_plane():
    lat, lon = INCIDENT.fire_to_geodetic(np.array([-0.5, 99.5, -0.5]), np.array([-0.5, -0.5, 99.5]))
    e, n, _ = INCIDENT.local.to_local(lat, lon, 300.0)
    assert e == pytest.approx([0.0, 0.0, 200.0], abs=0.005)
    assert n == pytest.approx([0.0, -200.0, 0.0], abs=0.005)


def test_row_zero_is_north_and_column_zero_is_west():
    lat0, lon0 = INCIDENT.fire_to_geodetic(0, 0)
    lat1, lon1 = INCIDENT.fire_to_geodetic(1, 1)
    assert lat1 < lat0
    assert lon1 > lon0


def test_airspace_cell_centre_and_level_altitudes():
    lat, lon, agl = INCIDENT.airspace_to_geodetic(0, 0, np.arange(7))
    assert agl.tolist() == [20.0, 40.0, 60.0, 80.0, 100.0, 120.0, 140.0]
    e, n, _ = INCIDENT.local.to_local(lat, lon, 300.0)
    assert e == pytest.approx(10.0, abs=0.005)
    assert n == pytest.approx(-10.0, abs=0.005)
    # an airspace cell holds 10x10 fire cells: airspace (0,0) centre is fire coordinate (4.5, 4.5)
    row, col = INCIDENT.geodetic_to_fire(lat[0], lon[0])
    assert (row, col) == pytest.approx((4.5, 4.5), abs=1e-5)


def test_known_distances_match_meridian_and_prime_vertical_radii():
    lat = 45.0
    m, n = radii(lat)
    d_north = distance_m(lat, 10.0, lat + 0.001, 10.0)
    d_east = distance_m(lat, 10.0, lat, 10.001)
    assert d_north == pytest.approx(m * math.radians(0.001), abs=0.01)
    assert d_east == pytest.approx(n * math.cos(math.radians(lat)) * math.radians(0.001), abs=0.01)


def test_local_frame_distances_are_metres():
    frame = LocalFrame(-33.9, 151.2, 50.0)
    lat, lon, _ = frame.to_geodetic(np.array([0.0, 150.0]), np.array([0.0, -200.0]), 50.0)
    assert float(distance_m(lat[0], lon[0], lat[1], lon[1], alt=50.0)) == pytest.approx(
        250.0, abs=0.01
    )


def test_cell_of_a_point_is_clipped_to_the_grid():
    lat, lon, _ = INCIDENT.airspace_to_geodetic(3, 7, 2)
    assert INCIDENT.airspace_cell_of(float(lat), float(lon), 60.0) == (3, 7, 2)
    assert INCIDENT.airspace_cell_of(39.6, -121.7, 1000.0) == (0, 0, 6)


def test_cell_sizes_are_parameters():
    from mission import AirspaceGrid, FireGrid

    small = IncidentFrame(10.0, 10.0, 0.0, FireGrid(50, 50, 4.0), AirspaceGrid(5, 5, 40.0, 3, 30.0))
    assert small.width_m == 200.0
    _, _, agl = small.airspace_to_geodetic(0, 0, 2)
    assert float(agl) == 90.0


def test_bad_origin_is_rejected():
    with pytest.raises(ValueError, match="latitude"):
        LocalFrame(95.0, 0.0)


@settings(max_examples=200, deadline=None)
@given(
    lat=st.floats(-80, 80),
    lon=st.floats(-179, 179),
    alt=st.floats(-400, 4000),
    row=st.floats(-20, 120),
    col=st.floats(-20, 120),
)
def test_fire_coordinates_round_trip_to_a_micrometre(lat, lon, alt, row, col):
    incident = IncidentFrame(lat, lon, alt)
    r, c = incident.geodetic_to_fire(*incident.fire_to_geodetic(row, col))
    assert abs(r - row) * 2.0 < 1e-4
    assert abs(c - col) * 2.0 < 1e-4


@settings(max_examples=200, deadline=None)
@given(
    lat=st.floats(-80, 80),
    lon=st.floats(-179, 179),
    e=st.floats(-300, 300),
    n=st.floats(-300, 300),
    u=st.floats(-50, 200),
)
def test_enu_round_trip_to_a_millimetre(lat, lon, e, n, u):
    frame = LocalFrame(lat, lon, 100.0)
    e2, n2, u2 = frame.to_local(*frame.to_geodetic(e, n, u))
    assert max(abs(e2 - e), abs(n2 - n), abs(u2 - u)) < 1e-3
