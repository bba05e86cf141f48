from __future__ import annotations

import numpy as np
import pytest

from planners.experiments.figures import predicted_ring_curve


def test_dispatch_prediction_of_a_linear_ring_is_exact_once_it_has_three_samples() -> None:
    t = np.arange(121)
    ring = 2.0 + 0.5 * t
    curve = predicted_ring_curve(ring, [15, 20, 25, 30, 35], horizon=120)
    assert np.isnan(curve[:25]).all()
    assert curve[25:] == pytest.approx(np.full(96, 62.0))


def test_dispatch_prediction_uses_only_samples_up_to_each_minute() -> None:
    ring = np.r_[np.full(40, 10.0), np.full(81, 30.0)]
    curve = predicted_ring_curve(ring, [15, 20, 25, 30, 35, 40, 45], horizon=120)
    assert curve[35] == pytest.approx(10.0)  # flat so far
    assert curve[40] > 10.0  # the jump at t = 40 enters the fit at t = 40
