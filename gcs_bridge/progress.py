"""A progress bar over simulated minutes (rich), quiet when not on a terminal."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn


@contextmanager
def minute_progress(minutes: int, disabled: bool = False) -> Iterator[Callable[[Any], None]]:
    """Yields ``advance(record)``; shows burning cells and destruction as it goes."""
    if disabled:
        yield lambda record: None
        return
    progress = Progress(
        TextColumn("[bold]t = {task.completed:>3} min"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[status]}"),
        TimeRemainingColumn(),
        transient=False,
        disable=not sys.stderr.isatty() and not sys.stdout.isatty(),
    )
    with progress:
        task = progress.add_task("run", total=minutes, status="")

        def advance(record: Any) -> None:
            m = record.metrics
            progress.update(
                task,
                advance=1,
                status=f"{m['burning_cells']} burning, {m['resources_destroyed']:.0f} destroyed",
            )

        yield advance
