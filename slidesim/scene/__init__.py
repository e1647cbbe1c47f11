"""Scenes: cross-sections (shapely), grain size distributions, geometric deposition."""

from .crosssection import (
    LINE_ROLES,
    CrossSection,
    Domain,
    SectionError,
    SectionLine,
    reference_section,
    unsupported_points,
    validate,
)
from .deposition import Packing, deposit
from .section_files import load_section
from .sizes import SieveCurve, SizeDistributionError, UniformByNumber, UniformByVolume

__all__ = [
    "LINE_ROLES", "CrossSection", "Domain", "SectionError", "SectionLine", "load_section",
    "reference_section", "unsupported_points", "validate", "Packing", "deposit", "SieveCurve",
    "SizeDistributionError", "UniformByNumber", "UniformByVolume",
]
