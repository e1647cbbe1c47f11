"""A tiny landslide scene built with the Simulation API, for the runner and I/O tests.

About 40 disks in two layers on an inclined floor ``SR`` held by a toe ``BF``, with a valley
floor ``SS`` and a back wall ``HS``; a water table parallel to SR rises at 2 m/s and a line
strength with slip weakening sits on SR. ``python tests/io/tiny.py OUT [--until T] [--resume]``
runs it through :func:`slidesim.run.run_scene` (used by the subprocess resume tests).
"""

from __future__ import annotations

import sys
from functools import partial
from pathlib import Path

import numpy as np

DIP_DEG = 25.0


def tiny_scene(duration: float = 1.2, checkpoint_every: int = 100, dt: float = 2e-3,
               water: bool = True):
    from slidesim.loads.line_strength import LineStrength
    from slidesim.loads.water_table import PlaneTable, TableSchedule, WaterTable
    from slidesim.loads.water_trigger import WaterTableTrigger
    from slidesim.run import RunScene, RunSettings
    from slidesim.simulation import Simulation, SolverSettings

    sim = Simulation(dt=dt, solver=SolverSettings(tolerance=1e-4, max_sweeps=200))
    sim.add_domain("L1", mu_s=0.4, mu_r=0.05)
    sim.add_domain("L2", mu_s=0.4, mu_r=0.05)
    c, s = np.cos(np.radians(DIP_DEG)), np.sin(np.radians(DIP_DEG))
    length = 10.0
    sr = np.array([[0.0, length * s], [length * c, 0.0]])
    lines = {
        "SR": ("rupture_surface", sr),
        "BF": ("buttress", np.array([sr[1], sr[1] + [0.6, 0.8]])),
        "SS": ("separation_surface", np.array([sr[1] + [0.6, 0.8], [length * c + 1.5, -1.0],
                                                [length * c + 8.0, -1.0]])),
        "HS": ("wall", np.array([[-s * 5.0 - 0.0, length * s + c * 5.0], sr[0]])),
    }
    for name, (_, pts) in lines.items():
        sim.add_line(name, pts)
    for name in lines:
        for dom in ("L1", "L2"):
            sim.set_interaction(name, dom, mu_s=0.25 if name == "SR" else 0.5, mu_r=0.05)
    sim.set_interaction("L1", "L2", mu_s=0.4, mu_r=0.05)
    rng = np.random.default_rng(3)
    # rows of disks parallel to SR, dropped a little above it
    t_dir, n_dir = np.array([c, -s]), np.array([s, c])
    for row in range(4):
        dom = "L1" if row < 2 else "L2"
        k = np.arange(12)
        r = rng.uniform(0.28, 0.36, len(k))
        x = sr[0] + np.outer(0.5 + 0.75 * k, t_dir) + np.outer(0.4 + 0.72 * row + 0 * k, n_dir)
        sim.add_disks(dom, x, r)
    sim.run(duration=0.6)  # settle
    sim.t, sim.n_steps = 0.0, 0
    sim.mark_reference()
    strength = LineStrength("SR", residual_mu_s=0.25, mu_c=0.0, d_c=0.3).attach(sim)
    table = None
    if water:
        table = WaterTable(PlaneTable.parallel_to(sr), TableSchedule([(0.0, 0.0), (0.5, 1.0)]),
                           start_time=0.0, d_c=0.5)
        sim.add_load(table)
    from slidesim.loads import water_table

    def pore_pressure(s_, name):
        return water_table.line_forces(s_, table, name)["pore_pressure"]

    settings = RunSettings(duration_s=duration, stop_kinetic_energy_j=1e-3,
                           stop_max_velocity_m_s=1e-3, output_interval_s=0.1,
                           trigger_end_s=0.5, checkpoint_every=checkpoint_every)
    return RunScene(sim=sim, settings=settings, lines=lines, domain_names=["L1", "L2"],
                    water=table, pore_pressure=pore_pressure if water else None,
                    masks=[lambda s: {"weakened": strength.weakened(s)}]
                    + ([partial(WaterTableTrigger().output_masks, table)] if water else []),
                    case_text="# tiny test scene\n", line_friction={"SR": 0.25},
                    rebuild_id="tiny-v1")


def main(argv: list[str]) -> int:
    from slidesim.run import run_scene

    out = Path(argv[0])
    until = float(argv[argv.index("--until") + 1]) if "--until" in argv else None
    resume = "--resume" in argv
    slow = "--slow" in argv
    scene = tiny_scene()
    if slow:  # for the SIGKILL test: make each step take long enough to be interrupted
        import time

        scene.hooks.append(lambda sim: time.sleep(0.004))
    run_scene(scene, out, resume=resume, until=until, vtk=False, progress=False, figures=False)
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    sys.exit(main(sys.argv[1:]))
