"""Cross-checks of `triggers`: each trigger the case uses checks its own spec against the rest of
the case (the lines it names, the water table's form, the accelerogram read by the run's parser,
the reach of the erosion window: :meth:`slidesim.loads.base.Trigger.check`), through the
registry :data:`slidesim.loads.triggers.TRIGGERS`; this module names no trigger."""

from __future__ import annotations

from slidesim.case.model import Case
from slidesim.case.problems import Problem
from slidesim.loads import triggers


def _check_triggers(case: Case, problems: list[Problem]) -> None:
    problems.extend(Problem(path, message, fix) for path, message, fix in triggers.check(case))
