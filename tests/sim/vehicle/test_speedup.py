"""A faster clock (``speedup``) flies the same flight in simulated time: the vehicle integrates in
simulated steps of at most ``max_substep_s``, however much simulated time a tick covers."""

from __future__ import annotations

import numpy as np
import pytest

from mission import FencePlan, IncidentFrame, MissionResult, operating_area, waypoint_mission
from sim.vehicle import VehicleConfig
from sim.vehicle.link import mavlink as M

from .harness import Harness

INCIDENT = IncidentFrame(39.5, -121.6, 300.0)
HOME = (INCIDENT.lat, INCIDENT.lon, INCIDENT.alt)
TICK_S = 0.02  # the vehicle's 50 Hz loop, in wall seconds
EVERY_SIM_S = 4.0  # compare where the vehicle is every 4 simulated seconds (a tick at 200)


def _flight(speedup: float) -> tuple[list[np.ndarray], list[tuple[int, float]]]:
    """A climb, two 20 m legs and a descent at ``speedup``; the position every
    ``EVERY_SIM_S`` simulated seconds (from 8 s to 120 s after the start) and each waypoint
    reached with its simulated time."""
    h = Harness(VehicleConfig(home=HOME, speedup=speedup))
    assert h.upload(FencePlan((operating_area(INCIDENT),)).to_items(), 1) == 0
    legs = ((20, 0, 80.0), (20, 20, 80.0), (20, 20, 60.0))
    points = [(INCIDENT.local.to_geodetic(e, n, INCIDENT.alt), alt) for e, n, alt in legs]
    items = waypoint_mission(
        [(float(lat), float(lon), alt) for (lat, lon, _), alt in points],
        home=HOME,
        takeoff_alt_m=80.0,
        hold_s=5.0,
    )
    assert h.upload(items) == MissionResult.ACCEPTED
    h.command(M.MAV_CMD_DO_SET_MODE, 1, 4)
    h.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    tick_sim_s = TICK_S * speedup
    h.command(M.MAV_CMD_MISSION_START)  # handled at the start of a tick, then flown for it
    start = h.ap.sim_time - tick_sim_s
    ticks_per_sample = round(EVERY_SIM_S / tick_sim_s)
    positions, reached = {}, []
    for k in range(2, round(120.0 / tick_sim_s) + 1):  # tick k ends k ticks after the start
        if k % round(1.0 / TICK_S) == 0:
            h.heartbeat()
        h.tick(TICK_S)
        reached += [(m.seq, h.ap.sim_time - start) for m in h.take("MISSION_ITEM_REACHED")]
        if k % ticks_per_sample == 0:
            positions[round(k * tick_sim_s)] = h.ap.state.pos.copy()
    return [positions[t] for t in range(8, 121, round(EVERY_SIM_S))], reached


@pytest.mark.parametrize("speedup", [50.0, 100.0, 200.0])
def test_a_faster_clock_flies_the_same_flight_in_simulated_time(speedup):
    ref_positions, ref_reached = _flight(20.0)
    positions, reached = _flight(speedup)
    assert len(positions) == len(ref_positions) == 29
    assert np.allclose(positions, ref_positions, atol=1e-6)
    assert [seq for seq, _ in reached] == [seq for seq, _ in ref_reached] == [1, 2, 3, 4]
    tick_sim_s = TICK_S * speedup  # an event is seen at the end of the tick it falls in
    for (_, t), (_, t_ref) in zip(reached, ref_reached, strict=True):
        assert t == pytest.approx(t_ref, abs=tick_sim_s + 1e-6)


def test_a_tick_of_many_steps_answers_what_arrives_while_it_integrates():
    h = Harness(VehicleConfig(home=HOME, speedup=200.0))  # a 20 ms tick: 40 steps
    h.command(M.MAV_CMD_DO_SET_MODE, 1, 4)  # GUIDED
    h.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    h.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 60.0)  # climbing: every step is flown
    h.take()
    fly, sent = h.ap._fly, []

    def fly_then_a_request(dt: float) -> None:
        fly(dt)
        if not sent:  # during the tick's first step, as a frame would arrive
            sent.append(True)
            h.send(M.MAVLink_mission_request_list_message(1, 1, 0))

    h.ap._fly = fly_then_a_request  # type: ignore[method-assign]
    h.tick(0.02)
    assert sent and len(h.take("MISSION_COUNT")) == 1  # answered within the same tick
