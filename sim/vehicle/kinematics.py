"""Point-mass kinematics: a position chases a target under speed, climb and acceleration limits.

Positions are east, north, up metres from home. The velocity is steered towards the target
with a braking profile (``sqrt(2 a d)``) so the mass stops at the target, horizontally and
vertically independently. Below ``takeoff_m`` above ground the mass climbs vertically
before it moves sideways, as a multirotor takes off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Limits", "State", "norm", "step"]

Vec = NDArray[np.float64]


def norm(v: Vec) -> float:
    """``np.linalg.norm(v)`` of a real vector: the same square root of the same dot product,
    without the argument checks that cost more than the rest of a step of flight."""
    return math.sqrt(v.dot(v))


@dataclass(frozen=True)
class Limits:
    """Motion limits (SI units)."""

    speed: float = 10.0
    """Horizontal speed (m/s)."""
    climb: float = 2.5
    """Climb rate (m/s)."""
    descent: float = 1.5
    """Descent rate (m/s)."""
    accel: float = 2.5
    """Horizontal and vertical acceleration (m/s^2)."""
    takeoff_m: float = 2.0
    """Height below which a climbing vehicle does not move sideways (m)."""


@dataclass(frozen=True)
class State:
    pos: Vec
    vel: Vec


def _approach(offset: Vec, v_max: float, accel: float, dt: float) -> Vec:
    dist = norm(offset)
    if dist < 1e-9:
        return np.zeros_like(offset)
    speed = min(v_max, math.sqrt(2.0 * accel * dist), dist / dt)
    return offset * (speed / dist)


def _limit_change(v: Vec, v_des: Vec, max_change: float) -> Vec:
    dv = v_des - v
    n = norm(dv)
    return v_des if n <= max_change else v + dv * (max_change / n)


def step(state: State, target: Vec, limits: Limits, dt: float) -> State:
    """The state ``dt`` seconds later, chasing ``target``; never below ground (up >= 0)."""
    pos, vel = state.pos, state.vel
    offset = target - pos
    if pos[2] < limits.takeoff_m and target[2] > pos[2] and norm(vel[:2]) < 0.1:
        offset = np.array([0.0, 0.0, offset[2]])
    v_max_z = limits.climb if offset[2] > 0 else limits.descent
    v_des_h = _approach(offset[:2], limits.speed, limits.accel, dt)
    v_des_z = _approach(offset[2:], v_max_z, limits.accel, dt)
    v_h = _limit_change(vel[:2], v_des_h, limits.accel * dt)
    v_z = _limit_change(vel[2:], v_des_z, limits.accel * dt)
    new_vel = np.concatenate([v_h, v_z])
    move = new_vel * dt
    # never overshoot the target along either axis group
    for sl in (slice(0, 2), slice(2, 3)):
        want = norm(offset[sl])
        got = norm(move[sl])
        if got > want:
            move[sl] = offset[sl]
    new_pos = pos + move
    if new_pos[2] < 0.0:
        new_pos[2] = 0.0
        new_vel[2] = 0.0
    return State(new_pos, new_vel)
