"""The phases of a run from its mean disk speed, and the trailing averages behind them."""

from __future__ import annotations

import numpy as np
import pytest

from slidesim.report.phases import FAILURE_SPEED_M_S, phase_times
from slidesim.report.smoothing import smooth, uniform


def test_critical_height_and_phases_definition():
    dt = 0.01
    t = np.arange(0, 30, dt)
    # a settling transient (0.15 m/s for 2 s), a stick-slip event, then a real failure
    v = np.where(t < 2, 0.15, 0.0)
    v = np.where((t > 6) & (t < 7), 0.2, v)
    v = np.where(t > 15, 0.05, v)
    v = np.where(t > 18, 0.5, v)
    v = np.where(t > 22, 5.0, v)
    ph = phase_times(t, v, dt)
    assert ph["destabilisation"] == pytest.approx(15.2, abs=0.02)  # trailing 1 s average
    assert ph["triggering"] == pytest.approx(18.0 + 1.0 * (FAILURE_SPEED_M_S - 0.05) / 0.45, abs=0.05)
    assert ph["propagation"] > 22.0
    assert phase_times(t, np.zeros_like(t), dt)["triggering"] is None
    transient_only = phase_times(t, np.where(t < 2, 0.15, 0.0), dt)
    assert transient_only["triggering"] is None
    creeping = phase_times(t, np.where(t > 10, 0.3, 0.0), dt)
    assert creeping["triggering"] == pytest.approx(10.33, abs=0.05)
    assert creeping["propagation"] is None


def test_the_trailing_mean_is_the_same_on_even_steps_and_on_the_same_steps_given_unevenly():
    """An adaptive run's uneven steps average over (t − window, t]; on even steps that is the
    moving average over round(window/dt) samples, the first sample standing in before t = 0."""
    dt = 0.01
    t = np.arange(0, 5, dt)
    y = np.sin(t) + (t > 2)
    even = smooth(t, y, 1.0, dt)
    uneven_t = t + 1e-4 * (t / 5.0) ** 2  # the same samples, at times no longer even
    assert uniform(t) and not uniform(uneven_t)
    uneven = smooth(uneven_t, y, 1.0, dt)
    assert even[0] == y[0]
    assert np.allclose(even, uneven, atol=2e-2)
