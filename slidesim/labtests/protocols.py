"""Named biaxial protocols: the settings of a series and the error its result carries.

One place for the protocols of docs/labtests.md, used by ``slidesim biaxial --protocol NAME``
(default :data:`CERTIFIED`), by the Python API (``get_protocol("peak").settings()``,
``.sample(seed)``) and by ``slidesim sweep`` specs (``protocol: peak`` or
``protocol: {name: peak, seeds: [1, 2, 3, 4]}``, :class:`slidesim.calibration.Protocol`).

Every stated error was measured at table 5.1's parameters (μ_s = 0.3, μ_r = 0.1,
σ_a = 100 kN/m) on the samples of ``calibration/results/``; its source is named with it
(a section of docs/labtests.md and a key of ``calibration/results/analysis.json``). A protocol
with one setting changed (:meth:`BiaxialProtocol.replace`) carries no stated error.

Why ``peak`` (≤ 20 000 sweeps) is the certified protocol and ``peak-fast`` (≤ 1 000) is not:
against the largest samples measured (n = 3 200), the four-seed mean c of ``peak`` is 7.6 %
low, inside the 10 % budget of a calibration; that of ``peak-fast`` is 10.1 % low, outside it
(docs/labtests.md, "The cemented peak alone", "Cheapest protocol within 1° and 10 %").
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace as dc_replace

PEAK_SECTION = 'docs/labtests.md, "The cemented peak alone: speed against error at n = 1600"'
PEAK_KEY = 'analysis.json["peak_protocol"]'
LOW_PRESSURES_PA = (1e5, 2e5, 4e5, 8e5, 1.6e6)
"""p/σ_a = 1–16 at σ_a = 100 kN/m: the pressures that resolve c (docs/labtests.md), N/m."""


@dataclass(frozen=True)
class ErrorTerm:
    """One part of a protocol's error. ``signed``: a bias (the sign is the direction of the
    error); otherwise a magnitude (± the value). phi_peak_deg, phi_res_deg, dilatancy_deg in
    degrees; cohesion_pct in % of c. None: not measured."""

    source: str
    how: str
    where: str
    phi_peak_deg: float | None = None
    cohesion_pct: float | None = None
    phi_res_deg: float | None = None
    dilatancy_deg: float | None = None
    signed: bool = False

    def text(self) -> str:
        """``"solver (how): φ*_P ± 0.14°, c ± 0.5 % [where]"``."""
        def fmt(v, unit):
            text = f"{v:+.3g}" if self.signed else f"± {abs(v):.3g}"
            return text.replace("-", "−") + unit
        parts = [f"{label} {fmt(v, unit)}" for label, v, unit in (
            ("φ*_P", self.phi_peak_deg, "°"), ("c", self.cohesion_pct, " %"),
            ("φ*_R", self.phi_res_deg, "°"), ("ψ", self.dilatancy_deg, "°")) if v is not None]
        return f"{self.source} ({self.how}): {', '.join(parts) or 'not measured'} [{self.where}]"


RESIDUAL_STRAIN = 0.05
"""ε1 from which a protocol reports φ*_R and ψ: half the full test's 0.10 (the residual is the
mean q over the last 20 % of ε_q, which must lie past the peak)."""

CEMENTED_PEAK_STRAIN = 2e-3
"""ε_q beyond which a peak is not the cemented one: twice the latest of the study's cemented
peaks (ε_q = 0.0009–0.0013 at tolerance 1e-5, docs/labtests.md, "a decade tighter")."""

SETTINGS = ("n_disks", "pressures_pa", "dt_s", "tolerance", "max_sweeps", "strain_max",
            "inertial_target", "membrane", "d_min_m", "d_max_m", "aspect")
"""The fields of :class:`BiaxialProtocol` that change a series (its stated error depends on
them)."""


@dataclass(frozen=True)
class BiaxialProtocol:
    """A biaxial series protocol. n_disks; pressures_pa N/m; dt_s s at p = 1 MN/m (scaled by
    √(1 MN/m / p)); tolerance and max_sweeps: Gauss–Seidel; strain_max: each test stops at
    this ε1; inertial_target: I of the loading; membrane: "envelope" or "column"; d_min_m,
    d_max_m m: diameters; aspect: sample height / width. errors: the stated error;
    cpu_s: CPU seconds per series (sample apart), measured; modified: the settings changed
    from the named protocol (then ``errors`` is empty)."""

    name: str
    description: str
    n_disks: int
    pressures_pa: tuple[float, ...]
    tolerance: float
    max_sweeps: int
    strain_max: float
    cpu_s: float | None
    errors: tuple[ErrorTerm, ...]
    dt_s: float = 5e-3
    inertial_target: float = 4e-3
    membrane: str = "envelope"
    d_min_m: float = 1.0
    d_max_m: float = 4.0
    aspect: float = 2.0
    modified: tuple[str, ...] = field(default=())

    @property
    def measures(self) -> tuple[str, ...]:
        """The summary quantities the protocol gives: φ*_R and ψ only when its tests reach
        :data:`RESIDUAL_STRAIN` (a test stopped after the cemented peak has no residual)."""
        peak = ("phi_peak_deg", "cohesion_peak_pa", "adhesion_pa")
        return peak + (("phi_res_deg", "dilatancy_deg")
                       if self.strain_max >= RESIDUAL_STRAIN else ())

    def settings(self):
        """The :class:`~slidesim.labtests.biaxial.BiaxialSettings` of one test."""
        from slidesim.labtests.biaxial import BiaxialSettings

        return BiaxialSettings(dt=self.dt_s, tolerance=self.tolerance,
                               max_sweeps=self.max_sweeps, strain_max=self.strain_max,
                               inertial_target=self.inertial_target, membrane=self.membrane)

    def sample(self, seed: int):
        """The relaxed sample of ``seed`` (:func:`~slidesim.labtests.sample.make_sample`)."""
        from slidesim.labtests.sample import make_sample

        return make_sample(self.n_disks, aspect=self.aspect, d_min=self.d_min_m,
                           d_max=self.d_max_m, seed=seed)

    def replace(self, **changes) -> BiaxialProtocol:
        """This protocol with some settings changed. A setting given with its own value is not
        a change. If any differs, the copy lists it in ``modified`` and has no stated error."""
        unknown = sorted(set(changes) - set(SETTINGS))
        if unknown:
            from slidesim.errors import InputError

            raise InputError(f"biaxial protocol: unknown setting(s) {', '.join(unknown)}; "
                             f"use {', '.join(SETTINGS)}")
        if "pressures_pa" in changes:
            changes["pressures_pa"] = tuple(float(p) for p in changes["pressures_pa"])
        changed = tuple(k for k in SETTINGS if k in changes and changes[k] != getattr(self, k))
        if not changed:
            return self
        return dc_replace(self, **changes, errors=(), cpu_s=None,
                          modified=tuple(dict.fromkeys(self.modified + changed)))

    def label(self) -> str:
        """``"peak (certified)"``, or ``"peak, modified: n_disks"``."""
        if self.modified:
            return f"{self.name}, modified: {', '.join(self.modified)}"
        return f"{self.name} (certified)" if self.name == CERTIFIED else self.name

    def settings_text(self) -> str:
        p = self.pressures_pa
        return (f"n = {self.n_disks}, p = {min(p) / 1e6:g}–{max(p) / 1e6:g} MN/m "
                f"({len(p)} pressures), tolerance {self.tolerance:g} (≤ {self.max_sweeps} "
                f"sweeps), tests to ε1 = {self.strain_max:g}, I = {self.inertial_target:g}, "
                f"{self.membrane} membrane, Δt = {self.dt_s:g} s at 1 MN/m")

    def error_lines(self, n_series: int = 1) -> list[str]:
        """The stated error as lines of text (a warning when the protocol is modified); with
        ``n_series`` > 1 the seed scatter of their mean (1 s.d. / √n_series) too."""
        if self.modified:
            lines = [f"no stated error: {', '.join(self.modified)} changed from protocol "
                     f"'{self.name}' (docs/labtests.md measures the named protocols only)"]
        else:
            lines = ["error it carries (measured at μ_s 0.3, μ_r 0.1, σ_a 100 kN/m):"]
            lines += [f"  {term.text()}" for term in self.errors]
            scatter = [t for t in self.errors if t.source == "seed scatter"]
            if n_series > 1 and scatter:
                root = n_series ** 0.5
                mean = dc_replace(scatter[0], source=f"seed scatter of the mean of {n_series}",
                                  how="1 s.d. / √n", **{
                                      k: None if getattr(scatter[0], k) is None
                                      else getattr(scatter[0], k) / root for k in (
                                          "phi_peak_deg", "cohesion_pct", "phi_res_deg",
                                          "dilatancy_deg")})
                lines.append(f"  {mean.text()}")
        if "phi_res_deg" not in self.measures:
            lines.append(f"  φ*_R and ψ: not given (the tests stop at ε1 = {self.strain_max:g}, "
                         f"before a residual state); use --protocol full")
        return lines

    def late_peaks(self, tests: list[dict]) -> list[tuple[float, float]]:
        """(p N/m, ε_q) of the tests of a series summary (``summary["tests"]``) whose largest q
        lies after :data:`CEMENTED_PEAK_STRAIN`, for a protocol whose tests stop before a
        residual state: there the cemented peak is not the largest q, and the value is the
        largest q before the end of the test (docs/calibration.md, "A table at the certified
        protocol"). Empty for protocols that run the whole test."""
        if "phi_res_deg" in self.measures:
            return []
        return [(t["pressure_pa"], t["eps_q_peak"]) for t in tests
                if t["eps_q_peak"] > CEMENTED_PEAK_STRAIN]

    def as_dict(self) -> dict:
        """JSON form: the settings, the label, the stated error (None when modified)."""
        out = {k: getattr(self, k) for k in SETTINGS}
        out["pressures_pa"] = list(self.pressures_pa)
        out.update(name=self.name, label=self.label(), modified=list(self.modified),
                   measures=list(self.measures), cpu_s_per_series=self.cpu_s,
                   stated_error=None if self.modified else [
                       {f.name: getattr(t, f.name) for f in fields(t)} for t in self.errors])
        return out


_SIZE_HOW = "mean of 4 seeds at n = 1600 against n = 3200, 2 seeds"
_SCATTER_HOW = "one series, 1 s.d. over seeds 1–4"

PROTOCOLS: dict[str, BiaxialProtocol] = {p.name: p for p in (
    BiaxialProtocol(
        name="peak", description="the cemented peak, solver converged: φ*_P, c and A* "
        "(docs/labtests.md, \"The protocol for calibration sweeps\")",
        n_disks=1600, pressures_pa=LOW_PRESSURES_PA, tolerance=1e-5, max_sweeps=20000,
        strain_max=0.005, cpu_s=423.0,
        errors=(
            ErrorTerm("solver", "against tolerance 1e-6, seeds 1–2, paired", PEAK_KEY
                      + '["protocols"], n1600 tol1e-05 sweeps20000', 0.14, 0.5),
            ErrorTerm("sample size", _SIZE_HOW, PEAK_SECTION + ', "Sample size"', 0.18, -7.6,
                      signed=True),
            ErrorTerm("seed scatter", _SCATTER_HOW, PEAK_KEY + '["protocols"]["all_seeds"]',
                      0.49, 4.5))),
    BiaxialProtocol(
        name="peak-fast", description="the cemented peak at ≤ 1 000 sweeps: c at the 10 % "
        "limit, 2.7 × cheaper than peak", n_disks=1600, pressures_pa=LOW_PRESSURES_PA,
        tolerance=1e-5, max_sweeps=1000, strain_max=0.005, cpu_s=157.0,
        errors=(
            ErrorTerm("solver", "against tolerance 1e-6, seeds 1–2, paired", PEAK_KEY
                      + '["protocols"], n1600 tol1e-05 sweeps1000', 0.12, 2.7),
            ErrorTerm("sample size", _SIZE_HOW, PEAK_SECTION + ', "Both together"', 0.12,
                      -10.1, signed=True),
            ErrorTerm("seed scatter", _SCATTER_HOW, PEAK_KEY + '["protocols"]["all_seeds"]',
                      0.52, 5.0))),
    BiaxialProtocol(
        name="full", description="the whole test to ε1 = 0.10: φ*_R and ψ as well (the "
        "peak is the largest q of the curve)", n_disks=1600, pressures_pa=LOW_PRESSURES_PA,
        tolerance=1e-5, max_sweeps=1000, strain_max=0.10, cpu_s=1436.0,
        errors=(
            ErrorTerm("solver", "peak envelope against the peak-only tolerance 1e-6, seeds "
                      "1–2, paired", PEAK_KEY + '["protocols"], full test n1600 tol1e-05 '
                      'sweeps1000', 0.12, 2.7),
            ErrorTerm("solver, residual", "95 % half-width of φ*_R's change from tolerance "
                      "1e-4 to 1e-5, 4 seeds paired; no converged reference", 'analysis.json'
                      '["reproduction"]["table51_converged"]', phi_res_deg=2.3),
            ErrorTerm("peak definition", "largest q of the whole curve against the cemented "
                      "peak, same runs, seeds 1–4 (seed 4 peaks at ε_q = 0.05)", PEAK_SECTION
                      + ', "The peak\'s definition"', 0.62, 10.7),
            ErrorTerm("sample size", "mean of 4 seeds against the n = 3200 peak-only series, "
                      "2 seeds; not measured for φ*_R and ψ", PEAK_SECTION, 0.28, -12.4,
                      signed=True),
            ErrorTerm("seed scatter", _SCATTER_HOW, 'analysis.json["reproduction"]'
                      '["table51_converged"]', 0.27, 7.9, 0.54, 1.7))),
    BiaxialProtocol(
        name="reduced", description="the first study's reduced protocol (400 disks, "
        "tolerance 1e-3): the bundled table's and the sweep spec's default; c far too low",
        n_disks=400, pressures_pa=LOW_PRESSURES_PA, tolerance=1e-3, max_sweeps=200,
        strain_max=0.10, cpu_s=11.0,
        errors=(
            ErrorTerm("solver and sample size", "mean of 5 seeds against the certified "
                      "protocol's 4-seed mean (35.7°, 90.1 kN/m); column membrane",
                      'docs/labtests.md, "Table 5.1"; calibration/results/protocol_solver.json'
                      ', default_seed1–5', -0.8, -65.0, signed=True),
            ErrorTerm("seed scatter", "one series, 1 s.d. over seeds 1–5",
                      "calibration/results/protocol_solver.json, default_seed1–5", 1.8, 55.0,
                      1.3, 1.3))),
)}
"""The named protocols; :data:`CERTIFIED` is the default of ``slidesim biaxial``."""

CERTIFIED = "peak"


def get_protocol(name: str) -> BiaxialProtocol:
    """The named protocol; :class:`~slidesim.errors.InputError` names the known ones."""
    try:
        return PROTOCOLS[name]
    except KeyError:
        from slidesim.errors import InputError

        raise InputError(f"biaxial protocol {name!r}: unknown; use one of "
                         f"{', '.join(PROTOCOLS)}") from None


def matching_protocol(settings: dict) -> str | None:
    """The name of the protocol whose settings are exactly ``settings`` (a dict holding at
    least :data:`SETTINGS`, e.g. a sweep row's protocol plus its ``pressures_pa``), else None."""
    for name, proto in PROTOCOLS.items():
        if all(_same(settings.get(k), getattr(proto, k)) for k in SETTINGS):
            return name
    return None


def _same(a, b) -> bool:
    if isinstance(b, tuple):
        return a is not None and len(a) == len(b) and all(float(x) == y for x, y in zip(a, b))
    return a == b
