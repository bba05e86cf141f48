"""Hard limits on the drones' moves: the helicopter's keep-outs and drones that are held.

While a drop is advised (from ``advisory_lead_min`` minutes before it until it falls) the
keep-out around its axis of advance stands, and it is a hard rule, not only the paper's
penalty P_m: a move that ends within the keep-out band of an axis, or whose straight path
passes within it, is pruned as a move off the airspace is. The band is D_m
(``airspace.keepout_m``) plus ``margin_m``, so that a drone flying the move as a MAVLink
vehicle also stays clear of the fence polygon uploaded around the axis (whose arcs reach a
little beyond D_m and which the vehicle will not approach closer than its fence margin). A
drone already inside the band may only move out of it: horizontally, getting farther from the
nearest axis all along its path by at least ``ESCAPE_SLOPE`` (sin 15 deg) metres per metre; if
it cannot, it may hold or change level. The slope is what the vehicle's fence needs: the
exclusion polygon (:func:`mission.aoa_exclusion`, six vertices per end) has its edges within
15 deg of the true buffer's, and a vehicle inside a fence is let move only where it gets no
deeper into the fence it is deepest in. A drone that is *held* (its vehicle lost) may only
hover.

The rule binds the drop minute too: a drone inside the band may only make the moves from which
it can still be clear of the band when the drop falls (with the other drone, apart), when
such moves exist, and :meth:`MoveRules.clearable` tells the suppression side whether the drones can
clear an axis in time at all, so that no drop is advised whose keep-out they cannot leave
(:mod:`planners.hierarchical`). A drone clear of the band at the advisory stays clear: its moves
keep their whole path out of the band.

:class:`MoveRules` is consulted only when one of these applies, so without an active
keep-out or a held drone the planner's moves are exactly those of :mod:`sim.airspace`.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

from sim.airspace import (
    MOVES,
    N_MOVES,
    Position,
    centre_on_fire_grid,
    distance_to_aoa_m,
    joint_index,
    move,
    path_distance_to_aoa_m,
    segment_distance,
    split_joint,
    valid_joint_actions,
    valid_moves,
)
from sim.drops import AOA, Drop
from sim.scenario import AirspaceSpec, Scenario

__all__ = ["ESCAPE_SLOPE", "HOVER", "Feasible", "MoveRules"]

HOVER = MOVES.index("hover")
#: metres farther from the axis per metre flown that a drone leaving a keep-out must make
ESCAPE_SLOPE = math.sin(math.radians(15.0))
_ESCAPE_SAMPLES = 20
#: which drops may be advised, given with the drops already chosen for the same minute
Feasible = Callable[[tuple[Drop, ...]], bool]


@dataclass(frozen=True)
class MoveRules:
    """The rules of one decision at minute ``t``.

    ``keepouts`` bind the moves that arrive at minutes up to ``until_depth`` steps ahead
    (the drop minute); ``band_m`` is the keep-out's half-width; ``held[i]`` holds drone i.
    """

    scenario: Scenario
    keepouts: tuple[AOA, ...] = ()
    until_depth: int = 0
    band_m: float = 0.0
    held: tuple[bool, bool] = (False, False)
    _memo: dict[tuple[object, ...], bool] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def key(self, depth: int) -> tuple[object, ...]:
        """What the allowed moves at ``depth`` depend on besides the cells (for caches): how
        many moves are left to clear a keep-out matters while one binds."""
        return (depth if self.fenced(depth) else None, self.keepouts, self.until_depth,
                self.band_m, self.held)

    def fenced(self, depth: int) -> bool:
        """Whether the keep-outs bind the move made at ``depth`` (arriving at depth + 1)."""
        return bool(self.keepouts) and depth + 1 <= self.until_depth

    def binds(self, depth: int) -> bool:
        return any(self.held) or self.fenced(depth)

    def joint_actions(self, p1: Position, p2: Position, depth: int) -> list[int]:
        """The joint moves of :func:`sim.airspace.valid_joint_actions` these rules allow."""
        valid = list(_valid_joint(p1, p2, self.scenario.airspace))
        if not self.binds(depth):
            return valid
        ok1, ok2 = self.moves(p1, 0, depth), self.moves(p2, 1, depth)
        kept = [a for a in valid if split_joint(a)[0] in ok1 and split_joint(a)[1] in ok2]
        if kept and self.fenced(depth) and not (self.clear(p1) and self.clear(p2)):
            # a drone in the band: keep the joint moves from which both can be clear in time
            cleared = [a for a in kept if self.clearable(*self.after(p1, p2, a), depth + 1)]
            kept = cleared or kept
        return kept or [joint_index(HOVER, HOVER)]

    @staticmethod
    def after(p1: Position, p2: Position, a: int) -> tuple[Position, Position]:
        m1, m2 = split_joint(a)
        return move(p1, m1), move(p2, m2)

    def clear(self, p: Position) -> bool:
        """Whether ``p`` is out of every keep-out's band (the state the drop minute needs)."""
        key = ("clear", p[:2])
        hit = self._memo.get(key)
        if hit is None:
            hit = self._memo[key] = min(
                distance_to_aoa_m(p, a, self.scenario) for a in self.keepouts
            ) >= self.band_m
        return hit

    def clearable(self, p1: Position, p2: Position, depth: int = 0) -> bool:
        """Whether the drones at ``p1``, ``p2`` before the move at ``depth`` can both be out of
        the band at ``until_depth`` (the drop minute) by moves these rules allow, apart."""
        if depth >= self.until_depth:
            return self.clear(p1) and self.clear(p2)
        if self.clear(p1) and self.clear(p2):
            return True  # their allowed moves keep them out of the band
        key = ("joint", p1, p2, depth)
        if key not in self._memo:
            self._memo[key] = any(
                self.clearable(*self.after(p1, p2, a), depth + 1)
                for a in self.joint_actions(p1, p2, depth)
            )
        return self._memo[key]

    def moves(self, p: Position, drone: int, depth: int) -> set[int]:
        """The single moves drone ``drone`` at ``p`` may make at ``depth``."""
        if self.held[drone]:
            return {HOVER}
        if not self.fenced(depth):
            return set(range(N_MOVES))
        key = ("moves", p)  # fenced moves do not depend on the depth or the drone
        hit = self._memo.get(key)
        if hit is None:
            hit = self._memo[key] = self._fenced_moves(p)
        return hit

    def _fenced_moves(self, p: Position) -> set[int]:
        sc = self.scenario
        everything = set(valid_moves(p, sc.airspace))
        if self.clear(p):
            return {m for m in everything if self.path_clearance(p, move(p, m)) >= self.band_m}
        out = {m for m in everything if move(p, m)[:2] != p[:2] and self.leaves(p, move(p, m))}
        return out or {m for m in everything if move(p, m)[:2] == p[:2]}

    def path_clearance(self, p: Position, q: Position) -> float:
        key = ("path", p[:2], q[:2])
        hit = self._memo.get(key)
        if hit is None:
            hit = self._memo[key] = min(
                path_distance_to_aoa_m(p, q, a, self.scenario) for a in self.keepouts
            )
        return hit

    def leaves(self, p: Position, q: Position) -> bool:
        """Whether the straight path p -> q gets farther from the nearest axis all along, by
        at least ``ESCAPE_SLOPE`` metres per metre flown."""
        key = ("leaves", p[:2], q[:2])
        hit = self._memo.get(key)
        if hit is None:
            hit = self._memo[key] = _leaves(p, q, self.keepouts, self.scenario)
        return hit


@functools.lru_cache(maxsize=1 << 16)
def _valid_joint(p1: Position, p2: Position, spec: AirspaceSpec) -> tuple[int, ...]:
    """valid_joint_actions, kept: the feasibility check of every candidate drop asks it of
    the same cells again and again."""
    return tuple(valid_joint_actions(p1, p2, spec))


#: where along a leaving path its distance to the axes is checked (numpy.linspace's points)
_FRACTIONS = (*(i * (1.0 / _ESCAPE_SAMPLES) for i in range(_ESCAPE_SAMPLES)), 1.0)


def _leaves(p: Position, q: Position, keepouts: tuple[AOA, ...], sc: Scenario) -> bool:
    (ar, ac), (br, bc) = centre_on_fire_grid(p, sc), centre_on_fire_grid(q, sc)
    dr, dc = br - ar, bc - ac
    d = [
        min(segment_distance((ar + f * dr, ac + f * dc), *axis) for axis in keepouts)
        for f in _FRACTIONS
    ]
    need = ESCAPE_SLOPE * (math.sqrt(dr * dr + dc * dc) / _ESCAPE_SAMPLES) * sc.cell_m - 1e-9
    return all((d1 - d0) * sc.cell_m >= need for d0, d1 in itertools.pairwise(d))
