"""A whole case run with the CPU time of each step phase: where a run's time goes.

``python benchmarks/run_phases.py CASE OUT CACHE_DIR [SETTING=VALUE ...]`` runs CASE as
``slidesim run`` does (from the cached preparation in CACHE_DIR, no figures, no VTK; each
SETTING=VALUE replaces a field of the run's :class:`~slidesim.solver_settings.SolverSettings`,
e.g. ``method=domain_gauss_seidel``, on the same prepared scene) and prints one JSON object: the
run's CPU time (s, ``time.process_time``), its wall time and the CPU seconds of each phase of
:func:`slidesim.step.step`. The rest of ``total_cpu_s`` is the run loop's own: the recorder,
output masks, frames, checkpoints and result files. CPU, not wall, time: the figures stay
comparable on a shared machine (the clock is replaced process-wide, so the run's own "wall"
times in its summary are CPU times too).
"""

import dataclasses
import json
import sys
import time

from slidesim import simulation
from slidesim import step as phases
from slidesim import run

TIMERS: dict[str, float] = {}
_STEP = phases.step


def timed_step(sim, timers=None):
    """:func:`slidesim.step.step` adding each phase's CPU seconds to ``TIMERS``."""
    return _STEP(sim, TIMERS)


def with_settings(changes: dict):
    """Replace ``run.scene_from_case`` by one that changes the scene's solver settings."""
    build = run.scene_from_case

    def scene_from_case(*args, **kwargs):
        scene = build(*args, **kwargs)
        solver = scene.sim.solver
        typed = {k: type(getattr(solver, k))(v) for k, v in changes.items()}
        scene.sim.solver = dataclasses.replace(solver, **typed)
        return scene

    run.scene_from_case = scene_from_case


def main(case: str, out: str, cache_dir: str, *settings: str) -> dict:
    wall_clock = time.perf_counter
    wall_start = wall_clock()
    phases.time.perf_counter = time.process_time  # the phase timers read CPU time
    simulation.phases.step = timed_step
    changes = dict(item.split("=", 1) for item in settings)
    if changes:
        with_settings(changes)
    start = time.process_time()
    run.run_case(case, out, cache_dir=cache_dir, vtk=False, progress=False, overwrite=True,
                 figures=False)
    total = time.process_time() - start
    ranked = sorted(TIMERS.items(), key=lambda kv: -kv[1])
    return {"settings": changes, "total_cpu_s": round(total, 2),
            "wall_s": round(wall_clock() - wall_start, 2),
            **{name: round(s, 2) for name, s in ranked}}


if __name__ == "__main__":
    print(json.dumps(main(*sys.argv[1:])))
