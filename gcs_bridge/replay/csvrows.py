"""Reading the run folder's CSV files: rows as dicts, the columns the replay needs checked."""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

from gcs_bridge.replay.errors import ReplayError


def read_rows(file: Path, needs: Sequence[str]) -> list[dict[str, str]]:
    """Every row of ``file``; a :class:`ReplayError` if it cannot be read or lacks a column."""
    try:
        with file.open(newline="") as f:
            reader = csv.DictReader(f)
            missing = [c for c in needs if c not in (reader.fieldnames or ())]
            if missing:
                raise ReplayError(f"{file} has no column {', '.join(missing)}")
            return list(reader)
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ReplayError(f"{file} cannot be read ({exc})") from exc
