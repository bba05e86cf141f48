"""The fence guard's shortcuts give the answers of sampling every step against every limit
with numpy: a guard that leaves out the limits its known clearances put out of reach, and
computes the others on floats, stops the vehicle exactly where sampling all of them does."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mission.geometry import buffer_segment
from sim.vehicle.fence import BREACH_NONE, FenceGuard


def _sampled_everywhere(guard: FenceGuard, p0: np.ndarray, p1: np.ndarray):
    """The guard's rule sampled against every limit with numpy, every step (no shortcut)."""
    length = float(np.linalg.norm(p1 - p0))
    n = max(2, math.ceil(length / max(0.25, guard.stop_m / 2.0)) + 1)
    t = np.linspace(0.0, 1.0, n)
    c, kind = guard.clearance(p0 + t[:, None] * (p1 - p0))
    if c[0] < 0.0:
        return (p1, BREACH_NONE) if c[-1] >= c[0] - 1e-9 else (p0, int(kind[-1]))
    bad = np.flatnonzero(c < 0.0)
    if len(bad) == 0:
        return p1, BREACH_NONE
    k = int(bad[0])
    lo, hi = t[k - 1], t[k]
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        if guard.clearance(p0 + mid * (p1 - p0))[0][0] >= 0.0:
            lo = mid
        else:
            hi = mid
    return p0 + lo * (p1 - p0), int(kind[k])


@st.composite
def fences(draw):
    """A keep-out stadium or two (six vertices per end, as the advisories'), sometimes a
    random polygon, inside a square operating area, and sometimes an altitude limit."""
    excl = []
    for _ in range(draw(st.integers(1, 2))):
        mm = st.integers(-60_000, 60_000).map(lambda v: v / 1000.0)  # millimetres
        a, b = (np.array(draw(st.tuples(mm, mm))) for _ in "ab")
        excl.append(buffer_segment(a, b, draw(st.floats(5.0, 40.0)), arc_vertices=6))
    if draw(st.booleans()):
        n = draw(st.integers(3, 12))
        # whole hundredths of a radian, all different: no degenerate (subnormal) edges
        turns = st.lists(st.integers(0, 628), min_size=n, max_size=n, unique=True)
        ang = np.sort(np.array(draw(turns))) / 100.0
        r = np.array(draw(st.lists(st.integers(50, 500), min_size=n, max_size=n))) / 10.0
        excl.append(np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1))
    incl = [draw(st.floats(90.0, 200.0)) * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)]
    max_alt = draw(st.one_of(st.none(), st.floats(20.0, 80.0)))
    return excl, incl, max_alt, draw(st.sampled_from([0.5, 1.0, 2.0]))


@settings(max_examples=150, deadline=None)
@given(
    fences(),
    st.tuples(st.floats(-80, 80), st.floats(-80, 80), st.floats(0, 60)),
    st.lists(
        st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(-1, 1)), min_size=1, max_size=80
    ),
)
def test_the_guard_stops_where_sampling_every_limit_every_step_does(fence, start, moves):
    excl, incl, max_alt, stop_m = fence
    guard = FenceGuard(excl, incl, max_alt, stop_m=stop_m)
    reference = FenceGuard(excl, incl, max_alt, stop_m=stop_m)
    p = np.array(start, dtype=float)
    for move in moves:  # a walk that starts anywhere, also inside a keep-out, and is stopped
        q = p + np.array(move)
        got = guard.limit(p, q)
        want = _sampled_everywhere(reference, p, q)
        assert np.array_equal(got[0], want[0]) and got[1] == want[1]
        p = got[0]


def test_inside_a_fresh_keep_out_only_that_keep_out_is_sampled(monkeypatch):
    far = buffer_segment(np.array([150.0, -80.0]), np.array([250.0, 80.0]), 31.1)
    inside = buffer_segment(np.array([0.0, -80.0]), np.array([0.0, 80.0]), 31.1)
    box = 400.0 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)
    guard = FenceGuard([inside, far], [box], 120.0)
    sampled: list[int] = []
    real = guard._one_floats
    monkeypatch.setattr(
        guard, "_one_floats", lambda pts, xyz, i: sampled.append(i) or real(pts, xyz, i)
    )
    p = np.array([5.0, 0.0, 30.0])
    for _ in range(20):  # flying out of the keep-out, 0.5 m a step
        p = guard.limit(p, p + np.array([0.5, 0.0, 0.0]))[0]
    assert sampled[:4] == [0, 1, 2, 3]  # the first step knows nothing yet
    assert set(sampled[4:]) == {0}
    assert p[0] == 15.0
