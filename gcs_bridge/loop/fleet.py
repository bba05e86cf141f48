"""The drones as MAVLink vehicles: a :class:`sim.episode.PipelinedFleet` over one ground station.

Each minute the episode tells the drones where to go (:meth:`MavlinkFleet.fly`) and then
decides the next minute while they fly there (:meth:`MavlinkFleet.arrive_while`):

- ``fly``: the keep-out fence is swapped when the advised drops change (the operating-area
  inclusion polygon plus one exclusion polygon per advised axis of advance, on every live
  vehicle), then each drone whose target cell changed gets a waypoint mission to it
  (home, the cell centre with a hold), uploaded and verified by downloading it back. A
  refused or timed-out upload is retried; if every attempt fails the drone goes on with its
  last mission, and the timeline says so. Each vehicle's uploads run one after the other
  (a fence and a mission: both uploads, then both downloads back), the two vehicles' side
  by side (:class:`~gcs_bridge.mavlink.FlowSet`). ``fly`` only starts them: they run as
  the links are pumped, while the next minute is decided.
- ``expected``: where the drones will be at the next minute if they reach the cells they
  were sent to; the episode observes and decides on it (in a worker thread) while
  ``arrive_while`` waits for them, and decides again if the arrival differs.
- ``arrive``: the uploads finish first; the minute ends when every live drone's telemetry
  (``GLOBAL_POSITION_INT`` received after the vehicle accepted the mission that was then
  verified: it flies it from that ACK on) is within the waypoint radius of its target cell
  centre, or after a simulated minute (``minute_s`` / ``speedup`` wall seconds, at least
  ``min_wait_s``) from the uploads' end; with ``realtime`` it ends a wall-clock minute (over
  ``speedup``) after the last one began. Where the drone is then is what it observes from:
  a fix within the waypoint radius of a cell centre counts as that centre, anything else
  as the exact fix; its pictures are taken on the line from where it was at the last
  minute to there. So a drone that arrives is where ``expected`` said, to the bit.

Every fix is kept for ``tracks.csv`` and for the safety figures: the closest approach of
the two drones (each fix against the other drone's latest) and every fix within D_m of an
axis of advance while the helicopter flies it: in its drop minute, from the drones' arrival at
their cells of that minute until the fence comes down after the drop. (Fixes within D_m of an
advised axis at any time the fence stands, the drones clearing it, are counted apart.)

A vehicle silent for ``link_loss_timeout_s`` is lost: it is held where it was last seen and
observes nothing, until (if ever) its heartbeat comes back.

The ground station is driven from this thread only; while a planner thinks (in a worker
thread, :meth:`MavlinkFleet.arrive_while`, :meth:`MavlinkFleet.think`) it keeps pumping,
so uploads go on, heartbeats and telemetry keep flowing and a lost vehicle is noticed.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any, TypeVar

from gcs_bridge.loop.fanout import FanoutLink
from gcs_bridge.loop.frame import AirspaceMap
from gcs_bridge.loop.state import MULTIROTORS, Counters, Drone, Fix, LoopConfig
from gcs_bridge.loop.uploads import Batch, Uploads
from gcs_bridge.loop.vehicles import VehicleError, VehicleLinks
from gcs_bridge.mavlink import (
    CommandConfig,
    GroundStation,
    Message,
    StationConfig,
    TransferConfig,
)
from mission.wire import mavlink
from sim.airspace import distance_to_aoa_m, move, split_joint
from sim.drops import AOA
from sim.episode import FleetFix, Point
from sim.scenario import Scenario
from sim.vehicle.modes import FlightMode, custom_mode

__all__ = ["MavlinkFleet"]

T = TypeVar("T")
U = TypeVar("U")


class MavlinkFleet:
    """A :class:`sim.episode.Fleet` of MAVLink vehicles; build it with :meth:`start`."""

    #: while a planner thinks, what has arrived is handled this often (wall s), not as it
    #: arrives: each wake-up would take the interpreter from the planner's thread
    PUMP_WHILE_DECIDING_S = 0.05
    #: the shortest retransmission timeout of a transfer (wall s): a vehicle answers in
    #: 1-3 ms, but one that is flying, or waiting for a core of a busy machine, may take
    #: tens of ms, and every early resend is a frame more for both sides to handle
    RESEND_FLOOR_S = 0.05

    def __init__(
        self,
        scenario: Scenario,
        vehicles: VehicleLinks,
        config: LoopConfig,
        where: AirspaceMap | None = None,
        interrupt: Callable[[], None] = lambda: None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.scenario = scenario
        self.vehicles = vehicles
        self.config = config
        self.where = where or AirspaceMap(scenario)
        self.interrupt = interrupt
        self.clock = clock
        self.link = FanoutLink(vehicles.links, self._on_message)
        station_config = StationConfig(
            link_loss_timeout_s=config.link_loss_timeout_s,
            # RTT-adaptive, but never resending within RESEND_FLOOR_S; gives up when the
            # vehicle falls silent
            transfer=TransferConfig(min_timeout_s=self.RESEND_FLOOR_S),
            command=CommandConfig(timeout_s=1.0, max_retries=3),
        )
        self.station = GroundStation(self.link, config=station_config, on_lost=self._on_lost)
        self.drones: list[Drone] = []
        self.counters = Counters()
        self.events: list[str] = []
        self.uploads = Uploads(self.station, self.where, config, self.counters,
                               lambda line: self.events.append(line), clock)
        self.fence_axes: tuple[AOA, ...] | None = None  # the fence last put up
        self._batch: Batch | None = None  # the uploads under way
        self.t = -1  # the minute being flown; -1 while taking off
        self.started = clock()
        self._interval_start = self.started
        self._interval: list[tuple[int, Fix]] = []  # (sysid, fix) since the last arrive
        self._since_arrive: list[Fix] = []  # fixes since the minute began: the hold
        self.fixes_in_fence = 0  # fixes within D_m of an advised axis while its fence stands
        self._tracks: list[tuple[float, int, Fix]] = []  # closed: (t_min, sysid, fix)
        self._flown: tuple[AOA, ...] = ()
        self._flight_started = self.started
        self._minute_started = self.started
        self.min_sep = float("inf")
        self.incursions = 0
        self._heard: dict[int, int] = {}  # link index -> the system id first heard on it

    # -- the ground station's input ----------------------------------------------------------
    def _drone(self, sysid: int) -> Drone | None:
        return next((d for d in self.drones if d.sysid == sysid), None)

    def _on_message(self, index: int, msg: Message) -> None:
        if (
            msg.get_type() == "HEARTBEAT"
            and msg.type != mavlink.MAV_TYPE_GCS
            and msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID
        ):
            self._heard.setdefault(index, msg.get_srcSystem())
        drone = self._drone(msg.get_srcSystem())
        if drone is None:
            return
        kind = msg.get_type()
        now = self.clock()
        drone.last_heard = now
        if kind == "HEARTBEAT" and not drone.live:
            drone.lost_at = None
            entry = [v for v in self.counters.vehicles_lost if v["sysid"] == drone.sysid][-1]
            entry["back_s"] = round(now - self.started, 3)
            self.events.append(f"vehicle {drone.sysid} heard again")
        elif kind == "GLOBAL_POSITION_INT":
            lat, lon, agl = msg.lat * 1e-7, msg.lon * 1e-7, msg.relative_alt / 1e3
            fix = Fix(now, lat, lon, msg.alt / 1e3, self.where.point(lat, lon, agl))
            self._record(drone, fix)
        elif kind == "MISSION_ITEM_REACHED":
            drone.reached_seq = msg.seq
        elif (
            kind == "MISSION_ACK"
            and msg.mission_type == mavlink.MAV_MISSION_TYPE_MISSION
            and msg.type == mavlink.MAV_MISSION_ACCEPTED
        ):
            drone.mission_accepted_at = now
        elif kind == "MISSION_CURRENT":
            drone.current_seq = msg.seq

    def _record(self, drone: Drone, fix: Fix) -> None:
        drone.fix = fix
        if not drone.live:
            return
        self._interval.append((drone.sysid, fix))
        self._since_arrive.append(fix)
        sc = self.scenario
        if self.fence_axes and any(
            distance_to_aoa_m(fix.point, a, sc) < sc.airspace.keepout_m for a in self.fence_axes
        ):
            self.fixes_in_fence += 1
        for other in self.drones:
            if other is drone or not other.live or other.fix is None:
                continue
            if fix.wall - other.fix.wall <= 0.1:
                self.min_sep = min(self.min_sep, self.where.metres(fix.point, other.fix.point))

    def _on_lost(self, sysid: int) -> None:
        drone = self._drone(sysid)
        if drone is None or not drone.live:
            return
        now = self.clock()
        drone.lost_at = now
        self.counters.link_losses += 1
        self.counters.vehicles_lost.append(
            {
                "sysid": sysid,
                "drone": drone.index + 1,
                "t_min": max(self.t, 0),
                "last_heard_s": round(drone.last_heard - self.started, 3),
                "noticed_s": round(now - self.started, 3),
            }
        )
        self.events.append(f"vehicle {sysid} lost")

    def pump(self, wait: float = 0.0) -> None:
        """Handle what has arrived (waiting up to ``wait`` s) and move the uploads on."""
        self.station.pump(max_wait=wait)
        if self._batch is not None and self._batch.poll():
            if self._batch.fence is not None:
                self.fence_axes = self._batch.fence
            self._batch = None
            self._flight_started = self.clock()

    def think(self, fn: Callable[[], T]) -> T:
        """``fn()`` (a minute decided again, on an arrival other than the one expected) in a
        worker thread while this thread keeps the links alive."""
        self.counters.decided_again += 1
        return self._beside(fn, lambda: None)[1]

    def arrive_while(self, t: int, work: Callable[[], T]) -> tuple[FleetFix | None, T]:
        """:meth:`arrive` (``t``) in this thread while ``work()`` runs in a worker thread
        (the controller deciding minute ``t`` on :meth:`expected`); both results."""
        return self._beside(work, lambda: self.arrive(t))

    def _beside(self, fn: Callable[[], T], here: Callable[[], U]) -> tuple[U, T]:
        """``here()`` in this thread, then pumping, while ``fn()`` runs in a worker thread."""
        box: dict[str, Any] = {}

        def work() -> None:
            try:
                box["value"] = fn()
            except BaseException as exc:  # handed to the caller
                box["error"] = exc

        worker = threading.Thread(target=work, name="planner", daemon=True)
        worker.start()
        mine = here()
        while worker.is_alive():
            worker.join(self.PUMP_WHILE_DECIDING_S)  # returns as soon as the planner is done
            self.pump(0.0)
            self.interrupt()
        if "error" in box:
            raise box["error"]
        return mine, box["value"]

    def _settle(self) -> None:
        """Pump until the uploads under way have finished (each transfer gives up in time)."""
        while self._batch is not None:
            self.pump(0.01)
            self.interrupt()

    def _wait(self, done: Callable[[], bool], timeout: float) -> bool:
        """Pump until ``done()`` or ``timeout`` wall seconds; whether it was done."""
        end = self.clock() + timeout
        while not done():
            if self.clock() >= end:
                return False
            self.pump(min(0.01, max(end - self.clock(), 0.0)))
            self.interrupt()
        return True

    # -- taking off ----------------------------------------------------------------------------
    def start(self) -> None:
        """Find both vehicles, check them, put up the operating-area fence, take off, fly to
        the start cells (both vehicles at once). :class:`VehicleError` if a vehicle cannot
        take part."""
        self._discover()
        starts = dict(enumerate(self.scenario.airspace.drone_start))
        verified = self.uploads.batch(self.drones, (), starts)  # type: ignore[arg-type]
        self.fence_axes = ()
        for drone in self.drones:
            if not verified.get(drone.index):
                raise VehicleError(f"{drone.url}: the start mission was refused")
        self._take_off([self.scenario.airspace.altitude_m(c[2]) for c in starts.values()])
        if not self._wait(self._all_reached, 60.0 + self.config.sim_to_wall(180.0)):
            late = [d.url for d in self.drones if not self._reached(d)]
            raise VehicleError(f"{', '.join(late)}: did not reach the start cell")
        self._close_interval(-1)
        self._minute_started = self.clock()

    def _discover(self) -> None:
        links = self.vehicles.links
        found = self._heard
        end = self.clock() + self.config.discover_s
        while len(found) < len(links):
            if self.clock() > end:
                missing = [self.vehicles.urls[i] for i in range(len(links)) if i not in found]
                raise VehicleError(
                    f"{', '.join(missing)}: no vehicle heard within {self.config.discover_s:g} s"
                    + self._exited()
                )
            self.pump(0.05)
        for index in range(len(links)):
            sysid = found[index]
            url = self.vehicles.urls[index]
            if sysid in [found[i] for i in range(index)]:
                raise VehicleError(f"{url}: system id {sysid} is already taken by another vehicle")
            self.vehicles.name_tlog(index, sysid)
            info = self.station.telemetry.vehicle(sysid)
            assert info is not None
            if info.vehicle_type not in MULTIROTORS:
                raise VehicleError(
                    f"{url}: system {sysid} is MAV_TYPE {info.vehicle_type}, not a multirotor"
                )
            flavour = "px4" if info.autopilot == mavlink.MAV_AUTOPILOT_PX4 else "ardupilot"
            self.drones.append(Drone(index, sysid, url, flavour, last_heard=self.clock()))
        for drone in self.drones:  # asked first: a vehicle sends the stream's first at once
            self._stream_positions(drone)
        for drone in self.drones:
            if not self._wait(lambda d=drone: d.fix is not None, 5.0):
                raise VehicleError(f"{drone.url}: vehicle {drone.sysid} sends no position")
            fix = drone.fix
            assert fix is not None
            if not self.where.in_operating_area(fix.lat, fix.lon):
                raise VehicleError(
                    f"{drone.url}: vehicle {drone.sysid} is at {fix.lat:.6f},{fix.lon:.6f}, "
                    "outside the incident's operating area (the fire grid and 100 m around it)"
                )
            pos = self.station.telemetry.position(drone.sysid)
            assert pos is not None
            drone.home = (fix.lat, fix.lon, pos.alt_m - pos.relative_alt_m)

    def _exited(self) -> str:
        gone = self.vehicles.exited()
        if not gone:
            return ""
        logs = ", ".join(f"vehicle-{i + 1}.log" for i in gone)
        return f" (a spawned vehicle exited: see {logs} in the output folder)"

    def _stream_positions(self, drone: Drone) -> None:
        """Ask for ``GLOBAL_POSITION_INT`` ten times a simulated second (at most 50 Hz)."""
        interval_us = max(20_000.0, 100_000.0 / self.config.speedup)
        self.station.command(
            drone.sysid,
            mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
            (mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, interval_us),
        )

    def _mode(self, drone: Drone, mode: FlightMode) -> bool:
        number = custom_mode(drone.flavour, mode)
        if drone.flavour == "px4":
            params: tuple[float, ...] = (1.0, (number >> 16) & 0xFF, (number >> 24) & 0xFF)
        else:
            params = (1.0, float(number))
        return self.station.command(drone.sysid, mavlink.MAV_CMD_DO_SET_MODE, params).ok

    def _take_off(self, alts_agl: list[float]) -> None:
        """Arm and take off every drone still on the ground (to ``alts_agl[drone.index]``),
        wait until all have climbed, then AUTO."""
        climbing = {}
        for drone in self.drones:
            pos = self.station.telemetry.position(drone.sysid)
            if pos is not None and pos.relative_alt_m > 1.0:
                continue  # airborne already
            if not self._mode(drone, FlightMode.GUIDED):
                raise VehicleError(f"{drone.url}: vehicle {drone.sysid} refused GUIDED mode")
            arm = self.station.command(drone.sysid, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (1,))
            if not arm.ok:
                raise VehicleError(f"{drone.url}: vehicle {drone.sysid} refused to arm")
            alt_agl = alts_agl[drone.index]
            alt = alt_agl + (drone.home[2] if drone.flavour == "px4" else 0.0)
            takeoff = self.station.command(
                drone.sysid, mavlink.MAV_CMD_NAV_TAKEOFF, (0, 0, 0, float("nan"), 0, 0, alt)
            )
            if not takeoff.ok:
                raise VehicleError(f"{drone.url}: vehicle {drone.sysid} refused to take off")
            climbing[drone.sysid] = alt_agl

        def climbed(sysid: int) -> bool:
            p = self.station.telemetry.position(sysid)
            return p is not None and p.relative_alt_m > climbing[sysid] - 1.0

        if not self._wait(
            lambda: all(climbed(s) for s in climbing), 30.0 + self.config.sim_to_wall(120.0)
        ):
            low = [d for d in self.drones if d.sysid in climbing and not climbed(d.sysid)]
            raise VehicleError(f"{low[0].url}: vehicle {low[0].sysid} did not climb")
        for drone in self.drones:
            if not self._mode(drone, FlightMode.AUTO):
                raise VehicleError(f"{drone.url}: vehicle {drone.sysid} refused AUTO mode")

    # -- the Fleet protocol --------------------------------------------------------------------
    def fly(self, t: int, moves: int | None, keepouts: tuple[AOA, ...]) -> None:
        """Start the minute's uploads (the fence if ``keepouts`` changed, a mission to each
        drone given a new cell); they run while the links are pumped, and :meth:`arrive`
        waits for them first."""
        self._count_incursions()
        self._settle()
        self.t = t
        cells = {}
        if moves is not None:
            for drone, m in zip(self.drones, split_joint(moves), strict=True):
                if drone.live and drone.cell is not None:
                    cell = move(drone.cell, m)
                    if cell != drone.target:
                        cells[drone.index] = cell
        fence = keepouts if keepouts != self.fence_axes else None
        self._batch = self.uploads.begin(self.drones, fence, cells)
        self.pump(0.0)  # done at once if there is nothing to upload

    def expected(self, t: int) -> FleetFix | None:
        """What :meth:`arrive` (``t``) returns if every live drone reaches the cell it was
        sent to (and the lost stay lost): the minute's decision can be made on it while
        the drones fly (:func:`sim.episode.run_episode` checks it against the arrival)."""
        if t < self.scenario.timeline.drones_on_station_min:
            return None
        sent = self._batch.cells if self._batch is not None else {}  # else verified: targets
        reached = {}
        for drone in self._flying():
            target = sent.get(drone.index, drone.target)
            reached[drone.index] = target if target is not None else self._snapped_fix(drone)
        return self._fleet_fix(reached)

    def arrive(self, t: int) -> FleetFix | None:
        self._settle()
        if t > 0:
            self._lockstep()
        self._close_interval(t - 1)
        self.t = t
        self._minute_started = self.clock()
        self._since_arrive = []
        if t < self.scenario.timeline.drones_on_station_min:
            return None
        reached = {drone.index: self._snapped_fix(drone) for drone in self._flying()}
        fix = self._fleet_fix(reached)
        for drone in self._flying():
            drone.left = reached[drone.index]
            drone.cell = self.where.nearest_cell(drone.left)
        return fix

    def _flying(self) -> list[Drone]:
        """The drones that observe: live, with a fix."""
        return [d for d in self.drones if d.live and d.fix is not None]

    def _snapped_fix(self, drone: Drone) -> Point:
        assert drone.fix is not None
        return self.snapped(drone.fix.point)

    def _fleet_fix(self, reached: dict[int, Point]) -> FleetFix:
        """The drones at ``reached`` (by index), having left from where they observed the
        last minute; the others lost, held at their last cell."""
        cells, paths, lost = [], [], []
        for drone in self.drones:
            if drone.index not in reached:
                cell = drone.cell or drone.target or (0, 0, 0)
                cells.append(cell)
                paths.append((cell, cell))
                lost.append(True)
                continue
            point = reached[drone.index]
            cells.append(self.where.nearest_cell(point))
            paths.append((drone.left if drone.left is not None else point, point))
            lost.append(False)
        return FleetFix(tuple(cells), tuple(paths), tuple(lost))  # type: ignore[arg-type]

    def account(self, t: int, flown: tuple[AOA, ...]) -> None:
        self._flown = flown

    def safety(self) -> tuple[float | None, int]:
        return (None if self.min_sep == float("inf") else self.min_sep), self.incursions

    # -- minutes -------------------------------------------------------------------------------
    def snapped(self, p: Point) -> Point:
        """The cell centre within the waypoint radius of ``p``, else ``p`` itself."""
        cell = self.where.nearest_cell(p)
        if self.where.metres(p, cell) <= self.config.acceptance_radius_m:
            return cell
        return p

    def _reached(self, drone: Drone) -> bool:
        fix, target = drone.fix, drone.target
        if not drone.live or target is None:
            return True
        if fix is None or fix.wall <= drone.mission_ok_at:
            return False
        return self.where.metres(fix.point, target) <= self.config.acceptance_radius_m

    def _all_reached(self) -> bool:
        return all(self._reached(d) for d in self.drones)

    def _lockstep(self) -> None:
        cfg = self.config
        if cfg.realtime:
            end = self._minute_started + cfg.sim_to_wall(60.0)
            self._wait(lambda: False, max(end - self.clock(), 0.0))
            return
        bound = self._flight_started + cfg.lockstep_wait_s() - self.clock()
        if not self._wait(self._all_reached, max(bound, 0.0)):
            self.counters.lockstep_timeouts += 1
            late = [str(d.sysid) for d in self.drones if not self._reached(d)]
            self.events.append(f"vehicle {','.join(late)} not at its cell at the minute's end")

    def _count_incursions(self) -> None:
        """Fixes since the minute began within D_m of an axis flown this minute."""
        sc = self.scenario
        for fix in self._since_arrive if self._flown else ():
            for axis in self._flown:
                if distance_to_aoa_m(fix.point, axis, sc) < sc.airspace.keepout_m:
                    self.incursions += 1
        self._flown = ()

    def _close_interval(self, t: int) -> None:
        """Give the fixes since the last minute boundary their minutes (t plus the fraction)."""
        now = self.clock()
        span = max(now - self._interval_start, 1e-9)
        for sysid, fix in self._interval:
            self._tracks.append((t + (fix.wall - self._interval_start) / span, sysid, fix))
        self._interval_start = now
        self._interval = []

    # -- what the run reads --------------------------------------------------------------------
    def take_tracks(self) -> list[tuple[float, int, Fix]]:
        out, self._tracks = self._tracks, []
        return out

    def take_events(self) -> list[str]:
        out, self.events = self.events, []
        return out

    def aircraft(self) -> list[dict[str, Any]]:
        """The drones as aircraft, from their latest fixes."""
        out = []
        for d in self.drones:
            if d.fix is None:
                continue
            pos = self.station.telemetry.position(d.sysid)
            out.append(
                {
                    "id": f"uas-{d.sysid}",
                    "kind": "uas",
                    "lat": d.fix.lat,
                    "lon": d.fix.lon,
                    "alt_m": d.fix.alt_m,
                    "extra": {
                        "sysid": d.sysid,
                        "link": "ok" if d.live else "lost",
                        "heading_deg": None if pos is None else pos.heading_deg,
                        "mission_progress": self.progress(d),
                    },
                }
            )
        return out

    def progress(self, drone: Drone) -> str:
        if not drone.live:
            return "lost"
        if drone.target is None:
            return "no mission"
        return "at cell" if self._reached(drone) else "en route"

    def summary(self) -> dict[str, Any]:
        c = self.counters
        stats = self.link.stats
        return {
            "vehicles": [
                {"sysid": d.sysid, "drone": d.index + 1, "url": d.url, "autopilot": d.flavour}
                for d in self.drones
            ],
            "missions_uploaded": c.missions_uploaded,
            "fences_uploaded": c.fences_uploaded,
            "upload_retries": c.upload_retries,
            "upload_failures": c.upload_failures,
            "transfer_retries": c.transfer_retries,
            "link_losses": c.link_losses,
            "lockstep_timeouts": c.lockstep_timeouts,
            "minutes_decided_again": c.decided_again,
            "fixes_within_advised_keepouts": self.fixes_in_fence,
            "vehicles_lost": list(c.vehicles_lost),
            "messages_sent": stats.sent,
            "messages_received": stats.received,
            "bad_frames": stats.bad_data,
            "speedup": self.config.speedup,
            "realtime": self.config.realtime,
        }

    def finish(self) -> None:
        """Let the last minute's uploads finish (the vehicles are left with the plans the run
        ended on), close the last interval (its fixes get minutes) and count what it holds."""
        self._settle()
        self._count_incursions()
        self._close_interval(self.t)

    def close(self, land: bool = True) -> None:
        """Send vehicles we did not spawn home (RTL), stop what we spawned, close the links."""
        if land and not self.vehicles.processes:
            for drone in self.drones:
                if drone.live:
                    self._mode(drone, FlightMode.RTL)
        self.vehicles.terminate()  # they stop while our links close
        self.station.close()
        self.vehicles.close()
