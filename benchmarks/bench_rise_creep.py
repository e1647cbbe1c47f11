"""Creep of a case's relaxed slab during the first seconds of its water-table rise, by solver
setting: ``python benchmarks/bench_rise_creep.py NAME STEPS '{"min_sweeps": 2}'``.

Loads the cached relaxed scene of cases/jiufengershan/quick.yaml (prepared with the case's own
solver settings), installs its triggers, replaces the solver settings by the JSON keywords of
``slidesim.simulation.SolverSettings`` (plus ``extrapolate``: a warm start extrapolated from
the last two steps, r + a (r − r_prev), an experiment that failed) and steps STEPS steps,
printing one JSON line: CPU, sweeps a step, the disks' mean and largest displacement, the
largest speed, bonds left and non-converged steps.
"""
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

from slidesim.case import load_case
from slidesim.run import scene_from_case
from slidesim import step as phases

config = sys.argv[1]
steps = int(sys.argv[2])
case = load_case(Path(__file__).resolve().parents[1] / "cases" / "jiufengershan" / "quick.yaml")
scene = scene_from_case(case, progress=False)
sim = scene.sim
settings = sim.solver
kw = json.loads(sys.argv[3]) if len(sys.argv) > 3 else {}
extrapolate = kw.pop("extrapolate", 0.0)
sim.solver = dataclasses.replace(settings, **kw)
orig_detect = phases.detect_contacts
hist = {}
def detect_extrap(s):
    prev = (s.contacts.key.copy(), s.contacts.impulse.copy())
    orig_detect(s)
    if extrapolate and "pp" in hist and hist["pp"][0].size and s.contacts.n:
        kk, rr = hist["pp"]
        key = s.contacts.key
        where = np.minimum(np.searchsorted(kk, key), kk.size - 1)
        same = (kk[where] == key)
        # only where the previous step also had this pair (warm start nonzero or matched)
        pk = prev[0]
        w2 = np.minimum(np.searchsorted(pk, key), max(pk.size - 1, 0))
        same &= pk[w2] == key if pk.size else False
        imp = s.contacts.impulse
        imp[same] = imp[same] + extrapolate * (imp[same] - rr[where[same]])
    hist["pp"] = prev
phases.detect_contacts = detect_extrap
x0 = sim.disks.x.copy()
t0 = time.process_time()
sweeps = 0
vmax = []
for k in range(steps):
    st = sim.step()
    sweeps += st.sweeps
    if k % 50 == 49:
        vmax.append(float(np.abs(sim.disks.v).max()))
cpu = time.process_time() - t0
d = sim.disks.x - x0
disp = np.hypot(d[:, 0], d[:, 1])
print(json.dumps({"config": config, "steps": steps, "cpu_s": round(cpu, 1), "sweeps_per_step": sweeps / steps,
                  "mean_disp_m": float(disp.mean()), "max_disp_m": float(disp.max()),
                  "v_max_end": vmax[-1], "v_max_series": [round(v, 5) for v in vmax[::4]],
                  "bonds_left": int(sim.bonds.n), "water_m": float(scene.water.level(sim.t)) if hasattr(scene.water, "level") else None,
                  "nonconverged": int(sim.nonconverged_steps)}))
