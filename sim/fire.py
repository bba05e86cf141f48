"""The stochastic fire step, the paper's equations (2)-(5), on one map or a batch.

At minute t every burning cell with fuel keeps burning with probability delta(x) and burns
alpha units; a burning cell with no fuel goes out; a cell with fuel that does not burn
ignites with probability delta(x) (1 - prod over its 8 neighbours of (1 - p(x, x') B(x'))).
delta is 0 on fully and P_partial on partially suppressed cells in a drop minute and 1
otherwise; beta (gamma_F or gamma_P) is removed from their fuel (see :mod:`sim.drops`).

The step is compiled with numba and touches only the bounding box of the burning cells
(plus one cell), drawing a uniform number only for cells that can change: cells far from
the fire cannot, so a small fire on a large grid costs little. States carry a leading batch
dimension when the planners propagate many copies at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from sim.kernels import OFFSETS

__all__ = ["FireState", "Suppression", "propagate", "step"]


@dataclass(frozen=True, slots=True)
class Suppression:
    """One minute's suppression: ``delta`` (float) and ``beta`` (int fuel removed), (..., H, W)."""

    delta: np.ndarray
    beta: np.ndarray


@dataclass(frozen=True, slots=True)
class FireState:
    """The fire on one map (H, W) or a batch (B, H, W).

    ``burning`` is W(x) (or B(x) for a belief), ``fuel`` F(x) as int16, ``ignited`` whether
    the cell has ever burned (for resources destroyed and burned-out counts).
    """

    burning: np.ndarray
    fuel: np.ndarray
    ignited: np.ndarray

    @classmethod
    def ignite(cls, fuel: np.ndarray, cells: list[tuple[int, int]] | np.ndarray) -> FireState:
        burning = np.zeros(fuel.shape, dtype=bool)
        idx = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        burning[..., idx[:, 0], idx[:, 1]] = True
        burning &= fuel > 0
        return cls(burning, fuel.astype(np.int16, copy=True), burning.copy())

    def copy(self) -> FireState:
        return FireState(self.burning.copy(), self.fuel.copy(), self.ignited.copy())

    def batch(self, n: int) -> FireState:
        """``n`` copies of a single map as a batch (n, H, W)."""
        return FireState(
            np.repeat(self.burning[None], n, axis=0),
            np.repeat(self.fuel[None], n, axis=0),
            np.repeat(self.ignited[None], n, axis=0),
        )

    def __getitem__(self, i: int | slice | np.ndarray) -> FireState:
        return FireState(self.burning[i], self.fuel[i], self.ignited[i])

    @property
    def burned(self) -> np.ndarray:
        """Burned-out (or suppressed) cells: have burned, no longer burning."""
        return self.ignited & ~self.burning


def _batched(
    state: FireState, q: np.ndarray, suppression: Suppression | None
) -> tuple[bool, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(single, burning, fuel, ignited, delta, beta) as (B, H, W) arrays for the kernels."""
    single = state.burning.ndim == 2
    burning = state.burning[None] if single else state.burning
    fuel = state.fuel[None] if single else state.fuel
    ignited = state.ignited[None] if single else state.ignited
    if q.shape != (8, *burning.shape[1:]):
        raise ValueError(f"q has shape {q.shape}, expected (8, {burning.shape[1:]})")
    if suppression is None:
        return single, burning, fuel, ignited, np.ones((1, 1, 1)), np.zeros((1, 1, 1), np.int16)
    delta = np.ascontiguousarray(np.broadcast_to(suppression.delta, burning.shape), np.float64)
    beta = np.ascontiguousarray(np.broadcast_to(suppression.beta, burning.shape), np.int16)
    return single, burning, fuel, ignited, delta, beta


def _unbatched(single: bool, burning, fuel, ignited) -> FireState:
    if single:
        return FireState(burning[0], fuel[0], ignited[0])
    return FireState(burning, fuel, ignited)


def step(
    state: FireState,
    q: np.ndarray,
    alpha: int,
    rng: np.random.Generator,
    suppression: Suppression | None = None,
) -> FireState:
    """One minute of fire: a new state, ``state`` untouched. ``q`` is 1 - p, (8, H, W)."""
    single, burning, fuel, ignited, delta, beta = _batched(state, q, suppression)
    out_b, out_f, out_i = burning.copy(), fuel.copy(), ignited.copy()
    has_delta = suppression is not None
    _step_kernel(burning, fuel, q, int(alpha), delta, has_delta, rng, out_b, out_f, out_i)
    if has_delta:
        out_f = np.maximum(out_f - beta, 0).astype(np.int16)
    return _unbatched(single, out_b, out_f, out_i)


@numba.njit(cache=True, nogil=True)
def _step_kernel(burning, fuel, q, alpha, delta, has_delta, rng, out_b, out_f, out_i):
    nmaps, rows, cols = burning.shape
    offsets = OFFSETS
    for b in range(nmaps):
        rmin, rmax, cmin, cmax = rows, -1, cols, -1
        for i in range(rows):
            for j in range(cols):
                if burning[b, i, j]:
                    rmin = min(rmin, i)
                    rmax = max(rmax, i)
                    cmin = min(cmin, j)
                    cmax = max(cmax, j)
        if rmax < 0:
            continue
        for i in range(max(rmin - 1, 0), min(rmax + 2, rows)):
            for j in range(max(cmin - 1, 0), min(cmax + 2, cols)):
                f = fuel[b, i, j]
                if f <= 0:
                    out_b[b, i, j] = False
                    continue
                d = delta[b, i, j] if has_delta else 1.0
                if burning[b, i, j]:
                    out_f[b, i, j] = max(f - alpha, 0)
                    if d < 1.0:
                        out_b[b, i, j] = d > 0.0 and rng.random() < d
                    continue
                prod = 1.0
                for k in range(8):
                    ni = i + offsets[k, 0]
                    nj = j + offsets[k, 1]
                    if 0 <= ni < rows and 0 <= nj < cols and burning[b, ni, nj]:
                        prod *= q[k, i, j]
                p = d * (1.0 - prod)
                if p > 0.0 and rng.random() < p:
                    out_b[b, i, j] = True
                    out_i[b, i, j] = True


def propagate(
    state: FireState,
    q: np.ndarray,
    alpha: int,
    steps: int,
    rng: np.random.Generator,
    suppression: Suppression | None = None,
) -> FireState:
    """``steps`` minutes of :func:`step` in one compiled call, ``suppression`` in the first.

    The same draws as calling :func:`step` ``steps`` times with one ``rng``; used by the
    planners to roll out many small windows without a Python call per minute.
    """
    single, burning, fuel, ignited, delta, beta = _batched(state, q, suppression)
    out_b, out_f, out_i = _propagate_kernel(
        burning, fuel, ignited, q, int(alpha), delta, beta, suppression is not None, steps, rng
    )
    return _unbatched(single, out_b, out_f, out_i)


@numba.njit(cache=True, nogil=True)
def _propagate_kernel(burning, fuel, ignited, q, alpha, delta, beta, has_delta, steps, rng):
    b, f, ig = burning.copy(), fuel.copy(), ignited.copy()
    for s in range(steps):
        out_b, out_f, out_i = b.copy(), f.copy(), ig.copy()
        first = has_delta and s == 0
        _step_kernel(b, f, q, alpha, delta, first, rng, out_b, out_f, out_i)
        if first:
            out_f = np.maximum(out_f - beta, 0).astype(np.int16)
        b, f, ig = out_b, out_f, out_i
    return b, f, ig
