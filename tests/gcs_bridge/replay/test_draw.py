"""The drawn frame: drones appear in their colours where the frame data puts them."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.colors import to_rgb

from gcs_bridge.replay import load_run, make_frame
from gcs_bridge.replay.draw import STYLE, FrameFigure
from gcs_bridge.replay.frames import series


def pixel(image: np.ndarray, ax, xy) -> np.ndarray:
    """RGB (0-255) of the image pixel under data point ``xy`` of ``ax``."""
    x, y = ax.transData.transform(xy)
    return image[round(image.shape[0] - y), round(x), :3].astype(int)


def colour(name: str) -> np.ndarray:
    return np.round(np.array(to_rgb(name)) * 255).astype(int)


@pytest.fixture
def figure(short_run):
    run = load_run(short_run)
    with plt.rc_context(STYLE):
        fig = FrameFigure(run, series(run), dpi=80)
        yield run, fig
        fig.close()


@pytest.mark.parametrize("t", [6, 15, 24])
def test_drones_are_drawn_in_their_colours_at_their_positions(figure, t):
    run, fig = figure
    frame = make_frame(run, t)
    fig.show(frame)
    image = fig.render()
    assert image.shape[:2] == (312, 800)
    for drone in frame.drones:
        for ax in fig.maps:
            assert np.abs(pixel(image, ax, drone.xy) - colour(drone.colour)).max() <= 12
        dot = pixel(image, fig.alt_ax, (t, drone.altitude_m))
        level = [d.colour for d in frame.drones if d.altitude_m == drone.altitude_m]
        assert min(np.abs(dot - colour(c)).max() for c in level) <= 12  # same height: either


def test_a_drone_is_no_longer_drawn_where_it_was(figure):
    run, fig = figure
    first, later = make_frame(run, 6), make_frame(run, 24)
    moved = [a for a, b in zip(first.drones, later.drones, strict=True) if a.xy != b.xy]
    assert moved
    fig.show(first)
    fig.show(later)  # the overlays of minute 6 are removed
    image = fig.render()
    others = {d.xy for d in later.drones}
    for drone in moved:
        if drone.xy not in others and all(np.hypot(*np.subtract(drone.xy, o)) > 20 for o in others):
            here = pixel(image, fig.belief_ax, drone.xy)
            assert np.abs(here - colour(drone.colour)).max() > 40
