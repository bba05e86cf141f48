"""The believed fire perimeter: outer rings of the burning-cell clusters, in WGS84.

A cluster is a set of burning cells connected through edges or corners. Its perimeter
is the outline of its cells with every hole filled (an unburnt island inside belongs to
the fire area, as on a perimeter map). Where two cells of the burning area touch only at
a corner, the two empty cells beside them are counted in, so every outline is a simple
ring and clusters never touch: the perimeter errs on the side of a larger fire.

Rings run counter-clockwise seen from above (RFC 7946's right-hand rule for exterior
rings), vertex by vertex along the cell edges with collinear vertices dropped, and the
first vertex repeated at the end.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from mission.geodesy import FireGrid, IncidentFrame

__all__ = ["perimeter_mask", "perimeter_rings", "rings_to_lonlat"]

#: one ring: (N + 1, 2) grid-corner coordinates (row line, column line), closed
Ring = np.ndarray


def perimeter_mask(burning: np.ndarray) -> np.ndarray:
    """The area inside the perimeter: ``burning`` with holes filled and corner contacts closed."""
    m = np.asarray(burning, dtype=bool).copy()
    while True:
        m = ndimage.binary_fill_holes(m)
        nw, ne, sw, se = m[:-1, :-1], m[:-1, 1:], m[1:, :-1], m[1:, 1:]
        main = nw & se & ~ne & ~sw  # burning on the NW-SE diagonal only
        anti = ne & sw & ~nw & ~se
        if not (main.any() or anti.any()):
            return m
        m[:-1, 1:] |= main
        m[1:, :-1] |= main
        m[:-1, :-1] |= anti
        m[1:, 1:] |= anti


def perimeter_rings(burning: np.ndarray) -> list[Ring]:
    """One closed counter-clockwise ring per cluster, in grid-corner coordinates: corner
    ``(R, C)`` is the north-west corner of cell ``(R, C)``. Largest cluster first."""
    m = np.pad(perimeter_mask(burning), 1)
    # directed cell edges with the area on their left (x east = column, y north = -row)
    inside = m[1:-1, 1:-1]
    starts: list[np.ndarray] = []
    ends: list[np.ndarray] = []
    r, c = np.nonzero(inside & ~m[:-2, 1:-1])  # north edge, westward
    starts.append(np.stack([r, c + 1], 1))
    ends.append(np.stack([r, c], 1))
    r, c = np.nonzero(inside & ~m[2:, 1:-1])  # south edge, eastward
    starts.append(np.stack([r + 1, c], 1))
    ends.append(np.stack([r + 1, c + 1], 1))
    r, c = np.nonzero(inside & ~m[1:-1, :-2])  # west edge, southward
    starts.append(np.stack([r, c], 1))
    ends.append(np.stack([r + 1, c], 1))
    r, c = np.nonzero(inside & ~m[1:-1, 2:])  # east edge, northward
    starts.append(np.stack([r + 1, c + 1], 1))
    ends.append(np.stack([r, c + 1], 1))
    nxt = {
        (int(a), int(b)): (int(e), int(f))
        for (a, b), (e, f) in zip(np.concatenate(starts), np.concatenate(ends), strict=True)
    }
    rings: list[Ring] = []
    while nxt:
        first = min(nxt)  # the north-west-most corner: a convex corner, never collinear
        ring = [first]
        at = nxt.pop(first)
        while at != first:
            ring.append(at)
            at = nxt.pop(at)
        rings.append(_drop_collinear(np.array(ring, dtype=float)))
    rings.sort(key=lambda g: -abs(_shoelace(g)))
    return rings


def _drop_collinear(ring: np.ndarray) -> Ring:
    prev, nxt = np.roll(ring, 1, axis=0), np.roll(ring, -1, axis=0)
    a, b = ring - prev, nxt - ring
    turn = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    kept = ring[turn != 0]
    return np.vstack([kept, kept[:1]])


def _shoelace(ring: Ring) -> float:
    """Signed area in cells of a closed ring in (row, col) corners (positive: counter-clockwise
    seen from above)."""
    x, y = ring[:, 1], -ring[:, 0]
    return 0.5 * float(np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))


def ring_cells(ring: Ring) -> float:
    """The number of cells a ring encloses."""
    return abs(_shoelace(ring))


def rings_to_lonlat(
    rings: list[Ring], *, origin: tuple[float, float, float], rows: int, cols: int, cell_m: float
) -> list[list[list[float]]]:
    """Rings as ``[[lon, lat], ...]`` (RFC 7946 order) of the incident whose fire grid's
    north-west corner is ``origin`` (lat, lon, alt_m)."""
    frame = IncidentFrame(*origin, fire=FireGrid(rows, cols, cell_m))
    out = []
    for ring in rings:
        # corner (R, C) is at continuous grid coordinate (R - 0.5, C - 0.5)
        lat, lon = frame.fire_to_geodetic(ring[:, 0] - 0.5, ring[:, 1] - 0.5)
        out.append(
            [[round(float(o), 7), round(float(a), 7)] for o, a in zip(lon, lat, strict=True)]
        )
    return out
