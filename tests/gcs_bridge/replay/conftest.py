"""A real short run folder (25 minutes, Case 1 rapid, both planners) shared by the replay tests,
and copies of it to damage."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from gcs_bridge.cli import main

RUN_ARGS = [
    "run", "--no-mavlink", "--no-zenoh", "--case", "1", "--spread", "rapid", "--minutes", "25",
    "--iterations", "10", "--seed", "0", "--no-progress",
]  # fmt: skip


@pytest.fixture(scope="session")
def short_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished run folder; do not modify it (use ``run_copy``)."""
    out = tmp_path_factory.mktemp("replay") / "run"
    assert main([*RUN_ARGS, "--out", str(out)]) == 0
    return out


@pytest.fixture
def run_copy(short_run: Path, tmp_path: Path) -> Path:
    """A copy of the short run to change."""
    return Path(shutil.copytree(short_run, tmp_path / "run"))
