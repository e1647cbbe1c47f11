"""The analytic verification suite behind ``slidesim verify`` (docs/verification.md).

The cases live beside the code they check: the engine's in :mod:`slidesim.verification_engine`
(thresholds on an incline, rolling, a static column, a bonded chain, restitution, a pile at
rest), the loads' in :mod:`slidesim.verification_loads` (buoyancy, slip weakening). Each case
returns :class:`CaseResult` rows: expected, measured, error and tolerance.
"""

from __future__ import annotations

from collections.abc import Callable

from slidesim.verification_engine import (  # noqa: F401  (re-exported: the cases' helpers)
    ENGINE_CASES,
    CaseResult,
    case_sliding_threshold,
    incline_scene,
)
from slidesim.verification_loads import LOAD_CASES

CASES: dict[str, Callable[[], list[CaseResult]]] = {**ENGINE_CASES, **LOAD_CASES}
"""Every case of the suite by name, in the order it runs them."""


def run_suite(names: list[str] | None = None) -> list[CaseResult]:
    """The rows of the cases ``names`` (default: all), in that order."""
    rows: list[CaseResult] = []
    for name in names or list(CASES):
        rows.extend(CASES[name]())
    return rows
