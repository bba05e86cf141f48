"""The planners choose the recorded actions at states from real episodes (tests/planners/golden.py).

The decisions were recorded with the planners of commit 20f39de, before the speed work; the
random streams are unchanged since, so the same seed must give the same action.
"""

from __future__ import annotations

import pytest

from sim.episode import run_episode
from sim.scenario import load_case
from tests.planners.golden import _Recorder, load, suppression_action, surveillance_action

STATES = load()


def _ids(kind: str) -> list[tuple]:
    return [
        pytest.param(s, reward, id=f"case{s.case}-{s.spread}-seed{s.seed}-t{s.t}-{reward}")
        for s in STATES if s.kind == kind for reward in s.decisions
    ]


def test_the_record_covers_both_planners_and_several_episodes():
    kinds = {s.kind for s in STATES}
    assert kinds == {"surveillance", "suppression"}
    assert len({(s.case, s.spread, s.seed) for s in STATES}) >= 5
    assert all(s.burning.any() for s in STATES)


@pytest.mark.slow
@pytest.mark.parametrize(("state", "reward"), _ids("surveillance"))
def test_surveillance_chooses_the_recorded_move(state, reward):
    assert surveillance_action(state, reward) == state.decisions[reward]


@pytest.mark.slow
@pytest.mark.parametrize(("state", "reward"), _ids("suppression"))
def test_suppression_chooses_the_recorded_drops(state, reward):
    assert suppression_action(state, reward) == state.decisions[reward]


def test_the_recorder_keeps_the_views_it_is_asked_for_with_their_helicopters():
    sc = load_case(1, "rapid")
    recorder = _Recorder(sc, 2, (6,), (13,))
    run_episode(sc, 2, recorder, minutes=14)
    kinds = [(kind, view.t, n) for kind, view, n in recorder.views]
    assert kinds == [("surveillance", 6, 0), ("suppression", 13, 1)]
