"""Pictures of a run: the final fuel, fire, belief and resource maps."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from gcs_bridge.mapdraw import (
    BELIEF_COLOUR,
    DRONE_COLOURS,
    FIRE_COLOURS,
    FIRE_LIMITS,
    UNCERTAINTY_CMAP,
    draw_aoa,
    drone_label,
    drone_name,
    drone_on_map,
    map_extent,
    mark_drop_minutes,
    outline,
)
from sim.episode import MinuteRecord
from sim.scenario import Scenario


def final_maps_png(path: Path, scenario: Scenario, record: MinuteRecord, title: str) -> Path:
    """Four panels of the last minute: fuel, fire (truth), belief with drones, resources."""
    truth = record.truth
    fire = np.where(truth.burning, 1, np.where(truth.ignited, 2, 0))
    extent = map_extent(scenario)
    fig, axes = plt.subplots(1, 4, figsize=(16, 4.6), constrained_layout=True)
    panels = [
        ("fuel left", truth.fuel, "YlGn", None),
        ("fire (truth)", fire, FIRE_COLOURS, FIRE_LIMITS),
        ("belief: burning / uncertainty", None, None, None),
        ("resources", scenario.resources, "Purples", None),
    ]
    for ax, (name, data, cmap, lim) in zip(axes, panels, strict=True):
        ax.set_title(name)
        ax.set_xlabel("east (m)")
        if data is not None:
            vmin, vmax = lim if lim else (None, None)
            im = ax.imshow(
                data, cmap=cmap, extent=extent, vmin=vmin, vmax=vmax, interpolation="nearest"
            )
            if lim is None:
                fig.colorbar(im, ax=ax, shrink=0.8)
    axes[0].set_ylabel("south (m)")
    ax = axes[2]
    im = ax.imshow(record.belief.uncertainty, cmap=UNCERTAINTY_CMAP, extent=extent, vmin=0, vmax=1)
    fig.colorbar(im, ax=ax, shrink=0.8, label="uncertainty")
    outline(ax, record.belief.burning, scenario, BELIEF_COLOUR)
    if record.drones is not None:
        for i, pos in enumerate(record.drones):
            x, y = drone_on_map(pos, scenario)
            ax.plot(x, y, "o", color=DRONE_COLOURS[i], ms=9, mec="k")
            ax.annotate(
                drone_label(drone_name(i + 1), pos[2]),
                (x, y),
                xytext=(5, 5),
                textcoords="offset points",
            )
    for segment in record.aoa:
        for a in (axes[1], axes[2]):
            draw_aoa(a, segment, scenario)
    fig.suptitle(title)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def timeline_png(path: Path, rows: list[dict], title: str) -> Path:
    """Resources destroyed, burning cells, ring radius and belief accuracy over time."""
    t = [r["t_min"] for r in rows]
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.6), constrained_layout=True)
    series = [
        ("resources destroyed", "resources_destroyed", None),
        ("burning cells", "burning_cells", None),
        ("ring radius (m)", "ring_radius_m", None),
        ("belief accuracy", "belief_accuracy", "belief_accuracy_burning"),
    ]
    drops = [r["t_min"] for r in rows if r.get("drops")]
    for ax, (name, key, key2) in zip(axes, series, strict=True):
        ax.plot(t, [r[key] for r in rows], label="all cells" if key2 else None)
        if key2:
            ax.plot(t, [r[key2] for r in rows], label="burning cells (IoU)")
            ax.set_ylim(0, 1.05)
            ax.legend(loc="lower left", fontsize=8)
        mark_drop_minutes(ax, drops)
        ax.set_title(name)
        ax.set_xlabel("t (min)")
    fig.suptitle(f"{title}  (blue lines: drops)")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
