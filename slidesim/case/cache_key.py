"""The cache key of a scene: sha256 of the canonical JSON of what builds it."""

from __future__ import annotations

import hashlib
import json
from typing import TYPE_CHECKING, Any

from slidesim import __version__
from slidesim.case.loaded import LoadedCase

if TYPE_CHECKING:  # pragma: no cover
    from slidesim.scene.crosssection import CrossSection

CACHE_FORMAT = 3
"""Bumped when the content hashed by :func:`case_cache_key` changes meaning, or the preparation
it names makes another state (2: the pre-settle of a velocity-measure rule has its own stopping
rule, ``slidesim.scene.relax.creep.PRE_SETTLE_STOPPING``; 3: the Gauss–Seidel sweep multiplies
by the effective masses and projects with min/max, which changes the last bits of every
relaxed state)."""


CACHE_PARTS = ("deposited", "relaxed")
"""The cached states of a scene: the deposited packing, and the packing relaxed under gravity."""


def _section_fingerprint(section: CrossSection) -> dict[str, Any]:
    """The section's geometry as loaded (names, materials, roles, coordinates in m), not the
    path of its file."""
    import shapely

    return {
        "domains": [
            {"name": d.name, "material": d.material,
             "rings": [shapely.get_coordinates(r).tolist()
                       for r in (d.polygon.exterior, *d.polygon.interiors)]}
            for d in section.domains
        ],
        "lines": [{"name": ln.name, "role": ln.role,
                   "points": [[float(x), float(y)] for x, y in ln.points]}
                  for ln in section.lines],
    }


def case_cache_key(loaded: LoadedCase, part: str = "relaxed") -> str:
    """sha256 of the canonical JSON of what builds a scene state (``part`` in CACHE_PARTS) of a
    loaded case.

    ``deposited``: section geometry (as loaded, not its file's path), materials, deposition settings
    and seed. ``relaxed`` adds the relaxation criterion, the solver and the lines' and pairs'
    contact parameters (the relaxation runs in the box of lines). Run duration, triggers, output
    and stop criteria do not enter.
    """
    if part not in CACHE_PARTS:
        raise ValueError(f"unknown cache part {part!r}; expected one of {CACHE_PARTS}")
    resolved = loaded.case.resolved()
    content: dict[str, Any] = {
        "format": CACHE_FORMAT,
        "version": __version__,
        "part": part,
        "section": _section_fingerprint(loaded.section),
        "materials": resolved["materials"],
        "deposition": resolved["run"]["preparation"]["deposition"],
    }
    if part == "relaxed":
        relaxation = dict(resolved["run"]["preparation"]["relaxation"])
        relaxation.pop("allow_unrelaxed")  # what the run does with the scene, not how it is made
        content["relaxation"] = relaxation
        solver = dict(resolved["solver"])
        solver.pop("adaptive")  # the run's steps: the preparation always steps dt_s
        content["solver"] = solver
        content["lines"] = resolved["lines"]
        content["interactions"] = resolved["interactions"]
    return canonical_sha256(content)


def canonical_sha256(content: Any) -> str:
    """sha256 (hex) of the canonical JSON of ``content``: keys sorted, no spaces, ASCII.

    The order of the keys does not matter, their values do:

    >>> canonical_sha256({"b": 1, "a": [0.5, "x"]}) == canonical_sha256({"a": [0.5, "x"], "b": 1})
    True
    >>> canonical_sha256({"a": 1}) == canonical_sha256({"a": 1.5})
    False
    >>> canonical_sha256({})[:12]  # sha256 of the two characters {}
    '44136fa355b3'
    """
    canonical = json.dumps(content, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return hashlib.sha256(canonical.encode("ascii")).hexdigest()
