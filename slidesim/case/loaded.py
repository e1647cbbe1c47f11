"""A loaded case (:class:`LoadedCase`): the validated case and the cross-section its validation
loaded, side by side, so that :class:`~slidesim.case.model.Case` stays pure data."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from slidesim.case.model import Case

if TYPE_CHECKING:  # pragma: no cover
    from slidesim.scene.crosssection import CrossSection


@dataclass(frozen=True)
class LoadedCase:
    """What :func:`~slidesim.case.loader.load_case` and :func:`~slidesim.case.loader.parse_case`
    return: ``case``, the validated :class:`Case` (its fields, no geometry), and ``section``, the
    :class:`~slidesim.scene.crosssection.CrossSection` (coordinates in m) that validation read
    from ``case.section`` and checked (``section.notes``: what reading its file changed), and
    ``size``, the :class:`~slidesim.scene.size_estimate.SizeEstimate` of the scene validation
    made (disks, memory, time; None if the case was not checked that far). Whatever needs the
    geometry (the scene, the triggers' lines, the cache key) takes it from here."""

    case: Case
    section: CrossSection
    size: Any = None
