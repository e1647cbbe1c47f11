"""Trailing averages of a run's series, on even steps (a fixed Δt) or uneven ones (an adaptive
Δt): what the phase detection and the static-phase checks smooth the mean disk speed and the
line resultants with."""

from __future__ import annotations

import numpy as np


def moving_average(y: np.ndarray, n: int) -> np.ndarray:
    """Trailing mean of ``y`` over ``n`` samples, the first sample standing in before the
    start."""
    if n <= 1 or len(y) < 2:
        return np.asarray(y, float)
    kernel = np.ones(n) / n
    pad = np.concatenate([np.full(n - 1, y[0]), y])
    return np.convolve(pad, kernel, mode="valid")


def uniform(t: np.ndarray) -> bool:
    """Whether the samples are evenly spaced (a fixed Δt; an adaptive one is not)."""
    d = np.diff(np.asarray(t, float))
    return len(d) == 0 or bool(np.allclose(d, d[0], rtol=1e-6, atol=0.0))


def smooth(t: np.ndarray, y: np.ndarray, window_s: float, dt: float) -> np.ndarray:
    """Trailing mean of ``y`` over ``window_s`` seconds: over round(window_s/dt) samples when
    the steps are even (a fixed Δt), over the samples of (t − window_s, t] otherwise, the
    first sample standing in for the times before the start, as with even steps."""
    y = np.asarray(y, float)
    if uniform(t):
        return moving_average(y, max(1, int(round(window_s / dt))))
    t = np.asarray(t, float)
    csum = np.concatenate([[0.0], np.cumsum(y)])
    start = np.searchsorted(t, t - window_s, side="right")
    count = np.arange(1, len(t) + 1) - start
    mean = (csum[1:] - csum[start]) / np.maximum(count, 1)
    # before the first sample: y[0] stands in for the part of the window before t[0]
    w_pad = np.clip(t[0] - (t - window_s), 0.0, None) / window_s
    return w_pad * y[0] + (1.0 - w_pad) * mean


def window(t: np.ndarray, i: int, window_s: float, dt: float, forward: bool) -> slice:
    """The samples of the ``window_s`` after (``forward``) or up to sample ``i``."""
    if uniform(t):
        w = max(1, int(round(window_s / dt)))
        return slice(i, min(len(t), i + w)) if forward else slice(max(0, i - w + 1), i + 1)
    if forward:
        return slice(i, max(i + 1, int(np.searchsorted(t, t[i] + window_s, side="left"))))
    return slice(min(i, int(np.searchsorted(t, t[i] - window_s, side="right"))), i + 1)


def longer_than(t: np.ndarray, k: int, seconds: float, dt: float) -> bool:
    """Whether the samples from ``k`` on span more than ``seconds`` (counted in steps of
    ``dt`` when the steps are even)."""
    if uniform(t):
        return len(t) - k > max(1, int(round(0.5 * seconds / dt))) * 2
    return float(t[-1] - t[k]) > seconds

