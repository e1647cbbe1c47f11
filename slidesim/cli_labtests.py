"""Click commands ``slidesim biaxial`` and ``slidesim shear``: parse, call the library, print.

Registered in :mod:`slidesim.cli` as ``main.add_command(biaxial_command, "biaxial")`` and
``main.add_command(shear_command, "shear")``. Exit codes: 0 success, 1 the run failed,
2 bad input.
"""

from __future__ import annotations

import json
import logging
import math
import time

import click

from slidesim.cli_guard import FiniteFloat, guarded

log = logging.getLogger(__name__)


def _pressures(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise click.BadParameter(f"{text!r}: give comma-separated pressures in N/m, e.g. 1e6,2e6")
    if not values or any(not math.isfinite(v) or v <= 0 for v in values):
        raise click.BadParameter("pressures must be positive numbers in N/m")
    return values


def _pm(value, ci, scale=1.0, spec=".1f") -> str:
    """"v ± ci" with one decimal; "—" for a missing value, no "±" for a missing interval
    (a two-pressure envelope has no confidence interval)."""
    if value is None:
        return "—"
    text = f"{value * scale:{spec}}"
    return text if ci is None else f"{text} ± {ci * scale:{spec}}"


_OVERRIDES = {"pressures": "pressures_pa", "n_disks": "n_disks", "dt": "dt_s",
              "strain_max": "strain_max", "tolerance": "tolerance", "max_sweeps": "max_sweeps",
              "membrane": "membrane"}
"""CLI option → protocol setting (:data:`slidesim.labtests.protocols.SETTINGS`)."""


def resolve_protocol(name: str | None, **options):
    """The protocol ``slidesim biaxial`` runs: the named one (None: the certified one), with
    every option that was given (not None) replacing its setting
    (:meth:`~slidesim.labtests.protocols.BiaxialProtocol.replace`: a changed setting drops the
    stated error). ``pressures`` is the option's text (N/m, comma-separated)."""
    from slidesim.labtests.protocols import CERTIFIED, get_protocol

    changes = {_OVERRIDES[k]: v for k, v in options.items() if v is not None}
    if "pressures_pa" in changes:
        changes["pressures_pa"] = _pressures(changes["pressures_pa"])
        if len(changes["pressures_pa"]) < 2:
            raise click.BadParameter("need at least 2 pressures to fit an envelope",
                                     param_hint="--pressures")
    return get_protocol(name or CERTIFIED).replace(**changes)


def _own(text: str) -> str:
    return f"{text} (default: the protocol's)"


@click.command("biaxial")
@click.option("--mu-s", type=FiniteFloat(min=0), required=True, help="sliding friction μ_s")
@click.option("--mu-r", type=FiniteFloat(min=0), required=True, help="rolling friction μ_r")
@click.option("--sigma-a", type=FiniteFloat(min=0), required=True,
              help="adhesion σ_a, N/m (0: cohesionless)")
@click.option("--protocol", "protocol_name", default=None, metavar="NAME",
              help="named protocol (docs/labtests.md, \"Named protocols\"): peak (the "
              "default, certified: φ*_P, c), peak-fast (≤ 1 000 sweeps), full (to ε1 = 0.10: "
              "φ*_R, ψ too), reduced (400 disks, the first study's)")
@click.option("--pressures", default=None, help=_own("confining pressures, N/m, comma-separated"))
@click.option("--n", "n_disks", type=click.IntRange(min=20), default=None,
              help=_own("number of disks of the sample"))
@click.option("--seed", type=int, default=1, show_default=True)
@click.option("--seeds", default=None,
              help="comma-separated seeds: one sample and series per seed (outputs in "
                   "OUT/seed<k>/), summary.json gives the mean over seeds with 95 % intervals")
@click.option("--dt", type=FiniteFloat(min=0, min_open=True), default=None,
              help=_own("time step at p = 1 MN/m, s (scaled by √(1 MN/m / p))"))
@click.option("--strain-max", type=FiniteFloat(min=0, min_open=True), default=None,
              help=_own("stop each test at this axial strain ε1"))
@click.option("--tolerance", type=FiniteFloat(min=0, min_open=True), default=None,
              help=_own("Gauss–Seidel tolerance"))
@click.option("--max-sweeps", type=click.IntRange(min=1), default=None,
              help=_own("Gauss–Seidel sweeps a step at most"))
@click.option("--membrane", type=click.Choice(["envelope", "column"]), default=None,
              help=_own("confinement: pressure on the sample's outer surface (envelope) or "
                        "the thesis' column of membrane disks (docs/labtests.md)"))
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True)
@click.option("--json", "as_json", is_flag=True, help="print the summary as one JSON object")
@guarded()
def biaxial_command(mu_s, mu_r, sigma_a, protocol_name, pressures, n_disks, seed, seeds, dt,
                    strain_max, tolerance, max_sweeps, membrane, out_dir, as_json):
    """Biaxial test series → φ*_P, c, A* (and φ*_R, ψ with --protocol full), with curves,
    Mohr circles and the error the protocol carries (docs/labtests.md)."""
    from pathlib import Path

    from slidesim.io.atomic import write_text
    from slidesim.io.finite_json import finite
    from slidesim.labtests.biaxial import average_over_seeds, run_series, write_outputs

    protocol = resolve_protocol(protocol_name, pressures=pressures, n_disks=n_disks, dt=dt,
                                strain_max=strain_max, tolerance=tolerance,
                                max_sweeps=max_sweeps, membrane=membrane)
    try:
        seed_list = [int(v) for v in seeds.split(",") if v.strip()] if seeds else [seed]
    except ValueError:
        raise click.BadParameter(f"{seeds!r}: give comma-separated integers", param_hint="--seeds")
    if not as_json:
        log.info(f"protocol {protocol.label()}: {protocol.settings_text()}")
    start = time.perf_counter()
    cpu_start = time.process_time()
    settings, p = protocol.settings(), list(protocol.pressures_pa)

    def progress(r):
        if not as_json:
            log.info(f"  p = {r.pressure:.3g} N/m: q_peak = {r.q_peak:.4g}, q_res = "
                     f"{r.q_residual:.4g} N/m, ψ = {r.dilatancy_deg:.1f}°, I = "
                     f"{r.inertial_number:.2g}, {r.wall_time_s:.0f} s")

    summaries = []
    for k in seed_list:
        sample = protocol.sample(k)
        if not as_json:
            rep = sample.report
            log.info(f"seed {k}: sample ν = {sample.solid_fraction:.3f}, Z = "
                     f"{rep.coordination:.2f} (non-rattlers {rep.coordination_nonrattler:.2f}), "
                     f"static criterion {'reached' if rep.reached else 'NOT reached'} at "
                     f"t = {rep.time_s:.2f} s")
        series = run_series(sample, p, mu_s, mu_r, sigma_a, settings, progress)
        target = Path(out_dir) / f"seed{k}" if len(seed_list) > 1 else Path(out_dir)
        summaries.append(write_outputs(series, target, {
            "mu_s": mu_s, "mu_r": mu_r, "sigma_a_pa": sigma_a, "pressures_pa": p, "seed": k,
            "dt_s": protocol.dt_s, "tolerance": protocol.tolerance,
            "max_sweeps": protocol.max_sweeps, "strain_max": protocol.strain_max,
            "protocol": protocol.as_dict()}))
    summary = dict(summaries[0])
    if len(seed_list) > 1:
        avg = average_over_seeds(summaries)
        summary = {"seeds": seed_list, "mean": avg.mean, "stderr": avg.stderr,
                   "ci95": avg.ci95, "per_seed": avg.values,
                   "phi_peak_deg": avg.mean["phi_peak_deg"],
                   "phi_res_deg": avg.mean["phi_res_deg"],
                   "cohesion_peak_pa": avg.mean["cohesion_peak_pa"],
                   "adhesion_pa": avg.mean["adhesion_pa"],
                   "dilatancy_deg": avg.mean["dilatancy_deg"],
                   "cohesion_res_pa": float(sum(s["cohesion_res_pa"] for s in summaries)
                                            / len(summaries)),
                   "inertial_number_max": max(s["inertial_number_max"] for s in summaries),
                   "protocol": protocol.as_dict()}
    summary["wall_time_s"] = time.perf_counter() - start
    summary["cpu_time_s"] = time.process_time() - cpu_start
    summary = finite(summary)
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    write_text(Path(out_dir) / "summary.json", json.dumps(summary, indent=2, allow_nan=False))
    if as_json:
        click.echo(json.dumps(summary))
        return
    residual = "phi_res_deg" in protocol.measures
    if len(seed_list) > 1:
        m, ci = summary["mean"], summary["ci95"]
        tail = (f", φ*_R = {m['phi_res_deg']:.1f} ± {ci['phi_res_deg']:.1f}°"
                if residual else "")
        click.echo(f"{len(seed_list)} seeds: φ*_P = {m['phi_peak_deg']:.1f} ± "
                   f"{ci['phi_peak_deg']:.1f}°, c = {m['cohesion_peak_pa'] / 1e3:.1f} ± "
                   f"{ci['cohesion_peak_pa'] / 1e3:.1f} kN/m{tail} (95 % over seeds)")
    else:
        pk, rs = summary["peak_envelope"], summary["residual_envelope"]
        click.echo(f"φ*_P = {_pm(pk['phi_deg'], pk['phi_ci95_deg'])}°, c = "
                   f"{_pm(pk['cohesion'], pk['cohesion_ci95'], 1e-3)} kN/m, A* = "
                   f"{_pm(summary['adhesion_pa'], None, 1e-3)} kN/m (± the fit's 95 %)")
        if residual:
            click.echo(f"φ*_R = {_pm(rs['phi_deg'], rs['phi_ci95_deg'])}°, c_R = "
                       f"{_pm(rs['cohesion'], None, 1e-3)} kN/m; ψ = "
                       f"{_pm(summary['dilatancy_deg'], None)}°; "
                       f"I_max = {summary['inertial_number_max']:.2g}")
    click.echo(f"protocol {protocol.label()}: {protocol.settings_text()}")
    for k, s in zip(seed_list, summaries):
        late = protocol.late_peaks(s["tests"])
        if late:
            click.echo(f"note: seed {k}: at p = {', '.join(f'{v / 1e6:g}' for v, _ in late)} "
                       f"MN/m the largest q lies at ε_q = "
                       f"{', '.join(f'{e:.4f}' for _, e in late)}, after the cemented peak: "
                       "there the value is the largest q before the test's end, a lower bound")
    for line in protocol.error_lines(len(seed_list)):
        click.echo(line)
    click.echo(f"{summary['cpu_time_s']:.0f} s of CPU ({summary['wall_time_s']:.0f} s of wall "
               f"time); outputs in {out_dir} (summary.json, biaxial.h5, figures/)")


@click.command("shear")
@click.option("--mu-s", type=FiniteFloat(min=0), required=True, help="sliding friction μ_s")
@click.option("--mu-r", type=FiniteFloat(min=0), required=True, help="rolling friction μ_r")
@click.option("--pressure", type=FiniteFloat(min=0, min_open=True), default=1e6,
              show_default=True, help="normal stress on the top wall, N/m")
@click.option("--n", "n_disks", type=click.IntRange(min=20), default=400, show_default=True,
              help="number of disks of the sample")
@click.option("--gamma", "gamma_max", type=FiniteFloat(min=0, min_open=True), default=2.0,
              show_default=True, help="cumulative shear strain")
@click.option("--seed", type=int, default=2, show_default=True)
@click.option("--dt", type=FiniteFloat(min=0, min_open=True), default=5e-3, show_default=True,
              help="time step, s")
@click.option("--tolerance", type=FiniteFloat(min=0, min_open=True), default=5e-3,
              show_default=True, help="Gauss–Seidel tolerance")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True)
@click.option("--json", "as_json", is_flag=True, help="print the summary as one JSON object")
@guarded()
def shear_command(mu_s, mu_r, pressure, n_disks, gamma_max, seed, dt, tolerance, out_dir, as_json):
    """Periodic simple shear → μ*_c, ν, ν', partial friction coefficients, k, anisotropy, force
    PDFs (docs/labtests.md)."""
    from slidesim.labtests.sample import make_sample
    from slidesim.labtests.shear import ShearSettings, run_shear, write_outputs

    start = time.perf_counter()
    sample = make_sample(n_disks, aspect=1.0, d_min=0.6, d_max=2.4, seed=seed, periodic=True)
    result = run_shear(sample, pressure, mu_s, mu_r,
                       ShearSettings(dt=dt, gamma_max=gamma_max, tolerance=tolerance))
    summary = write_outputs(result, out_dir, {
        "wall_time_s": time.perf_counter() - start, "mu_s": mu_s, "mu_r": mu_r,
        "seed": seed, "dt_s": dt, "tolerance": tolerance,
        "sample_solid_fraction": sample.solid_fraction})
    if as_json:
        click.echo(json.dumps(summary))
    else:
        pf = summary["partial_friction"]
        click.echo(f"μ*_c = {summary['mu_c']:.3f} ± {summary['mu_c_std']:.3f} (τ/σ on the wall "
                   f"{summary['wall_ratio']:.3f}); ν = {summary['solid_fraction']:.3f}, ν' = "
                   f"{summary['skeleton_solid_fraction']:.3f}")
        click.echo("partial friction: " + ", ".join(f"{k} {v:.3f}" for k, v in pf.items())
                   + f"; k = {summary['k']:.2f}; a = {summary['anisotropy']:.3f}; I = "
                   f"{summary['inertial_number']:.2g}")
        click.echo(f"{summary['wall_time_s']:.0f} s; outputs in {out_dir} (summary.json, "
                   "shear.h5, figures/)")
