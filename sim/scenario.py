"""Scenarios: the static description of an initial-attack incident, loaded from TOML.

A scenario file is merged table by table over ``sim/data/defaults.toml`` and validated
field by field; any problem is one :class:`ScenarioError` naming the file, the field and
what was expected. The schema is documented in docs/scenarios.md. Rasters (elevation, fuel,
fuel types, resources) are synthesised from parameters (see :mod:`sim.terrain`) or read
from ``.npy`` files next to the scenario.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from importlib import resources as importlib_resources
from pathlib import Path
from typing import Any

import numpy as np

from sim._fields import Fields, ScenarioError
from sim.terrain import build_elevation, build_fuel_types, build_resources

__all__ = [
    "CASES",
    "SPREADS",
    "AirspaceSpec",
    "DropType",
    "FireParams",
    "FuelType",
    "ResourceArea",
    "Scenario",
    "ScenarioError",
    "SensorSpec",
    "SpreadClass",
    "SuppressionSpec",
    "Timeline",
    "UncertaintySpec",
    "WindShift",
    "WindSpec",
    "load_case",
    "load_scenario",
]

SPREADS = ("slow", "moderate", "rapid", "ultrarapid")
CASES = (1, 2, 3, 4)


@dataclass(frozen=True)
class Timeline:
    minutes: int
    drones_on_station_min: int
    helicopter_on_station_min: int
    drop_every_min: int
    second_helicopter_delay_min: int

    def is_drop_minute(self, t: int, on_station_min: int | None = None) -> bool:
        """True when a helicopter on station since ``on_station_min`` drops at minute ``t``."""
        start = self.helicopter_on_station_min if on_station_min is None else on_station_min
        return start <= t < self.minutes and (t - start) % self.drop_every_min == 0

    def drop_minutes(self) -> list[int]:
        return [t for t in range(self.minutes) if self.is_drop_minute(t)]


@dataclass(frozen=True)
class SpreadClass:
    name: str
    p0: float
    wind_factor: float
    containment_window: int


@dataclass(frozen=True)
class WindShift:
    t_min: int
    delta_min_deg: float
    delta_max_deg: float
    random_sign: bool


@dataclass(frozen=True)
class WindSpec:
    direction_from_deg: float
    speed_mps: float
    direction_sd_deg: float
    speed_sd_mps: float
    reversion_per_min: float
    max_speed_mps: float
    shifts: tuple[WindShift, ...] = ()


@dataclass(frozen=True)
class FireParams:
    alpha: int
    diagonal_factor: float
    wind_c1: float
    wind_c2: float
    slope_a_per_deg: float
    ignition: tuple[tuple[int, int], ...]


@dataclass(frozen=True)
class FuelType:
    name: str
    min: int
    max: int
    spread_factor: float

    @property
    def mean(self) -> float:
        return (self.min + self.max) / 2


@dataclass(frozen=True)
class ResourceArea:
    """A high-value area: a rectangle of cells (inclusive bounds) worth ``value`` extra each."""

    name: str
    rows: tuple[int, int]
    cols: tuple[int, int]
    value: float

    @property
    def centre(self) -> tuple[float, float]:
        return ((self.rows[0] + self.rows[1]) / 2, (self.cols[0] + self.cols[1]) / 2)


@dataclass(frozen=True)
class DropType:
    """One bucket drop: cell offsets (drow, dcol) from the aim point, full and partial."""

    name: str
    kind: str  # "point" | "line"
    axis_deg: float | None  # bearing of a line drop's line; None for point drops
    full: np.ndarray  # (n, 2) int offsets
    partial: np.ndarray  # (m, 2) int offsets


@dataclass(frozen=True)
class SuppressionSpec:
    gamma_full: int
    gamma_partial: int
    p_partial: float
    water_source_bearing_deg: float
    drops: tuple[DropType, ...]

    def drop_index(self, name: str) -> int:
        for i, drop in enumerate(self.drops):
            if drop.name == name:
                return i
        raise KeyError(name)


@dataclass(frozen=True)
class AirspaceSpec:
    rows: int
    cols: int
    levels: int
    cell_m: float
    level0_alt_m: float
    drone_start: tuple[tuple[int, int, int], ...]
    keepout_m: float  # D_m: drones stay this far from the helicopter's axis of advance
    separation_m: float  # D_u: drones stay this far apart

    def altitude_m(self, level: int | float) -> float:
        return self.level0_alt_m + level * self.cell_m


@dataclass(frozen=True)
class SensorSpec:
    fov_deg: float
    full_capture_alt_m: float
    capture_exponent: float
    en_route_samples: int


@dataclass(frozen=True)
class UncertaintySpec:
    rate_per_min: float
    length_m: float


@dataclass(frozen=True, eq=False)
class Scenario:
    """Everything static about an incident. Arrays are read-only."""

    key: str  # stable identity used for seeding, e.g. "case1" or the file stem
    name: str
    description: str
    source: str
    rows: int
    cols: int
    cell_m: float
    origin: tuple[float, float, float]  # lat, lon, alt_m of the north-west corner
    timeline: Timeline
    spread: SpreadClass
    spreads: dict[str, SpreadClass]
    wind: WindSpec
    fire: FireParams
    fuel_types: tuple[FuelType, ...]
    belief_fuel: str
    elevation: np.ndarray  # (rows, cols) metres
    fuel_type_map: np.ndarray  # (rows, cols) index into fuel_types
    fuel_map: np.ndarray | None  # (rows, cols) fixed fuel from a file, else drawn per episode
    resources: np.ndarray  # (rows, cols) value of each cell
    areas: tuple[ResourceArea, ...]
    suppression: SuppressionSpec
    airspace: AirspaceSpec
    sensor: SensorSpec
    uncertainty: UncertaintySpec
    raw: dict[str, Any] = field(repr=False, default_factory=dict)

    @property
    def shape(self) -> tuple[int, int]:
        return (self.rows, self.cols)

    @property
    def fire_origin(self) -> tuple[float, float]:
        """IA_O: the centroid of the ignition cells, in (row, col)."""
        cells = np.asarray(self.fire.ignition, dtype=float)
        return (float(cells[:, 0].mean()), float(cells[:, 1].mean()))

    def with_spread(self, spread: str) -> Scenario:
        if spread not in self.spreads:
            raise ScenarioError(self.source, "fire.spread", f"unknown spread class {spread!r}")
        return _replace(self, spread=self.spreads[spread])


def _replace(scenario: Scenario, **changes: Any) -> Scenario:
    from dataclasses import replace

    return replace(scenario, **changes)


# ---------------------------------------------------------------- loading


def _defaults() -> dict[str, Any]:
    text = importlib_resources.files("sim").joinpath("data/defaults.toml").read_text()
    return tomllib.loads(text)


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def load_case(case: int, spread: str | None = None) -> Scenario:
    """One of the paper's cases 1-4 (case 4: the 2007 Makaha Valley fire)."""
    if case not in CASES:
        raise ScenarioError("--case", "case", f"must be one of 1, 2, 3, 4, got {case!r}")
    path = importlib_resources.files("sim").joinpath(f"data/scenarios/case{case}.toml")
    with importlib_resources.as_file(path) as real:
        return load_scenario(real, spread=spread, key=f"case{case}")


def load_scenario(path: str | Path, spread: str | None = None, key: str | None = None) -> Scenario:
    """Load and validate a scenario file; ``spread`` overrides its ``fire.spread``."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ScenarioError(path, "<file>", f"cannot be read: {exc.strerror or exc}") from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(path, "<file>", f"is not valid TOML: {exc}") from exc
    return scenario_from_dict(data, source=path, spread=spread, key=key or path.stem)


def scenario_from_dict(
    data: dict[str, Any], source: str | Path, spread: str | None = None, key: str | None = None
) -> Scenario:
    merged = _merge(_defaults(), data)
    top = Fields(merged, source)
    meta = top.sub("scenario", {})
    grid = top.sub("grid")
    rows = grid.integer("rows", lo=10, hi=2000)
    cols = grid.integer("cols", lo=10, hi=2000)
    cell_m = grid.number("cell_m", lo=0.1, hi=100.0)
    origin = top.sub("origin")
    lat = origin.number("lat", lo=-90.0, hi=90.0)
    lon = origin.number("lon", lo=-180.0, hi=180.0)
    alt = origin.number("alt_m", lo=-500.0, hi=9000.0)

    timeline = _timeline(top.sub("timeline"))
    fire_tab = top.sub("fire")
    spreads = _spreads(top.sub("spread"))
    spread_name = spread if spread is not None else fire_tab.string("spread")
    if spread_name not in spreads:
        field_name = "--spread" if spread is not None else "fire.spread"
        raise ScenarioError(
            source, field_name, f"must be one of {', '.join(spreads)}, got {spread_name!r}"
        )
    fire = FireParams(
        alpha=fire_tab.integer("alpha", lo=1, hi=100),
        diagonal_factor=fire_tab.number("diagonal_factor", lo=0.0, hi=1.0),
        wind_c1=fire_tab.number("wind_c1", lo=0.0, hi=1.0),
        wind_c2=fire_tab.number("wind_c2", lo=0.0, hi=1.0),
        slope_a_per_deg=fire_tab.number("slope_a_per_deg", lo=0.0, hi=1.0),
        ignition=tuple(fire_tab.cells("ignition", rows, cols)),  # type: ignore[arg-type]
    )
    fuel_tab = top.sub("fuel")
    fuel_types = _fuel_types(fuel_tab)
    elevation = build_elevation(top.sub("terrain"), rows, cols, cell_m)
    fuel_type_map, fuel_map = build_fuel_types(fuel_tab, fuel_types, elevation)
    res_tab = top.sub("resources")
    areas = _areas(res_tab, rows, cols)
    resources = build_resources(res_tab, areas, rows, cols)
    for arr in (elevation, fuel_type_map, resources, fuel_map):
        if arr is not None:
            arr.setflags(write=False)
    return Scenario(
        key=key or Path(str(source)).stem,
        name=meta.string("name", key or Path(str(source)).stem),
        description=meta.string("description", ""),
        source=str(source),
        rows=rows,
        cols=cols,
        cell_m=cell_m,
        origin=(lat, lon, alt),
        timeline=timeline,
        spread=spreads[spread_name],
        spreads=spreads,
        wind=_wind(top.sub("wind"), timeline.minutes),
        fire=fire,
        fuel_types=fuel_types,
        belief_fuel=fuel_tab.string("belief", choices=("mean", "exact")),
        elevation=elevation,
        fuel_type_map=fuel_type_map,
        fuel_map=fuel_map,
        resources=resources,
        areas=areas,
        suppression=_suppression(top.sub("suppression")),
        airspace=_airspace(top.sub("airspace")),
        sensor=_sensor(top.sub("sensor")),
        uncertainty=_uncertainty(top.sub("uncertainty")),
        raw=merged,
    )


def _timeline(t: Fields) -> Timeline:
    minutes = t.integer("minutes", lo=1, hi=24 * 60)
    timeline = Timeline(
        minutes=minutes,
        drones_on_station_min=t.integer("drones_on_station_min", lo=0, hi=minutes),
        helicopter_on_station_min=t.integer("helicopter_on_station_min", lo=0, hi=minutes),
        drop_every_min=t.integer("drop_every_min", lo=2, hi=minutes),
        second_helicopter_delay_min=t.integer("second_helicopter_delay_min", lo=0, hi=minutes),
    )
    return timeline


def _spreads(s: Fields) -> dict[str, SpreadClass]:
    out = {}
    for name in s.table:
        c = s.sub(name)
        out[name] = SpreadClass(
            name=name,
            p0=c.number("p0", lo=0.0, hi=1.0, lo_open=True),
            wind_factor=c.number("wind_factor", lo=0.0, hi=10.0),
            containment_window=c.integer("containment_window", lo=1, hi=20),
        )
    if not out:
        raise s.error("", "must define at least one spread class")
    return out


def _wind(w: Fields, minutes: int) -> WindSpec:
    shifts = []
    for s in w.subs("shift"):
        lo = s.number("delta_min_deg", lo=-360.0, hi=360.0)
        hi = s.number("delta_max_deg", lo=-360.0, hi=360.0)
        if hi < lo:
            raise s.error("delta_max_deg", f"must be >= delta_min_deg ({lo:g}), got {hi:g}")
        shifts.append(
            WindShift(
                t_min=s.integer("t_min", lo=0, hi=minutes),
                delta_min_deg=lo,
                delta_max_deg=hi,
                random_sign=s.boolean("random_sign", False),
            )
        )
    max_speed = w.number("max_speed_mps", lo=0.0, hi=60.0)
    return WindSpec(
        direction_from_deg=w.number("direction_from_deg", lo=0.0, hi=360.0),
        speed_mps=w.number("speed_mps", lo=0.0, hi=max_speed),
        direction_sd_deg=w.number("direction_sd_deg", lo=0.0, hi=180.0),
        speed_sd_mps=w.number("speed_sd_mps", lo=0.0, hi=20.0),
        reversion_per_min=w.number("reversion_per_min", lo=0.0, hi=1.0),
        max_speed_mps=max_speed,
        shifts=tuple(shifts),
    )


def _fuel_types(f: Fields) -> tuple[FuelType, ...]:
    types = []
    for t in f.subs("type"):
        lo = t.integer("min", lo=0, hi=10_000)
        hi = t.integer("max", lo=0, hi=10_000)
        if hi < lo:
            raise t.error("max", f"must be >= min ({lo}), got {hi}")
        types.append(FuelType(t.string("name"), lo, hi, t.number("spread_factor", lo=0.0, hi=10.0)))
    if not types:
        raise f.error("type", "must list at least one fuel type")
    names = [t.name for t in types]
    if len(set(names)) != len(names):
        raise f.error("type", f"fuel type names must be unique, got {names}")
    return tuple(types)


def _areas(r: Fields, rows: int, cols: int) -> tuple[ResourceArea, ...]:
    areas = []
    for a in r.subs("area"):
        corners = a.cells("corners", rows, cols)
        if len(corners) != 2 or corners[1][0] < corners[0][0] or corners[1][1] < corners[0][1]:
            raise a.error("corners", "must be [[north row, west col], [south row, east col]]")
        (r0, c0), (r1, c1) = corners
        areas.append(
            ResourceArea(
                name=a.string("name", f"area{len(areas) + 1}"),
                rows=(r0, r1),
                cols=(c0, c1),
                value=a.number("value", lo=0.0),
            )
        )
    return tuple(areas)


def _suppression(s: Fields) -> SuppressionSpec:
    drops = []
    for d in s.subs("drop"):
        kind = d.string("kind", choices=("point", "line"))
        axis = d.number("axis_deg", lo=0.0, hi=360.0) if kind == "line" else None
        full, partial = _pattern(d)
        drops.append(DropType(d.string("name"), kind, axis, full, partial))
    if not drops:
        raise s.error("drop", "must list at least one drop type")
    return SuppressionSpec(
        gamma_full=s.integer("gamma_full", lo=0, hi=10_000),
        gamma_partial=s.integer("gamma_partial", lo=0, hi=10_000),
        p_partial=s.number("p_partial", lo=0.0, hi=1.0),
        water_source_bearing_deg=s.number("water_source_bearing_deg", lo=0.0, hi=360.0),
        drops=tuple(drops),
    )


def _pattern(d: Fields) -> tuple[np.ndarray, np.ndarray]:
    lines = d.raw("pattern")
    if not isinstance(lines, list) or not lines or not all(isinstance(x, str) for x in lines):
        raise d.error("pattern", "must be a non-empty list of strings of '#', '+', 'O', '.'")
    if len({len(x) for x in lines}) != 1 or set("".join(lines)) - set("#+O."):
        raise d.error("pattern", "rows must be equally long and use only '#', '+', 'O', '.'")
    grid = np.array([list(x) for x in lines])
    aim = np.argwhere(grid == "O")
    if len(aim) != 1:
        raise d.error("pattern", f"must mark exactly one aim point 'O', found {len(aim)}")
    full = np.argwhere((grid == "#") | (grid == "O")) - aim[0]
    partial = np.argwhere(grid == "+") - aim[0]
    for arr in (full, partial):
        arr.setflags(write=False)
    return full, partial


def _airspace(a: Fields) -> AirspaceSpec:
    rows = a.integer("rows", lo=1, hi=1000)
    cols = a.integer("cols", lo=1, hi=1000)
    levels = a.integer("levels", lo=1, hi=100)
    start = a.cells("drone_start", rows, cols, width=3)
    for i, cell in enumerate(start):
        if not 0 <= cell[2] < levels:
            raise a.error(f"drone_start[{i}]", f"level must be in [0, {levels - 1}], got {cell[2]}")
    if len(start) != 2 or start[0] == start[1]:
        raise a.error("drone_start", "must give two different cells, one per drone")
    separation = a.number("separation_m", lo=0.0)
    keepout = a.number("keepout_m", lo=0.0)
    if keepout <= separation:
        raise a.error(
            "keepout_m", f"must exceed separation_m ({separation:g}): the paper requires D_m > D_u"
        )
    return AirspaceSpec(
        rows=rows,
        cols=cols,
        levels=levels,
        cell_m=a.number("cell_m", lo=1.0, hi=1000.0),
        level0_alt_m=a.number("level0_alt_m", lo=1.0, hi=1000.0),
        drone_start=tuple(start),  # type: ignore[arg-type]
        keepout_m=keepout,
        separation_m=separation,
    )


def _sensor(s: Fields) -> SensorSpec:
    return SensorSpec(
        fov_deg=s.number("fov_deg", lo=1.0, hi=170.0),
        full_capture_alt_m=s.number("full_capture_alt_m", lo=0.0, lo_open=True),
        capture_exponent=s.number("capture_exponent", lo=0.0, hi=10.0),
        en_route_samples=s.integer("en_route_samples", lo=0, hi=10),
    )


def _uncertainty(u: Fields) -> UncertaintySpec:
    return UncertaintySpec(
        rate_per_min=u.number("rate_per_min", lo=0.0, hi=1.0),
        length_m=u.number("length_m", lo=0.0, lo_open=True),
    )
