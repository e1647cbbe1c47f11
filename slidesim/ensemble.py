"""Case ensembles on Dask (``slidesim ensemble``): every member of an
:class:`~slidesim.ensemble_spec.Ensemble` run with :func:`slidesim.run.run_case`, resumable, and
its tables (:mod:`slidesim.ensemble_table`).

The ensemble folder ``DIR`` holds

- ``ensemble.json``: the ensemble (the case's hash, the ``--vary`` values, the seeds, the
  members); a command whose ensemble differs is refused, the same command continues;
- ``members/<id>/case.yaml``: the member's full case file, and beside it what ``slidesim run``
  writes (``result.h5``, ``summary.json``, ``figures/``, ``vtk/`` with ``--vtk``), or
  ``error.json`` when the member failed without a summary;
- ``ensemble.csv``, ``ensemble_summary.csv`` and ``ensemble_summary.json``, rewritten
  atomically as members finish.

A member with a complete ``summary.json`` (written atomically, last) is done and never rerun; a
member killed before it resumes from its checkpoint when it has one, and starts again
otherwise; a failed member (``error.json``) is tried again. One task per member runs on
:func:`slidesim.cluster.run_tasks` (a LocalCluster, a scheduler address or ``synchronous``).
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from slidesim.cluster import TaskFailure, failure_text, run_tasks
from slidesim.ensemble_spec import Ensemble, Member
from slidesim.errors import InputError

SPEC_NAME = "ensemble.json"
MEMBERS_DIR = "members"
CASE_NAME = "case.yaml"
ERROR_NAME = "error.json"
SUMMARY_NAME = "summary.json"


def read_summary(folder: Path) -> dict | None:
    """The member's summary.json if it is complete (readable JSON with a status), else None."""
    try:
        summary = json.loads((folder / SUMMARY_NAME).read_text())
    except (OSError, ValueError):
        return None
    return summary if isinstance(summary, dict) and "status" in summary else None


def _read_error(folder: Path) -> str | None:
    try:
        return str(json.loads((folder / ERROR_NAME).read_text())["error"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _write_error(folder: Path, message: str) -> None:
    from slidesim.io.atomic import write_text

    write_text(folder / ERROR_NAME, json.dumps({"error": message}, ensure_ascii=False))


def run_member(folder: str, cache_dir: str | None, vtk: bool, figures: bool) -> dict:
    """One member, on a worker: run ``folder/case.yaml`` into ``folder`` (resumed from its
    checkpoint if a killed run left one). Returns ``{"status"}`` or ``{"error"}``; a failure
    is also written to ``folder/error.json``."""
    from slidesim.case import load_case
    from slidesim.run import CHECKPOINT_NAME, run_case

    path = Path(folder)
    (path / ERROR_NAME).unlink(missing_ok=True)
    options = {"vtk": vtk, "progress": False, "cache_dir": cache_dir, "figures": figures}
    try:
        loaded = load_case(path / CASE_NAME)
        resume = (path / CHECKPOINT_NAME).is_file()
        try:
            run_case(loaded, path, resume=resume, overwrite=not resume, **options)
        except InputError:
            if not resume:
                raise
            # a checkpoint this case cannot continue (another slidesim version): start again
            run_case(loaded, path, overwrite=True, **options)
    except Exception as exc:  # noqa: BLE001 — recorded in error.json and the table
        summary = read_summary(path)  # a diverged run still writes its summary
        if summary is not None:
            return {"status": summary["status"]}
        message = failure_text(exc)
        _write_error(path, message)
        return {"error": message}
    return {"status": read_summary(path)["status"]}


@dataclass
class EnsembleReport:
    """What an ensemble command did: members, skipped (done before), computed, failed."""

    out: str
    n_members: int
    skipped: int
    computed: int
    failed: int
    wall_time_s: float
    scheduler: str
    table: str
    combinations: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"ok": self.failed == 0, **asdict(self)}


def claim_spec(out: Path, ensemble: Ensemble) -> None:
    """Write ``ensemble.json``, or check the one in ``out`` is this ensemble (InputError)."""
    from slidesim.io.atomic import write_text

    path = out / SPEC_NAME
    spec = ensemble.spec()
    if path.exists():
        try:
            stored = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise InputError(f"{path} is not a readable ensemble file ({exc}): remove it or "
                             "choose another --out") from None
        if not isinstance(stored, dict) or stored.get("format") != spec["format"]:
            raise InputError(f"{path} is not a slidesim ensemble file: choose another --out")
        mine = ensemble.identity()
        differ = [k for k in mine if stored.get(k) != mine[k]]
        if differ:
            what = {"case_sha256": "the case file's content", "vary": "the --vary values",
                    "seeds": "--seeds"}
            raise InputError(
                f"{out} holds another ensemble ({', '.join(what[k] for k in differ)} "
                f"differ{'s' if len(differ) == 1 else ''} from {path}): rerun its own command "
                f"to continue it (case {stored.get('case')}, vary {json.dumps(stored.get('vary'))}"
                f", seeds {stored.get('seeds')}), or choose another --out")
        return
    write_text(path, json.dumps(spec, indent=1, ensure_ascii=False))


def _write_case(folder: Path, text: str) -> None:
    from slidesim.io.atomic import write_text

    folder.mkdir(parents=True, exist_ok=True)
    path = folder / CASE_NAME
    try:
        same = path.read_text() == text
    except OSError:
        same = False
    if not same:
        write_text(path, text)


def member_rows(out: Path, ensemble: Ensemble) -> list[dict]:
    """The rows of ``ensemble.csv`` from what the member folders hold now."""
    from slidesim.ensemble_table import member_row

    rows = []
    for m in ensemble.members:
        folder = out / MEMBERS_DIR / m.id
        summary = read_summary(folder)
        rows.append(member_row(m, summary, None if summary else _read_error(folder)))
    return rows


def run_ensemble(ensemble: Ensemble, out, scheduler: str | None = None,
                 n_workers: int | None = None, vtk: bool = False, figures: bool = True,
                 cache_dir=None,
                 progress: Callable[[Member, dict, int, int], None] | None = None,
                 ) -> EnsembleReport:
    """Run the members of ``ensemble`` that are not done into ``out`` and write its tables.

    ``scheduler``/``n_workers``: see :func:`slidesim.cluster.run_tasks`. ``cache_dir``: the
    cache of relaxed scenes (default: the case's own, ``<case dir>/.slidesim-cache``; on a
    cluster it must be a folder every worker sees, like ``out``). ``progress(member, outcome,
    done, total)`` is called as members finish. Raises :class:`InputError` when ``out`` cannot
    be written, is used by another ensemble command or holds another ensemble.
    """
    from slidesim.ensemble_table import write_tables
    from slidesim.io.folders import exclusive, require_writable
    from slidesim.scene.prepare import CACHE_DIR_NAME

    start = time.perf_counter()
    out = require_writable(Path(out), "the ensemble folder (--out)",
                           "choose a writable folder with --out")
    cache = str(Path(cache_dir) if cache_dir is not None else ensemble.base_dir / CACHE_DIR_NAME)
    busy = f"{out} is in use by another slidesim ensemble: wait for it to end, or choose another --out"
    keys = [v.key for v in ensemble.variations]
    with exclusive(out, busy):
        claim_spec(out, ensemble)
        todo = []
        for m in ensemble.members:
            folder = out / MEMBERS_DIR / m.id
            _write_case(folder, ensemble.member_text(m))
            if read_summary(folder) is None:
                todo.append(m)
        token = hashlib.sha256(str(out.resolve()).encode()).hexdigest()[:12]  # unique per DIR
        by_key = {f"slidesim-ensemble-{token}-{m.id}": m for m in todo}
        write_tables(out, member_rows(out, ensemble), keys, ensemble.spec())
        finished: list[dict] = []

        def on_result(key: str, outcome: Any) -> None:
            member = by_key[key]
            if isinstance(outcome, TaskFailure):  # the worker died or could not run it
                _write_error(out / MEMBERS_DIR / member.id, outcome.message)
                outcome = {"error": outcome.message}
            finished.append(outcome)
            write_tables(out, member_rows(out, ensemble), keys, ensemble.spec())
            if progress is not None:
                progress(member, outcome, len(finished), len(todo))

        tasks = [(key, (str(out / MEMBERS_DIR / m.id), cache, vtk, figures))
                 for key, m in by_key.items()]
        label = run_tasks(run_member, tasks, on_result, scheduler=scheduler, n_workers=n_workers,
                          what="ensembles", capture=True)
        rows = member_rows(out, ensemble)
        combos = write_tables(out, rows, keys, ensemble.spec())
    failed = sum(r["status"] == "failed" or r["status"].startswith("diverged") for r in rows)
    return EnsembleReport(str(out), len(ensemble.members), len(ensemble.members) - len(todo),
                          len(finished), failed, time.perf_counter() - start, label,
                          str(out / "ensemble.csv"), combos)
