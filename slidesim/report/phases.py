"""The phases of a run (thesis fig. 5.11) from its mean disk speed: the speed thresholds, the
smoothing window and :func:`phase_times` (definitions in
:data:`slidesim.report.summary_keys.CRITERIA_DOC`)."""

from __future__ import annotations

import numpy as np

from slidesim.report import smoothing

DESTABILISATION_SPEED_M_S = 0.01
"""Mean disk speed that ends the static phase (start of destabilisation), m/s."""
FAILURE_SPEED_M_S = 0.1
"""Mean disk speed that defines failure (the critical water height), m/s."""
PROPAGATION_SPEED_M_S = 1.0
"""Mean disk speed that starts the propagation phase (the avalanche), m/s."""
SMOOTHING_S = 1.0
"""Window of the moving average applied to the mean speed before the thresholds, s."""


def _last_rise_before(smooth: np.ndarray, threshold: float, end: int) -> int | None:
    """Index where ``smooth`` last rose above ``threshold`` before index ``end`` (it stays
    above from there to ``end``), or None if it is not above at ``end``."""
    if end < 0 or smooth[end] <= threshold:
        return None
    below = np.flatnonzero(smooth[:end + 1] <= threshold)
    return int(below[-1]) + 1 if len(below) else 0


def phase_times(time_s: np.ndarray, mean_velocity: np.ndarray, dt: float) -> dict[str, float | None]:
    """Start of the four phases of fig. 5.11 from the smoothed mean speed (see CRITERIA_DOC).

    Propagation starts when the smoothed mean speed v̄ first exceeds PROPAGATION_SPEED_M_S;
    triggering (failure) where v̄ last rose above FAILURE_SPEED_M_S before that, and
    destabilisation where it last rose above DESTABILISATION_SPEED_M_S before failure — so
    transients that die out (an initial settling, stick-slip events during the rise) do not
    count. Without propagation, failure is the first rise above FAILURE_SPEED_M_S that stays
    above it until the end of the run (a slide that keeps moving slowly).
    """
    time_s = np.asarray(time_s, float)
    out: dict[str, float | None] = {"static": float(time_s[0]) if len(time_s) else 0.0,
                                    "destabilisation": None, "triggering": None,
                                    "propagation": None}
    if len(time_s) == 0:
        return out
    smooth = smoothing.smooth(time_s, mean_velocity, SMOOTHING_S, dt)
    fast = np.flatnonzero(smooth > PROPAGATION_SPEED_M_S)
    if len(fast):
        i_prop = int(fast[0])
        out["propagation"] = float(time_s[i_prop])
        i_fail = _last_rise_before(smooth, FAILURE_SPEED_M_S, i_prop)
    else:
        i_fail = _last_rise_before(smooth, FAILURE_SPEED_M_S, len(smooth) - 1)
    if i_fail is None:
        return out
    out["triggering"] = float(time_s[i_fail])
    i_destab = _last_rise_before(smooth, DESTABILISATION_SPEED_M_S, i_fail)
    out["destabilisation"] = float(time_s[i_destab if i_destab is not None else i_fail])
    return out
