"""Writing the frames out: an animated GIF (Pillow) or an MP4 (ffmpeg, when on PATH)."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

import matplotlib.pyplot as plt
from matplotlib.animation import AbstractMovieWriter, FFMpegWriter, PillowWriter

from gcs_bridge.replay.draw import STYLE, FrameFigure
from gcs_bridge.replay.errors import ReplayError
from gcs_bridge.replay.frames import frame_minutes, frames, series
from gcs_bridge.replay.run_folder import RunFolder

__all__ = ["DEFAULT_DPI", "DEFAULT_FPS", "FORMATS", "movie_writer", "render"]

FORMATS = (".gif", ".mp4")
#: frames (simulated minutes) per second: a 120-minute run plays in 15 s
DEFAULT_FPS = 8
#: with the figure's 10 x 3.9 inches: 800 x 312 pixels
DEFAULT_DPI = 80


def movie_writer(out: Path, fps: float) -> AbstractMovieWriter:
    """The writer for ``out``'s format; a :class:`ReplayError` for one we cannot write."""
    suffix = out.suffix.lower()
    if suffix == ".gif":
        return PillowWriter(fps=fps)
    if suffix == ".mp4":
        if shutil.which("ffmpeg") is None:
            raise ReplayError(
                f"{out}: writing MP4 needs ffmpeg on PATH, which is not there; "
                "install ffmpeg or ask for a .gif"
            )
        return FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    raise ReplayError(f"{out}: the output must end in {' or '.join(FORMATS)}, not {suffix!r}")


def render(
    run: RunFolder,
    out: Path,
    *,
    fps: float = DEFAULT_FPS,
    every: int = 1,
    dpi: int = DEFAULT_DPI,
    advance: Callable[[int], None] | None = None,
) -> int:
    """Write the run's animation to ``out``; returns the number of frames.

    ``advance(t)`` is called after each frame (a progress bar)."""
    writer = movie_writer(out, fps)
    with plt.rc_context(STYLE):
        figure = FrameFigure(run, series(run), dpi)
        try:
            with writer.saving(figure.fig, str(out), dpi):
                for frame in frames(run, every):
                    figure.show(frame)
                    writer.grab_frame()
                    if advance is not None:
                        advance(frame.t)
        finally:
            figure.close()
    return len(frame_minutes(len(run.minutes), every))
