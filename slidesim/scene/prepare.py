"""The relaxed, bonded slope of a case, cached (SPEC §6 step 1; docs/preparation.md).

Pipeline: deposition (:func:`slidesim.scene.deposition.deposit`) → :func:`build_simulation`
→ :func:`relax_slope` with the case's ``run.preparation.relaxation.method``:
"settle_then_bond" (settle under gravity without bonds, cemented lines sticky, then
``sim.create_bonds()`` and relax the bonded scene) or "creep" (short sticky settle, the bonds
within domains, the lines' friction lowered back while the slab creeps onto its buttress, rest,
then the disk–line bonds and a final check) → ``sim.mark_reference()`` → clock reset (t = 0,
step 0 at the relaxed state). Bonds: within each domain where the gap < δ_cre ℓ; none between
domains (σ_a = 0); disk–line bonds where the line has σ_a > 0.

Cache: one ``.npz`` file per scene, named ``<case_cache_key(case, "relaxed")>.npz`` in
``cache_dir`` (default ``<case dir>/.slidesim-cache/``), written atomically
(:mod:`slidesim.io.atomic`) and read with ``allow_pickle=False``. It holds the deposited
packing, ``sim.state_dict()`` of the prepared scene and the relaxation report. Reloading
rebuilds the scene with :func:`build_simulation` from the cached packing and loads the state,
so a reloaded scene steps bit-identically to the freshly prepared one. A file whose
``PREPARE_FORMAT`` differs from this code's is ignored, and one that cannot be read (empty,
truncated, garbage: the archive's CRC-32 of every member is checked on reading) is ignored with
a warning; both are rebuilt. Before building, the cache folder is checked writable (an
:class:`~slidesim.errors.InputError` names it otherwise, before any work) and the entry is
locked (``<entry>.lock``): a second preparation of the same scene waits for the first and then
loads its result.
"""

from __future__ import annotations

import json
import logging
import time
import warnings
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from slidesim import __version__
from slidesim.case import LoadedCase, case_cache_key
from slidesim.io.atomic import atomic_path
from slidesim.io.folders import require_writable, waiting_lock
from slidesim.scene.build import build_simulation
from slidesim.scene.deposition import Packing, deposit
from slidesim.scene.relax import (RelaxationCriterion, RelaxationNotReachedError,
                                  RelaxationWarning, SlopeRelaxation, bond_counts, relax_slope)
from slidesim.scene.sizes import size_distributions  # noqa: F401  (re-exported)

log = logging.getLogger(__name__)

PREPARE_FORMAT = 5
"""Bumped when the preparation procedure or the cache file layout changes."""

CACHE_DIR_NAME = ".slidesim-cache"

Progress = Callable[[str, dict], None]
"""``progress(stage, info)``: see :func:`prepare`."""


@dataclass
class PreparedScene:
    """A relaxed, bonded scene ready for the triggers.

    sim: the :class:`~slidesim.simulation.Simulation` (clock at t = 0, reference positions
    marked, bonds created); packing: the deposited :class:`Packing` it was built from;
    relaxation: the :class:`SlopeRelaxation` (settle and equilibrate reports); cache_key;
    cache_path (None when not cached); from_cache: loaded from the cache rather than computed; timings: seconds per stage
    ("deposit", "build", "relax" (both stages and the bonds), "save" or "load",
    "total"); bonds: count by kind
    ({"disk_disk": n, "line:<name>": n, ...}); figures: paths written (if an output dir was
    given).
    """

    sim: object
    packing: Packing
    relaxation: SlopeRelaxation
    cache_key: str
    cache_path: Path | None
    from_cache: bool
    timings: dict = field(default_factory=dict)
    bonds: dict = field(default_factory=dict)
    figures: list = field(default_factory=list)

    def relaxed_packing(self) -> Packing:
        """The current disks of ``sim`` as a :class:`Packing` (domain = section index)."""
        return packing_of(self.sim, self.packing.domain_names)

    def summary(self) -> dict:
        """JSON-compatible summary (for ``slidesim prepare --json``)."""
        return {
            "n_disks": int(self.sim.disks.n),
            "domains": list(self.packing.domain_names),
            "deposited_solid_fraction": dict(self.packing.solid_fraction),
            "relaxation": self.relaxation.as_dict(),
            "bonds": dict(self.bonds),
            "cache_key": self.cache_key,
            "cache_path": None if self.cache_path is None else str(self.cache_path),
            "from_cache": self.from_cache,
            "timings_s": dict(self.timings),
            "figures": [str(p) for p in self.figures],
        }


# ------------------------------------------------------------------------------ pieces
def deposition_seed(case) -> int:
    seed = case.run.preparation.deposition.seed
    return int(case.run.seed if seed is None else seed)


def deposit_case(loaded: LoadedCase) -> Packing:
    """The geometric deposit of every domain of a loaded case's section (its grains and
    seed)."""
    case = loaded.case
    return deposit(loaded.section, size_distributions(case), seed=deposition_seed(case))


def packing_of(sim, domain_names) -> Packing:
    """The disks of a scene built by :func:`build_simulation` as a :class:`Packing`."""
    group_names = sim.table.names
    index = {name: k for k, name in enumerate(domain_names)}
    domain = np.array([index[group_names[g]] for g in sim.disks.group], np.int32)
    return Packing(sim.disks.x.copy(), sim.disks.r.copy(), domain, list(domain_names))


def finish_preparation(sim) -> None:
    """Reference positions and a clock at zero at the relaxed state."""
    sim.mark_reference()
    sim.t, sim.n_steps, sim.nonconverged_steps, sim.contact_updates = 0.0, 0, 0, 0
    sim.history.rows.clear()
    sim.stats = None


def _method_options(case) -> dict:
    from slidesim.scene.relax import CREEP_PRE_SETTLE_S, CREEP_RAMP_S

    method = relaxation_method(case)
    if method == "creep":
        return {"method": method, "pre_settle_s": CREEP_PRE_SETTLE_S, "ramp_s": CREEP_RAMP_S,
                "cement_lines": getattr(case.run.preparation.relaxation,
                                        "cement_lines_at_rest", None)}
    return {"method": method}


def relaxation_dt(case) -> float | None:
    """Δt of the relaxation (s): ``run.preparation.relaxation.dt_s`` where the case schema has
    that field and it is set (it is then part of the cache key), else None: the run's Δt."""
    return getattr(case.run.preparation.relaxation, "dt_s", None)


def relaxation_method(case) -> str:
    """``run.preparation.relaxation.method`` ("settle_then_bond" where the schema lacks it)."""
    return getattr(case.run.preparation.relaxation, "method", None) or "settle_then_bond"


def default_cache_dir(case) -> Path:
    """``<case dir>/.slidesim-cache``."""
    return Path(case.base_dir) / CACHE_DIR_NAME


# ------------------------------------------------------------------------------ cache file
def save_scene(path: Path, case, packing: Packing, sim, report: SlopeRelaxation,
               key: str) -> None:
    """Write the cache file atomically (:mod:`slidesim.io.atomic`)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = {"format": PREPARE_FORMAT, "version": __version__, "cache_key": key,
            "domain_names": list(packing.domain_names),
            "solid_fraction": packing.solid_fraction, "misses": packing.misses,
            "relaxation": report.as_dict()}
    arrays = {"packing.x": packing.x, "packing.r": packing.r, "packing.domain": packing.domain,
              "meta": np.array(json.dumps(meta))}
    for name, value in sim.state_dict().items():
        arrays[f"state/{name}"] = value
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)


def load_scene(path: Path, loaded: LoadedCase, key: str):
    """(sim, packing, report) of ``loaded`` from a cache file, or None if it is absent, stale
    or unreadable."""
    path = Path(path)
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            if meta.get("format") != PREPARE_FORMAT or meta.get("cache_key") != key:
                return None
            packing = Packing(data["packing.x"], data["packing.r"], data["packing.domain"],
                              list(meta["domain_names"]), dict(meta["solid_fraction"]),
                              dict(meta["misses"]))
            state = {name[len("state/"):]: data[name] for name in data.files
                     if name.startswith("state/")}
    # a damaged archive fails in zipfile (bad CRC, truncated), zlib, numpy's parser (EOFError
    # for an empty file) or json, each with its own exception
    except (OSError, EOFError, ValueError, KeyError, TypeError, zipfile.BadZipFile,
            zlib.error) as exc:
        log.warning("ignoring unreadable scene cache %s (%s: %s); rebuilding it", path,
                    type(exc).__name__, exc)
        return None
    try:
        report = SlopeRelaxation.from_dict(meta["relaxation"])
        sim = build_simulation(loaded.case, loaded.section, packing)
        if len(state["disks.r"]) != sim.disks.n:
            raise ValueError("the number of disks differs from the packing's")
        sim.load_state_dict(state)
    except (KeyError, TypeError, ValueError) as exc:
        log.warning("ignoring inconsistent scene cache %s (%r); rebuilding it", path, exc)
        return None
    return sim, packing, report


# ------------------------------------------------------------------------------ prepare
def _load_timed(path: Path | None, loaded: LoadedCase, key: str, timings: dict):
    if path is None:
        return None
    t = time.perf_counter()
    cached = load_scene(path, loaded, key)
    if cached is not None:
        timings["load"] = time.perf_counter() - t
        log.debug("scene cache hit: %s (read in %.2f s)", path, timings["load"])
    return cached


def _build(loaded: LoadedCase, path: Path | None, key: str, notify: Progress, timings: dict,
           raise_if_not_relaxed: bool, equilibrate: bool):
    """Deposit, build, relax and bond the scene (and cache it at ``path``)."""
    log.debug("scene cache miss: %s; building the scene", path if path else "no cache")
    case = loaded.case
    t = time.perf_counter()
    notify("deposit", {})
    packing = deposit_case(loaded)
    timings["deposit"] = time.perf_counter() - t
    notify("build", {"n_disks": packing.n})
    t = time.perf_counter()
    sim = build_simulation(case, loaded.section, packing)
    timings["build"] = time.perf_counter() - t
    t = time.perf_counter()
    report = relax_slope(sim, RelaxationCriterion.from_case(case), progress=notify,
                         raise_if_not_reached=raise_if_not_relaxed,
                         dt=relaxation_dt(case), equilibrate=equilibrate,
                         **_method_options(case))
    finish_preparation(sim)
    timings["relax"] = time.perf_counter() - t
    if path is not None:
        t = time.perf_counter()
        save_scene(path, case, packing, sim, report, key)
        timings["save"] = time.perf_counter() - t
        notify("cache", {"path": str(path), "hit": False})
    return sim, packing, report


def prepare(loaded: LoadedCase, cache_dir: str | Path | None = None,
            progress: Progress | None = None, out_dir: str | Path | None = None,
            use_cache: bool = True, raise_if_not_relaxed: bool = False,
            equilibrate: bool = True) -> PreparedScene:
    """Deposit, build, relax and bond the scene of a loaded case
    (:func:`slidesim.case.load_case`), or load it from the cache.

    ``cache_dir``: folder of the cache files (default ``<case dir>/.slidesim-cache``);
    ``use_cache=False`` neither reads nor writes it. ``progress(stage, info)`` reports each stage
    ("deposit", "build", "relax", "bonds", "cache", "done"; ``info`` for "relax" is the dict of
    :func:`slidesim.scene.relax.relax` plus ``"stage"``: "settle" or "equilibrate").
    ``out_dir``: if given, the figures ``section.png`` (the section with its named lines), ``relaxed.png`` (the relaxed packing
    coloured by layer) and ``relaxed_detail.png`` (its lowest part, e.g. the toe) are written
    there. A relaxation that does not reach its criterion warns
    (:class:`RelaxationWarning`, again when loaded from the cache) and the report says so;
    ``raise_if_not_relaxed`` raises instead (nothing is cached then). ``equilibrate=False``
    skips the bonded relaxation stage (:func:`relax_slope`): the scene is cemented right after
    settling, with the case's parameters restored but not yet in equilibrium with them; it is
    cached as ``<key>-unequilibrated.npz``.
    """
    start = time.perf_counter()
    notify = progress or (lambda stage, info: None)
    key = case_cache_key(loaded, "relaxed")
    path = None
    if use_cache:
        path = Path(cache_dir) if cache_dir is not None else default_cache_dir(loaded.case)
        path = path / (f"{key}.npz" if equilibrate else f"{key}-unequilibrated.npz")
    timings: dict[str, float] = {}
    cached = _load_timed(path, loaded, key, timings)
    if cached is None and path is not None:
        # about to build: the cache must take the result, and one builder at a time
        require_writable(path.parent, "the scene cache folder",
                         "choose a writable one with --cache-dir (or run `slidesim prepare` "
                         "with --no-cache), or fix its permissions")
        with waiting_lock(path.with_name(path.name + ".lock"),
                          lambda: notify("cache", {"path": str(path), "hit": False,
                                                   "waiting": True})):
            cached = _load_timed(path, loaded, key, timings)  # built meanwhile by the holder?
            if cached is None:
                built = _build(loaded, path, key, notify, timings, raise_if_not_relaxed,
                               equilibrate)
    elif cached is None:
        built = _build(loaded, None, key, notify, timings, raise_if_not_relaxed, equilibrate)
    if cached is not None:
        sim, packing, report = cached
        notify("cache", {"path": str(path), "hit": True})
        if not report.reached:
            message = f"cached scene {path.name} is NOT relaxed: {report.summary()}"
            if raise_if_not_relaxed:
                raise RelaxationNotReachedError(message)
            warnings.warn(message, RelaxationWarning, stacklevel=2)
        from_cache = True
    else:
        sim, packing, report = built
        from_cache = False
    scene = PreparedScene(sim, packing, report, key, path, from_cache, timings,
                          bond_counts(sim))
    if out_dir is not None:
        scene.figures = write_figures(scene, loaded.section, out_dir)
    timings["total"] = time.perf_counter() - start
    log.debug("preparation timings: %s", ", ".join(f"{k} {v:.2f} s" for k, v in timings.items()))
    notify("done", scene.summary())
    return scene


def write_figures(scene: PreparedScene, section, out_dir: str | Path,
                  prefix: str = "") -> list[Path]:
    """``<prefix>section.png``, ``<prefix>relaxed.png`` and ``<prefix>relaxed_detail.png`` of
    ``scene``, prepared in the cross-section ``section``."""
    from slidesim.io.section_figures import plot_packing, plot_section

    out_dir = Path(out_dir)
    relaxed = scene.relaxed_packing()
    rep = scene.relaxation.final
    # per-layer solid fraction of the relaxed packing (legend of plot_packing)
    from slidesim.scene.relax import packing_solid_fraction

    relaxed.solid_fraction = {
        name: packing_solid_fraction(relaxed.x[relaxed.domain == k], relaxed.r[relaxed.domain == k])
        for k, name in enumerate(relaxed.domain_names)}
    title = (f"relaxed: {relaxed.n} disks, "
             f"{'equilibrium' if scene.relaxation.reached else 'NOT relaxed'} "
             f"after {scene.relaxation.settle.time_s + rep.time_s:.3g} s, "
             f"ν = {rep.solid_fraction:.3f}, Z = {rep.coordination:.2f}, "
             f"{scene.relaxation.bonds_created - scene.relaxation.bonds_broken} bonds")
    # detail: the lowest part of the packing (the toe of a slope), 8 % of the section wide
    xmin, ymin, xmax, ymax = section.bounds
    width = 0.08 * (xmax - xmin)
    low = int(np.argmin(relaxed.x[:, 1]))
    cx, cy = relaxed.x[low]
    window = (cx - 0.7 * width, cy - 0.1 * width, cx + 0.3 * width, cy + 0.4 * width)
    return [plot_section(section, out_dir / f"{prefix}section.png",
                         title=f"cross-section: {', '.join(section.domain_names)}"),
            plot_packing(relaxed, section, out_dir / f"{prefix}relaxed.png", title=title),
            plot_packing(relaxed, section, out_dir / f"{prefix}relaxed_detail.png",
                         title=title + " (detail)", window=window)]
