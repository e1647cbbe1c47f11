"""Calibration tables: sweeps of biaxial series on Dask and the inverse look-up (SPEC §5).

A **calibration table** maps contact parameters (μ_s, μ_r, σ_a) to the macroscopic strength of
the simulated material (φ*_P, φ*_R, c, ψ, A*), each point one biaxial series
(:func:`slidesim.labtests.biaxial.run_series`) at the pressures and protocol of a sweep spec.
Its inverse (:func:`calibrate`) answers "which contact parameters give a material with the φ*
and c of my rock?".

- :class:`SweepSpec` — the YAML sweep spec (pydantic, unknown keys are errors), in
  :mod:`slidesim.calibration_spec` and re-exported here.
- :func:`run_sweep` — one task per seed's series of a grid point on a Dask cluster (a
  ``LocalCluster`` by default, a scheduler address for a real cluster, or dask's synchronous
  scheduler in-process; :mod:`slidesim.cluster`); the table file is rewritten atomically
  (temp file + ``os.replace``) after every finished series, and a rerun skips the series
  and points already stored (keyed by the parameters, pressures and protocol, seeds
  included: every series is deterministic).
- :func:`calibrate` — the inverse look-up, in :mod:`slidesim.calibration_table` (the table as
  data, no simulation) and re-exported here.

The table is a JSON file (format ``slidesim-calibration-table``, version 1), documented in
docs/calibration.md.
"""

from __future__ import annotations

import functools
import logging
import time
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path

from slidesim.cluster import failure_text, run_tasks
from slidesim.calibration_spec import (  # noqa: F401 — the spec's API, re-exported
    Protocol, SweepSpec, load_spec, parse_spec, point_key, series_key)
from slidesim.calibration_table import (  # noqa: F401 — the table's API, re-exported
    COHESION_ABS_TOLERANCE, COHESION_REL_TOLERANCE, DEFAULT_TABLE, PARAMETERS,
    PHI_TOLERANCE_DEG, QUANTITIES, TABLE_FORMAT, TABLE_VERSION, THESIS_BETA, UNITS,
    CalibrationResult, CalibrationWarning, SpecError, calibrate, empty_table, load_table,
    write_table_atomic)

log = logging.getLogger(__name__)


# --------------------------------------------------------------------------- one grid point
@functools.lru_cache(maxsize=8)
def _sample(n: int, seed: int, aspect: float, d_min: float, d_max: float):
    """Per-process cache of relaxed samples: a worker running several points of one seed
    prepares its sample once (the sample depends only on these arguments)."""
    from slidesim.labtests.sample import make_sample

    return make_sample(n, aspect=aspect, d_min=d_min, d_max=d_max, seed=seed)


def run_seed(point: dict, pressures, protocol: Protocol, seed: int) -> dict:
    """One seed's biaxial series at ``point``: a table's ``series`` entry (its key, the seed,
    the series summary, the captured warnings, wall_time_s and cpu_time_s in s). A failed
    series gives ``failed`` (the reason) and no summary."""
    from slidesim.labtests.biaxial import run_series

    start, cpu = time.perf_counter(), time.process_time()
    entry = {"key": series_key(point, pressures, protocol, seed),
             "point_key": point_key(point, pressures, protocol),
             **{k: float(point[k]) for k in PARAMETERS}, "seed": int(seed)}
    try:
        sample = _sample(protocol.n_disks, seed, protocol.aspect, protocol.d_min_m,
                         protocol.d_max_m)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RuntimeWarning)
            series = run_series(sample, pressures, point["mu_s"], point["mu_r"],
                                point["sigma_a_pa"], protocol.settings())
    except Exception as exc:  # noqa: BLE001 — recorded, not hidden: the table says which failed
        entry["failed"] = failure_text(exc)
    else:
        summary = series.summary()
        summary["nonconverged_steps"] = int(sum(t["nonconverged_steps"] for t in summary["tests"]))
        summary["n_steps"] = int(sum(t["n_steps"] for t in summary["tests"]))
        entry.update(summary=summary, warnings=[f"seed {seed}: {m.message}" for m in caught])
    entry.update(wall_time_s=time.perf_counter() - start, cpu_time_s=time.process_time() - cpu)
    return entry


def assemble_point(point: dict, pressures, protocol: Protocol, entries: list[dict]) -> dict:
    """One table row from the series of its seeds (``entries``, in the order of
    ``protocol.seeds``): their mean and errors, or ``failed`` if one of them failed.

    Errors (``errors``, same units as the values): with one seed the 95 % half-widths of the
    envelope fit (Student's t over the circles), with several the 95 % half-widths over the
    seeds.
    """
    from slidesim.labtests.biaxial import average_over_seeds

    row = {"key": point_key(point, pressures, protocol), **{k: float(point[k]) for k in PARAMETERS},
           "pressures_pa": [float(p) for p in pressures], "protocol": protocol.model_dump(),
           "protocol_name": protocol.protocol_name(pressures),
           "wall_time_s": sum(e["wall_time_s"] for e in entries),
           "cpu_time_s": sum(e["cpu_time_s"] for e in entries)}
    failed = [e for e in entries if "failed" in e]
    if failed:
        row["failed"] = "; ".join(f"seed {e['seed']}: {e['failed']}" for e in failed)
        return row
    summaries = [e["summary"] for e in entries]
    avg = average_over_seeds(summaries, keys=("phi_peak_deg", "phi_res_deg", "cohesion_peak_pa",
                                              "cohesion_res_pa", "dilatancy_deg", "adhesion_pa"))
    rename = {"cohesion_peak_pa": "cohesion_pa"}
    values = {rename.get(k, k): v for k, v in avg.mean.items()}
    if len(summaries) == 1:
        pk, rs = summaries[0]["peak_envelope"], summaries[0]["residual_envelope"]
        errors = {"phi_peak_deg": pk["phi_ci95_deg"], "cohesion_pa": pk["cohesion_ci95"],
                  "phi_res_deg": rs["phi_ci95_deg"], "cohesion_res_pa": rs["cohesion_ci95"]}
        error_kind = "envelope fit, 95 % half-width (Student's t over the circles)"
    else:
        errors = {rename.get(k, k): v for k, v in avg.ci95.items()}
        error_kind = f"95 % half-width over {len(summaries)} seeds (Student's t)"
    row.update(values)
    row.update(
        errors=errors, error_kind=error_kind,
        per_seed={rename.get(k, k): v for k, v in avg.values.items()},
        cpu_time_s_per_seed=[e["cpu_time_s"] for e in entries],
        inertial_number_max=max(s["inertial_number_max"] for s in summaries),
        nonconverged_steps=sum(s["nonconverged_steps"] for s in summaries),
        n_steps=sum(s["n_steps"] for s in summaries),
        sample_solid_fraction=[s["sample_solid_fraction"] for s in summaries],
        warnings=[w for e in entries for w in e["warnings"]])
    return row


def run_point(point: dict, pressures, protocol: Protocol) -> dict:
    """One table row: a biaxial series per seed at ``point`` (:func:`run_seed`) and their
    mean (:func:`assemble_point`). A failed series gives a row with ``failed``."""
    entries = [run_seed(point, pressures, protocol, seed) for seed in protocol.seeds]
    return assemble_point(point, pressures, protocol, entries)


# --------------------------------------------------------------------------------- the sweep
@dataclass
class SweepReport:
    """What a sweep did: points in the spec, skipped (already in the table), run (``computed``:
    points completed; ``series``: seeds' series computed), failed."""

    out: str
    n_points: int
    skipped: int
    computed: int
    failed: int
    wall_time_s: float
    scheduler: str
    series: int = 0
    rows: list = field(default_factory=list, repr=False)

    def as_dict(self) -> dict:
        d = asdict(self)
        d.pop("rows")
        return d


def pending_points(spec: SweepSpec, table: dict, retry_failed: bool = False) -> list[dict]:
    """The spec's points whose key is not in the table (or is stored as failed, with
    ``retry_failed``)."""
    done = {r["key"] for r in table["points"] if retry_failed is False or "failed" not in r}
    return [p for p in spec.points() if point_key(p, spec.pressures_pa, spec.protocol) not in done]


def stored_series(table: dict) -> dict:
    """The finished series of a table by key (failed series are not stored)."""
    return {e["key"]: e for e in table.get("series", [])}


def run_sweep(spec: SweepSpec, out, scheduler: str | None = None, n_workers: int | None = None,
              retry_failed: bool = False, progress=None, description: str = "") -> SweepReport:
    """Compute the missing points of ``spec`` into the table file ``out``.

    One task per seed's series that the table lacks (its ``series`` list keeps every finished
    one), so an interrupted sweep loses only the series in flight, and a point whose seeds
    grow computes only its new seeds. A point's row is written when its last series is in.
    scheduler: None — a ``distributed.LocalCluster`` (``n_workers`` processes, default the CPU
    count, one thread each); ``"synchronous"`` — dask's synchronous scheduler in this process
    (tests, debugging); any other string — the address of a running scheduler
    (``distributed.Client(address)``); :func:`slidesim.cluster.run_tasks` runs them.
    ``progress(row, done, total)`` is called as points finish. The table is written after
    every series.
    """
    start = time.perf_counter()
    out = Path(out)
    table = load_table(out)
    table.setdefault("series", [])
    if description and not table.get("description"):
        table["description"] = description
    todo = pending_points(spec, table, retry_failed)
    pressures, protocol = spec.pressures_pa, spec.protocol
    have = stored_series(table)
    waiting = {point_key(p, pressures, protocol): p for p in todo}
    rows, computed = [], []

    def write():
        write_table_atomic(table, out)

    def complete(pkey, entries):
        row = assemble_point(waiting.pop(pkey), pressures, protocol, entries)
        table["points"] = [r for r in table["points"] if r["key"] != row["key"]] + [row]
        write()
        rows.append(row)
        if progress is not None:
            progress(row, len(rows), len(todo))

    def entries_of(p):
        keys = [series_key(p, pressures, protocol, seed) for seed in protocol.seeds]
        return [have.get(k) for k in keys]

    def store(key, entry):
        computed.append(entry)
        if "failed" not in entry:
            table["series"] = [e for e in table["series"] if e["key"] != entry["key"]] + [entry]
            have[entry["key"]] = entry
            log.info(f"  series μ_s = {entry['mu_s']:g}, μ_r = {entry['mu_r']:g}, σ_a = "
                     f"{entry['sigma_a_pa']:g} N/m, seed {entry['seed']}: φ*_P = "
                     f"{entry['summary']['phi_peak_deg']:.2f}°, c = "
                     f"{entry['summary']['cohesion_peak_pa'] / 1e3:.1f} kN/m, "
                     f"{entry['cpu_time_s']:.0f} s of CPU")
        pkey = entry["point_key"]
        if pkey not in waiting:
            write()  # its point is already complete (failed through another seed)
            return
        found = entries_of(waiting[pkey])
        if "failed" in entry:
            complete(pkey, [e for e in found if e is not None] + [entry])
        elif all(e is not None for e in found):
            complete(pkey, found)
        else:
            write()

    tasks = []
    for pkey, p in list(waiting.items()):
        found = entries_of(p)
        if all(e is not None for e in found):
            complete(pkey, found)  # every series is stored already: no work
            continue
        tasks += [(f"calibration-series-{series_key(p, pressures, protocol, seed)}",
                   (p, pressures, protocol, seed))
                  for seed, e in zip(protocol.seeds, found) if e is None]
    label = run_tasks(run_seed, tasks, store, scheduler=scheduler, n_workers=n_workers,
                      what="sweeps")
    failed = sum("failed" in r for r in rows)
    return SweepReport(str(out), len(spec.points()), len(spec.points()) - len(todo), len(rows),
                       failed, time.perf_counter() - start, label, len(computed), rows)
