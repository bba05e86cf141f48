"""``wildfire-gcs run``: one initial attack, written to an output folder.

For now the drones move in-process and nothing is published (``--no-mavlink`` and
``--no-zenoh`` are what it does); the MAVLink and Zenoh loopback will become the default.
"""

from __future__ import annotations

import argparse
import platform
import signal
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from gcs_bridge.cli._common import (
    CliError,
    add_set_option,
    load_checked,
    overrides_record,
    parse_overrides,
)

SURVEILLANCE = ("uncertainty", "myopic", "none")
SUPPRESSION = ("ldm", "gdm", "firefighting", "immediate", "none")


def register(sub: argparse._SubParsersAction, name: str, help_text: str) -> None:
    p = sub.add_parser(name, help=help_text, description=help_text)
    where = p.add_mutually_exclusive_group()
    where.add_argument("--case", type=int, default=None, help="the paper's case 1-4 (default 1)")
    where.add_argument("--scenario", type=Path, help="a scenario TOML file instead of --case")
    p.add_argument("--spread", default=None, help="slow|moderate|rapid|ultrarapid")
    p.add_argument("--surveillance", default="uncertainty", help="|".join(SURVEILLANCE))
    p.add_argument("--suppression", default="ldm", help="|".join(SUPPRESSION))
    p.add_argument(
        "--perfect-information",
        action="store_true",
        help="the planners see the true fire instead of the drones' belief",
    )
    p.add_argument(
        "--early-dispatch",
        action="store_true",
        help="call a second S-70 when the ring regression predicts an escape",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--minutes", type=int, default=None, help="simulated minutes (default 120)")
    p.add_argument("--iterations", type=int, default=None, help="MCTS iterations per decision")
    p.add_argument("--time-limit", type=float, default=None, help="MCTS seconds per decision")
    p.add_argument("--out", type=Path, default=None, help="output folder (default runs/...)")
    p.add_argument("--no-mavlink", action="store_true", help="drones move in-process")
    p.add_argument("--no-zenoh", action="store_true", help="publish nothing on Zenoh")
    p.add_argument("--zenoh-listen", default=None)
    p.add_argument("--zenoh-connect", default=None)
    p.add_argument("--zenoh-config", type=Path, default=None)
    p.add_argument("--incident", default="demo")
    p.add_argument("--speedup", type=float, default=1.0)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_set_option(p)
    p.set_defaults(handler=run)


def _load(args: argparse.Namespace):
    overrides = parse_overrides(args.overrides)
    return load_checked(args.case, args.scenario, args.spread, overrides)


def _check(args: argparse.Namespace, horizon: int) -> None:
    if args.surveillance not in SURVEILLANCE:
        raise CliError(
            f"--surveillance must be one of {', '.join(SURVEILLANCE)}, got {args.surveillance!r}"
        )
    if args.suppression not in SUPPRESSION:
        raise CliError(
            f"--suppression must be one of {', '.join(SUPPRESSION)}, got {args.suppression!r}"
        )
    if args.seed < 0:
        raise CliError(f"--seed must be >= 0, got {args.seed}")
    if args.minutes is not None and not 1 <= args.minutes <= horizon:
        raise CliError(f"--minutes must be in [1, {horizon}], got {args.minutes}")
    if args.iterations is not None and args.iterations < 1:
        raise CliError(f"--iterations must be >= 1, got {args.iterations}")
    if args.time_limit is not None and args.time_limit <= 0:
        raise CliError(f"--time-limit must be > 0 seconds, got {args.time_limit}")
    if args.speedup <= 0:
        raise CliError(f"--speedup must be > 0, got {args.speedup}")


def _controller(args: argparse.Namespace, scenario: Any):
    if args.surveillance == "none" and args.suppression == "none" and not args.early_dispatch:
        from sim.episode import Idle

        return Idle()
    try:
        from planners import make_controller
    except ImportError as exc:
        raise CliError(f"the planners are not available in this build ({exc})") from exc
    return make_controller(
        scenario,
        args.seed,
        surveillance=args.surveillance,
        suppression=args.suppression,
        perfect_information=args.perfect_information,
        early_dispatch=args.early_dispatch,
        iterations=args.iterations,
        time_limit_s=args.time_limit,
    )


def _settings(args: argparse.Namespace, scenario: Any, minutes: int) -> dict[str, Any]:
    import numpy

    from gcs_bridge import __version__

    return {
        "case": args.case if args.scenario is None else None,
        "scenario": scenario.key,
        "scenario_file": scenario.source,
        "spread": scenario.spread.name,
        "surveillance": args.surveillance,
        "suppression": args.suppression,
        "perfect_information": args.perfect_information,
        "early_dispatch": args.early_dispatch,
        "seed": args.seed,
        "minutes_requested": minutes,
        "iterations": args.iterations,
        "time_limit_s": args.time_limit,
        "mavlink": not args.no_mavlink,
        "zenoh": not args.no_zenoh,
        "incident": args.incident,
        "overrides": overrides_record(scenario.overrides),
        "versions": {
            "wildfire_teaming": __version__,
            "python": platform.python_version(),
            "numpy": numpy.__version__,
        },
        "started_utc": datetime.now(UTC).isoformat(timespec="seconds"),
    }


def run(args: argparse.Namespace) -> int:
    if args.case is None and args.scenario is None:
        args.case = 1
    scenario = _load(args)
    horizon = scenario.timeline.minutes
    _check(args, horizon)
    minutes = args.minutes or horizon
    controller = _controller(args, scenario)
    if not (args.no_mavlink and args.no_zenoh):
        print(
            "note: the MAVLink/Zenoh loopback is not part of `run` yet; "
            "drones move in-process and nothing is published",
            file=sys.stderr,
        )
    out = args.out or Path("runs") / (
        f"{datetime.now(UTC).strftime('%Y%m%dT%H%M%SZ')}-case{args.case or scenario.key}"
        f"-{scenario.spread.name}"
    )
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CliError(f"--out {out}: cannot create the folder ({exc.strerror})") from exc
    from gcs_bridge.output import RunWriter
    from gcs_bridge.progress import minute_progress
    from gcs_bridge.report import final_maps_png, timeline_png
    from sim.episode import run_episode

    writer = RunWriter(out, scenario, _settings(args, scenario, minutes))
    stop = _StopRequest()
    try:
        with stop.installed(), minute_progress(minutes, disabled=args.no_progress) as advance:

            def on_minute(record):
                writer(record)
                advance(record)
                stop.check()

            result = run_episode(
                scenario,
                args.seed,
                controller,
                minutes=minutes,
                perfect_information=args.perfect_information,
                on_minute=on_minute,
            )
    except _Stopped as stopped:
        writer.abort(f"stopped by {stopped.args[0]}")
        minutes_done = 0 if writer.last is None else writer.last.t + 1
        print(f"stopped after {minutes_done} minutes; what was done is in {out}", file=sys.stderr)
        return 130
    writer.finish(result.summary)
    if writer.last is not None:
        title = (
            f"{scenario.name} - {scenario.spread.name} - seed {args.seed} - "
            f"t = {writer.last.t + 1} min - {result.summary['status']}"
        )
        final_maps_png(out / "final_maps.png", scenario, writer.last, title)
        timeline_png(out / "timeline.png", result.timeline, title)
    s = result.summary
    print(
        f"{s['status']}: {s['resources_destroyed']:.0f} resources destroyed, "
        f"{s['burning_cells']} cells burning, ring {s['ring_radius_m']:.1f} m, "
        f"{s['drops']} drops, {s['wall_time_s']:.1f} s"
    )
    print(f"output: {out}")
    return 0


class _Stopped(Exception):
    """SIGINT or SIGTERM arrived: the run stops at the end of the current minute."""


class _StopRequest:
    """Turns SIGINT and SIGTERM into a stop at the next minute boundary.

    The handler only records the signal: raising from it could land inside compiled
    numba code, which cannot unwind a Python exception cleanly.
    """

    def __init__(self) -> None:
        self.signal: str | None = None

    @contextmanager
    def installed(self) -> Iterator[None]:
        previous = {s: signal.signal(s, self._record) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            yield
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)

    def _record(self, signum: int, frame: object) -> None:
        self.signal = signal.Signals(signum).name

    def check(self) -> None:
        if self.signal is not None:
            raise _Stopped(self.signal)
