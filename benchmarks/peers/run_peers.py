"""The column collapse side by side in slidesim, YADE and Siconos, from one packing per size.

    python benchmarks/peers/run_peers.py                       # N = 500, 2000; 4 s each
    python benchmarks/peers/run_peers.py --sizes 500 --codes slidesim,yade --yade-tc 0.0012
    python benchmarks/peers/run_peers.py --sizes 2000 --duration siconos=0.5

Installs Debian's ``yade`` and ``python3-siconos`` when they are missing (``apt-get``, as
root; otherwise it says so and runs without them). For each size it settles slidesim's column
(``slidesim.bench_column.settled_column``, seed 0), writes it to
``runs/peers/column_n<N>_a<aspect>.npz`` (``column_scene.py``: positions, radii, box lines)
and runs every code from that file: slidesim in this process (the default solver, the
``bench_column.collapse`` machinery), YADE as ``yade -j1 -n -x yade_column.py`` and Siconos as
``/usr/bin/python3 siconos_column.py``. Each row records the load average before and after,
the code's CPU time over its stepping loop and the whole child process's user + sys time.
Writes ``--out`` (JSON) and the Markdown table beside it (``.md``).
"""

from __future__ import annotations

import json
import os
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

import click

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from column_scene import max_overlap, read_packing, write_packing

SYSTEM_PYTHON = "/usr/bin/python3"
PACKAGES = {"yade": "yade", "siconos": "python3-siconos"}
CODES = ("slidesim", "yade", "siconos")


def available(code: str) -> bool:
    if code == "yade":
        return shutil.which("yade") is not None
    if code == "siconos":
        return subprocess.run([SYSTEM_PYTHON, "-c", "import siconos.mechanics.collision"],
                              capture_output=True, check=False).returncode == 0
    return True


def install_missing(codes) -> list[str]:
    """Install the Debian packages of the missing peers; the codes that can run."""
    missing = [c for c in codes if c in PACKAGES and not available(c)]
    if missing:
        if os.geteuid() != 0:
            click.echo(f"not root: skipping {', '.join(missing)} (apt-get install -y "
                       f"{' '.join(PACKAGES[c] for c in missing)})", err=True)
        else:
            env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
            subprocess.run(["apt-get", "install", "-y"] + [PACKAGES[c] for c in missing],
                           check=False, env=env)
    return [c for c in codes if available(c)]


def versions() -> dict:
    out = {}
    for code, package in PACKAGES.items():
        res = subprocess.run(["dpkg-query", "-W", "-f=${Version}", package],
                             capture_output=True, text=True, check=False)
        out[code] = res.stdout.strip() if res.returncode == 0 else None
    from slidesim import __version__
    out["slidesim"] = __version__
    return out


def packing_file(n: int, aspect: float, folder: Path, fresh: bool) -> Path:
    """The settled column of ``n`` disks, written once (reused unless ``fresh``)."""
    from slidesim import bench_column

    path = folder / f"column_n{n}_a{aspect:g}.npz"
    if path.exists() and not fresh:
        return path
    x, r, width = bench_column.settled_column(n, aspect)
    height = 3.0 * float((x[:, 1] + r).max())  # the box of bench_column._scene
    lines = {"floor": [(0.0, 0.0), (width + 40.0 * height, 0.0)],
             "left": [(0.0, height), (0.0, 0.0)]}
    return write_packing(path, x, r, lines, width, mu=bench_column.MU, dt=bench_column.DT,
                         front_times=bench_column.FRONT_TIMES)


def run_slidesim(path: Path, duration: float) -> dict:
    from dataclasses import asdict

    from slidesim import bench_column

    packing = read_packing(path)
    state = (packing["x"], packing["r"], packing["width"])
    res = asdict(bench_column.collapse(state, duration=duration, dt=packing["dt"]))
    res["code"] = "slidesim"
    res["initial_overlap_check_rel"] = max_overlap(packing["x"], packing["r"]) / (
        2.0 * float(packing["r"].mean()))
    return res


def run_child(command: list[str], out: Path, env=None) -> dict:
    """Run one peer script; its JSON plus the child's user + sys CPU time and wall time."""
    out.unlink(missing_ok=True)  # no stale report from an earlier run
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall0 = time.perf_counter()
    proc = subprocess.run(command, capture_output=True, text=True, env=env, check=False)
    wall = time.perf_counter() - wall0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    partial = out.exists() and json.loads(out.read_text()).get("complete") is False
    if partial:  # stopped (e.g. for time) after a partial report: keep what it measured
        click.echo(f"{' '.join(command)} stopped ({proc.returncode}): keeping its partial "
                   "report", err=True)
    elif proc.returncode != 0 or not out.exists():
        raise RuntimeError(f"{' '.join(command)} failed ({proc.returncode}):\n"
                           f"{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}")
    res = json.loads(out.read_text())
    res.setdefault("complete", True)
    res["process_cpu_s"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    res["process_wall_s"] = wall
    res["command"] = " ".join(command)
    return res


def run_yade(path: Path, duration: float, out: Path, options: list[str]) -> dict:
    env = dict(os.environ, OMP_NUM_THREADS="1")
    return run_child(["yade", "-j1", "-n", "-x", str(HERE / "yade_column.py"), str(path),
                      str(out), "--duration", f"{duration:g}"] + options, out, env)


def run_siconos(path: Path, duration: float, out: Path, options: list[str]) -> dict:
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    return run_child([SYSTEM_PYTHON, str(HERE / "siconos_column.py"), str(path), str(out),
                      "--duration", f"{duration:g}"] + options, out, env)


def table(rows: list[dict]) -> str:
    """The Markdown table of the rows."""
    head = ("| N | code | simulated s | CPU s per simulated s | wall s | largest overlap created "
            "/ d̄ | front at 1, 2, 3, 4 s (m) | load average (1 min, before → after) |\n"
            "| ---: | --- | ---: | ---: | ---: | ---: | --- | --- |\n")
    lines = []
    for row in rows:
        fronts = ", ".join(f"{f:.1f}" for f in row["front_m"]) or "—"
        load = f"{row['load_before'][0]:.2f} → {row['load_after'][0]:.2f}"
        n = f"{row['n_disks']:,}".replace(",", " ")
        stopped = "" if row.get("complete", True) else " (stopped for time)"
        lines.append(f"| {n} | {row['label']}{stopped} | {row['simulated_s']:.2f} | "
                     f"{row['cpu_per_simulated_s']:.1f} | {row['wall_s']:.0f} | "
                     f"{row['max_overlap_rel']:.1e} | {fronts} | {load} |")
    return head + "\n".join(lines) + "\n"


def _durations(spec: str, default: float) -> dict:
    out = {code: default for code in CODES}
    for item in filter(None, spec.split(",")):
        code, _, value = item.partition("=")
        out[code] = float(value)
    return out


@click.command()
@click.option("--sizes", default="500,2000", show_default=True)
@click.option("--aspect", default=1.0, show_default=True, type=float)
@click.option("--codes", default=",".join(CODES), show_default=True)
@click.option("--duration", default="", help="per code, s: e.g. siconos=1,yade=4 (default 4)")
@click.option("--yade-tc", default="0.0028,0.0012", show_default=True,
              help="s, YADE's contact times: one run each ('' for yade_column.py's default)")
@click.option("--yade-options", default="", help="passed to yade_column.py, e.g. '--en 0.05'")
@click.option("--siconos-options", default="", help="passed to siconos_column.py")
@click.option("--label", default="", help="appended to the code's name in the table")
@click.option("--fresh", is_flag=True, help="settle and write the packings again")
@click.option("--merge", multiple=True, type=click.Path(exists=True),
              help="run nothing: gather the rows of these JSON files (runs made apart) into --out")
@click.option("--out", default="docs/figures/benchmarks/peers_column.json", show_default=True,
              type=click.Path())
def main(sizes, aspect, codes, duration, yade_tc, yade_options, siconos_options, label, fresh,
         merge, out):
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if merge:
        rows = [row for path in merge for row in json.loads(Path(path).read_text())]
        rows.sort(key=lambda row: (row["n_disks"], CODES.index(row["code"]), row["label"]))
        out.write_text(json.dumps(rows, indent=1))
        out.with_suffix(".md").write_text(table(rows))
        click.echo(out)
        return
    codes = install_missing([c for c in codes.split(",") if c])
    durations = _durations(duration, 4.0)
    folder = Path("runs/peers")
    rows = json.loads(out.read_text()) if out.exists() else []
    meta = {"versions": versions(), "cpu_count": os.cpu_count()}
    jobs = []  # (code, label, extra options)
    for code in codes:
        if code == "yade" and yade_tc:
            jobs += [(code, f"tc {float(tc) * 1e3:g} ms", ["--tc", tc]) for tc in yade_tc.split(",")]
        else:
            jobs.append((code, "", []))
    for n in (int(s) for s in sizes.split(",")):
        path = packing_file(n, aspect, folder, fresh)
        for code, job_label, extra in jobs:
            full_label = " ".join(filter(None, (job_label, label)))
            load_before = os.getloadavg()
            slug = "".join(ch if ch.isalnum() or ch in "._" else "_" for ch in full_label)
            child_out = folder / f"{code}_n{n}_a{aspect:g}{'_' + slug if slug else ''}.json"
            if code == "slidesim":
                row = run_slidesim(path, durations[code])
            elif code == "yade":
                row = run_yade(path, durations[code], child_out, extra + yade_options.split())
            else:
                row = run_siconos(path, durations[code], child_out, siconos_options.split())
            row.update(load_before=load_before, load_after=os.getloadavg(), aspect=aspect,
                       packing=str(path), label=" ".join(filter(None, (code, full_label))),
                       **meta)
            rows.append(row)
            fronts = ", ".join(f"{f:.1f}" for f in row["front_m"])
            click.echo(f"n {n} {row['label']}: {row['cpu_per_simulated_s']:.1f} CPU s/s over "
                       f"{row['simulated_s']:.2f} s ({row['wall_s']:.0f} s wall), overlap "
                       f"{row['max_overlap_rel']:.1e} d, front {fronts} m, load "
                       f"{load_before[0]:.2f} → {row['load_after'][0]:.2f}", err=True)
            out.write_text(json.dumps(rows, indent=1))
            out.with_suffix(".md").write_text(table(rows))
    click.echo(out)


if __name__ == "__main__":
    main()
