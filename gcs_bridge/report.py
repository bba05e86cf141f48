"""Pictures of a run: the final fuel, fire, belief and resource maps."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap

from sim.airspace import centre_on_fire_grid
from sim.episode import MinuteRecord
from sim.scenario import Scenario

FIRE_COLOURS = ListedColormap(["#d9e8c5", "#e8451e", "#4a4a4a"])  # unburned, burning, burned


def final_maps_png(path: Path, scenario: Scenario, record: MinuteRecord, title: str) -> Path:
    """Four panels of the last minute: fuel, fire (truth), belief with drones, resources."""
    truth = record.truth
    fire = np.where(truth.burning, 1, np.where(truth.ignited, 2, 0))
    extent = (0, scenario.cols * scenario.cell_m, scenario.rows * scenario.cell_m, 0)
    fig, axes = plt.subplots(1, 4, figsize=(16, 4.6), constrained_layout=True)
    panels = [
        ("fuel left", truth.fuel, "YlGn", None),
        ("fire (truth)", fire, FIRE_COLOURS, (0, 2)),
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
    im = ax.imshow(record.belief.uncertainty, cmap="Oranges", extent=extent, vmin=0, vmax=1)
    fig.colorbar(im, ax=ax, shrink=0.8, label="uncertainty")
    ax.contour(
        record.belief.burning.astype(float),
        levels=[0.5],
        colors="red",
        extent=(0, extent[1], 0, extent[2]),
        origin="upper",
        linewidths=1,
    )
    if record.drones is not None:
        for i, pos in enumerate(record.drones):
            r, c = centre_on_fire_grid(pos, scenario)
            ax.plot(
                (c + 0.5) * scenario.cell_m,
                (r + 0.5) * scenario.cell_m,
                "o",
                color=("tab:blue", "tab:green")[i],
                ms=9,
                mec="k",
            )
            ax.annotate(
                f"U{i + 1} L{pos[2]}",
                ((c + 0.5) * scenario.cell_m, (r + 0.5) * scenario.cell_m),
                xytext=(5, 5),
                textcoords="offset points",
            )
    for segment in record.aoa:
        (r0, c0), (r1, c1) = segment
        for a in (axes[1], axes[2]):
            a.plot(
                [(c0 + 0.5) * scenario.cell_m, (c1 + 0.5) * scenario.cell_m],
                [(r0 + 0.5) * scenario.cell_m, (r1 + 0.5) * scenario.cell_m],
                "b--",
                lw=1.5,
            )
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
        for d in drops:
            ax.axvline(d, color="tab:blue", alpha=0.15, lw=1)
        ax.set_title(name)
        ax.set_xlabel("t (min)")
    fig.suptitle(f"{title}  (blue lines: drops)")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
