"""Flows: each vehicle's exchanges in order, the vehicles' side by side."""

from __future__ import annotations

from gcs_bridge.mavlink import (
    FlowSet,
    GroundStation,
    run_flows,
    upload_and_verify,
    verify_flow,
    verify_flows,
)
from gcs_bridge.mavlink.link import LinkConfig
from gcs_bridge.mavlink.memlink import Faults, MemoryNetwork
from gcs_bridge.mavlink.testing import MockAutopilot
from mission.items import MissionType
from tests.gcs_bridge.mavlink.helpers import waypoints

SLOW = Faults(latency_s=0.05)


def two_vehicles() -> tuple[GroundStation, dict[int, MockAutopilot], MemoryNetwork]:
    """One ground-station link joined to vehicles 1 and 2, 50 ms each way."""
    network = MemoryNetwork()
    gcs = network.link(LinkConfig(), SLOW)
    mocks = {}
    for sysid in (1, 2):
        link = network.link(LinkConfig(source_system=sysid, source_component=1), SLOW)
        network.connect(gcs, link)
        mocks[sysid] = MockAutopilot(link, network.clock)
        network.add_actor(mocks[sysid].step)
    station = GroundStation(gcs, network.clock)
    for sysid in (1, 2):
        station.wait_vehicle(sysid)
    return station, mocks, network


def test_verified_uploads_to_two_vehicles_run_side_by_side():
    station, mocks, network = two_vehicles()
    fence, mission = waypoints(6, MissionType.FENCE), waypoints(4)
    start = network.clock.now()
    alone = upload_and_verify(station, 1, fence, MissionType.FENCE)
    one_vehicle_s = network.clock.now() - start
    assert alone.ok

    def fence_then_mission(sysid: int):
        first = yield from verify_flow(station, sysid, fence, MissionType.FENCE)
        second = yield from verify_flow(station, sysid, mission, MissionType.MISSION)
        return first.ok, second.ok

    start = network.clock.now()
    results = run_flows(station, [fence_then_mission(1), fence_then_mission(2)])
    both_s = network.clock.now() - start
    assert results == [(True, True), (True, True)]
    for mock in mocks.values():
        assert mock.plans[MissionType.FENCE] == fence
        assert mock.plans[MissionType.MISSION] == mission
    # two vehicles, a fence and a mission each: about the time of one vehicle's two uploads
    assert both_s < 2.6 * one_vehicle_s  # one after the other: 3.6 times


def test_a_flow_that_asks_for_nothing_returns_at_once():
    station, _, _ = two_vehicles()

    def nothing():
        return "done"
        yield  # a generator

    assert run_flows(station, [nothing()]) == ["done"]


def _mission_up_at(sequential: bool) -> tuple[float, float, list[bool]]:
    """When vehicle 1 held the mission, when the flow returned (from its start), the oks."""
    station, mocks, network = two_vehicles()
    fence, mission = waypoints(6, MissionType.FENCE), waypoints(4)
    start = network.clock.now()
    up_at: list[float] = []
    network.add_actor(
        lambda: up_at.append(network.clock.now())
        if not up_at and mocks[1].plans[MissionType.MISSION] == mission
        else None
    )

    def flow():
        if sequential:
            first = yield from verify_flow(station, 1, fence, MissionType.FENCE)
            second = yield from verify_flow(station, 1, mission, MissionType.MISSION)
            return [first, second]
        plans = [(fence, MissionType.FENCE), (mission, MissionType.MISSION)]
        return (yield from verify_flows(station, 1, plans))

    results = run_flows(station, [flow()])[0]
    assert mocks[1].plans[MissionType.FENCE] == fence
    assert [r.mission_type for r in results] == [MissionType.FENCE, MissionType.MISSION]
    return up_at[0] - start, network.clock.now() - start, [r.ok for r in results]


def test_verify_flows_puts_the_mission_up_before_the_fence_is_downloaded_back():
    up_s, total_s, oks = _mission_up_at(sequential=False)
    ref_up_s, ref_total_s, ref_oks = _mission_up_at(sequential=True)
    assert oks == ref_oks == [True, True]
    # the fence's download (6 items: 7 round trips of 0.1 s) is no longer before the mission
    assert up_s < ref_up_s - 0.5
    assert abs(total_s - ref_total_s) < 0.15  # the same transfers in all


def test_a_flow_set_moves_on_as_its_caller_pumps_for_its_own_reasons():
    station, mocks, _ = two_vehicles()
    fence = waypoints(6, MissionType.FENCE)
    flows = FlowSet(station, [verify_flow(station, s, fence, MissionType.FENCE) for s in (1, 2)])
    assert not flows.done  # started: each vehicle's MISSION_COUNT is out
    pumps = 0
    while not flows.poll():  # the caller pumps as it would anyway, e.g. waiting for telemetry
        station.pump(max_wait=0.005)
        pumps += 1
        assert pumps < 1000
    assert [r.ok for r in flows.results] == [True, True]
    assert all(m.plans[MissionType.FENCE] == fence for m in mocks.values())
    assert flows.poll()  # done stays done
