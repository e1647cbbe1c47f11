"""The registry of triggers, which the run iterates (it knows no trigger by name).

Each entry is a :class:`~slidesim.loads.base.Trigger` under its name, the key of its spec under
``triggers:`` in a case file. The order is the order of installation (the loads' forces are
summed in it). A new trigger: its spec in :mod:`slidesim.case.triggers`, its module in
``loads/`` with its :class:`~slidesim.loads.base.Trigger`, and one line below; the masks it
declares (:attr:`~slidesim.loads.base.Trigger.masks`) reach the output registry through
:func:`output_masks`, with no edit elsewhere.
"""

from __future__ import annotations

from functools import partial
from typing import Any

from slidesim.loads.base import InstalledTriggers, OutputMask, Trigger
from slidesim.loads.erosion import ErosionTrigger
from slidesim.loads.line_strength import WEAKENED
from slidesim.loads.seismic import SeismicTrigger
from slidesim.loads.water_trigger import WaterTableTrigger

TRIGGERS: dict[str, Trigger] = {trigger.name: trigger for trigger in (
    WaterTableTrigger(),
    SeismicTrigger(),
    ErosionTrigger(),
)}
"""Trigger name → trigger, in the order of installation."""


def output_masks() -> tuple[OutputMask, ...]:
    """Every per-disk mask a run records: those the registered triggers declare, in registry
    order, then the line strengths' (:data:`~slidesim.loads.line_strength.WEAKENED`); a name
    declared twice counts once (its first declaration). Read from :data:`TRIGGERS` at each
    call, so that a trigger registered later (a test's) brings its masks along.

    >>> [mask.name for mask in output_masks()]
    ['submerged', 'weakened']
    """
    found: dict[str, OutputMask] = {}
    for mask in (*(m for trigger in TRIGGERS.values() for m in trigger.masks), WEAKENED):
        found.setdefault(mask.name, mask)
    return tuple(found.values())


def output_mask_names() -> tuple[str, ...]:
    """The names of :func:`output_masks`, in their order."""
    return tuple(mask.name for mask in output_masks())


def active(case) -> list[tuple[Trigger, Any]]:
    """(trigger, its spec) for every registered trigger that ``case`` uses, in registry order."""
    found = []
    for trigger in TRIGGERS.values():
        spec = trigger.spec(case)
        if spec is not None:
            found.append((trigger, spec))
    return found


def install(case, section, sim, start_time: float) -> InstalledTriggers:
    """Install every trigger ``case`` uses on ``sim``, time origin ``start_time`` (s);
    ``section``: the case's cross-section (m)."""
    installed = InstalledTriggers()
    for trigger, spec in active(case):
        obj = trigger.install(case, section, spec, sim, start_time, installed)
        installed.objects[trigger.name] = obj
        installed.masks.append(partial(trigger.output_masks, obj))
    return installed


def check(case, section) -> list[tuple[str, str, str]]:
    """(path, message, fix) of every problem the triggers ``case`` uses find in it and its
    cross-section ``section`` (None: the section failed its own checks)
    (:meth:`~slidesim.loads.base.Trigger.check`), in registry order."""
    problems = []
    for trigger, spec in active(case):
        problems.extend(trigger.check(case, section, spec))
    return problems


def end_time(case, section) -> float:
    """Time (s since the relaxed state) when every trigger of ``case`` has finished (0: none);
    ``section``: the case's cross-section (m)."""
    end = 0.0
    for trigger, spec in active(case):
        end = max(end, trigger.end_time(case, section, spec))
    return end


def longest_step(case, dt_min: float, dt_max: float) -> float:
    """``dt_max`` (s) capped by each trigger's :meth:`~slidesim.loads.base.Trigger.longest_step`,
    never below ``dt_min``."""
    for trigger, spec in active(case):
        bound = trigger.longest_step(case, spec)
        if bound is not None:
            dt_max = max(dt_min, min(dt_max, bound))
    return dt_max
