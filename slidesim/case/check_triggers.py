"""Cross-checks of `triggers`: each trigger the case uses checks its own spec against the rest of
the case and its cross-section (the lines it names, the water table's form, the accelerogram
read by the run's parser, the reach of the erosion window:
:meth:`slidesim.loads.base.Trigger.check`), through the registry
:data:`slidesim.loads.triggers.TRIGGERS`; this module names no trigger."""

from __future__ import annotations

from typing import TYPE_CHECKING

from slidesim.case.model import Case
from slidesim.case.problems import Problem
from slidesim.loads import triggers

if TYPE_CHECKING:  # pragma: no cover
    from slidesim.scene.crosssection import CrossSection


def _check_triggers(case: Case, section: CrossSection | None, problems: list[Problem]) -> None:
    """Each used trigger's checks against ``case`` and its ``section`` (None: the section
    failed its own checks)."""
    problems.extend(Problem(path, message, fix)
                    for path, message, fix in triggers.check(case, section))
