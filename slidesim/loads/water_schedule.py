"""Height schedules of a rising water table: h (m) against the time since the trigger start
(constant rate, a table of heights, steps), and the schedule of a case's spec."""

from __future__ import annotations

import math

import numpy as np

from slidesim.errors import InputError


class HeightSchedule:
    """Height of the table h (m) as a function of the time since the trigger start τ (s).

    Build with :meth:`constant_rate`, :meth:`table` or :meth:`stepwise`. ``h(τ)`` is 0 for τ < 0.
    ``update(sim, tau)`` is called once per step by :class:`WaterTable` (stateful schedules, e.g.
    a hold until the slope is at rest, use it); pure schedules ignore it.
    """

    def __call__(self, tau: float) -> float:  # pragma: no cover - interface
        raise NotImplementedError

    def update(self, sim, tau: float) -> None:
        """Advance a stateful schedule (nothing for pure schedules)."""

    @property
    def final_height(self) -> float:  # pragma: no cover - interface
        raise NotImplementedError

    @staticmethod
    def constant_rate(rate_m_s: float, final_height_m: float) -> "TableSchedule":
        """h = min(rate τ, final) for τ ≥ 0."""
        if not rate_m_s > 0 or not final_height_m >= 0:
            raise InputError("water table: rise rate must be > 0 m/s and final height ≥ 0 m")
        return TableSchedule([(0.0, 0.0), (final_height_m / rate_m_s, final_height_m)])

    @staticmethod
    def table(points) -> "TableSchedule":
        """Linear interpolation in [(τ, h), ...] (τ increasing); constant after the last point;
        before the first point (or τ < 0) the first height, and 0 for τ < 0."""
        return TableSchedule(points)

    @staticmethod
    def stepwise(step_m: float, final_height_m: float, hold_s: float,
                 rise_rate_m_s: float | None = None,
                 at_rest_velocity_m_s: float | None = None) -> "StepwiseSchedule":
        """Rises by ``step_m`` (at ``rise_rate_m_s``, or instantly if None), then holds for
        ``hold_s``; with ``at_rest_velocity_m_s`` the hold also waits until the largest disk
        speed is below it (``hold_s`` is then a minimum). Stops at ``final_height_m``."""
        return StepwiseSchedule(step_m, final_height_m, hold_s, rise_rate_m_s,
                                at_rest_velocity_m_s)


class TableSchedule(HeightSchedule):
    """Piecewise-linear h(τ) through points (τ_k, h_k)."""

    def __init__(self, points):
        pts = np.asarray(points, float).reshape(-1, 2)
        if len(pts) == 0:
            raise InputError("water table schedule: give at least one (t, h) pair")
        if np.any(np.diff(pts[:, 0]) <= 0):
            raise InputError("water table schedule: times must increase strictly")
        if np.any(pts[:, 1] < 0) or np.any(pts[:, 0] < 0):
            raise InputError("water table schedule: times and heights must be ≥ 0")
        self.tau = pts[:, 0].copy()
        self.h = pts[:, 1].copy()

    def __call__(self, tau: float) -> float:
        if tau < 0:
            return 0.0
        return float(np.interp(tau, self.tau, self.h))

    @property
    def final_height(self) -> float:
        return float(self.h[-1])


class StepwiseSchedule(HeightSchedule):
    """Steps of height with holds between them (see :meth:`HeightSchedule.stepwise`).

    Stateful when ``at_rest_velocity_m_s`` is set: the breakpoints are appended as the run goes,
    so ``h(τ)`` is defined for τ up to the last ``update``.
    """

    def __init__(self, step_m, final_height_m, hold_s, rise_rate_m_s=None,
                 at_rest_velocity_m_s=None):
        if not (step_m > 0 and final_height_m >= 0 and hold_s >= 0):
            raise InputError("stepwise water table: need step > 0 m, final ≥ 0 m, hold ≥ 0 s")
        if rise_rate_m_s is not None and not rise_rate_m_s > 0:
            raise InputError("stepwise water table: rise_rate must be > 0 m/s")
        self.step = float(step_m)
        self.final = float(final_height_m)
        self.hold = float(hold_s)
        self.rate = rise_rate_m_s
        self.at_rest = at_rest_velocity_m_s
        self.rise_time = 0.0 if rise_rate_m_s is None else self.step / rise_rate_m_s
        # state for the velocity criterion: current step k, and when its hold began
        self._k = 0
        self._hold_start = None
        self._starts: list[float] = [0.0]  # τ at which step k starts rising

    def _level_at(self, tau: float, starts: list[float]) -> float:
        k = int(np.searchsorted(starts, tau, side="right")) - 1
        if k < 0:
            return 0.0
        base = min(k * self.step, self.final)
        into = tau - starts[k]
        rise = 1.0 if self.rise_time == 0 else min(into / self.rise_time, 1.0)
        return float(min(base + rise * self.step, self.final))

    def __call__(self, tau: float) -> float:
        if tau < 0:
            return 0.0
        if self.at_rest is None:
            period = self.rise_time + self.hold
            n_steps = math.ceil(self.final / self.step)
            starts = [k * period for k in range(max(n_steps, 1))]
            return self._level_at(tau, starts)
        return self._level_at(tau, self._starts)

    def update(self, sim, tau: float) -> None:
        if self.at_rest is None or tau < 0:
            return
        k = len(self._starts) - 1
        if min((k + 1) * self.step, self.final) >= self.final:
            return  # last step: nothing to wait for
        risen_at = self._starts[k] + self.rise_time
        if tau < risen_at + self.hold:
            return
        speed = sim.stats.max_velocity if sim.stats is not None else 0.0
        if speed < self.at_rest:
            self._starts.append(tau)

    @property
    def final_height(self) -> float:
        return self.final


def schedule_from_spec(spec) -> HeightSchedule:
    """The schedule of a :class:`slidesim.case.WaterTableSpec` (rise rate or table)."""
    if spec.schedule is not None:
        return HeightSchedule.table(spec.schedule)
    return HeightSchedule.constant_rate(spec.rise_rate_m_s, spec.final_height_m)
