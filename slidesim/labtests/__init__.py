"""Laboratory tests for calibration (SPEC §5): sample preparation, biaxial compression with
particle membranes, periodic simple shear, Mohr–Coulomb envelopes."""

from slidesim.labtests.mohr_coulomb import Envelope, fit_envelope
from slidesim.labtests.sample import Sample, deposit_lowest, make_sample

__all__ = ["Envelope", "fit_envelope", "Sample", "deposit_lowest", "make_sample"]
