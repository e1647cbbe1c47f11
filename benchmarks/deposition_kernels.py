"""The three deposition kernels on the same diameters: what replacing the laboratory sample's
and the test piles' kernels by the section kernel would change (docs/architecture.md,
"Three deposition kernels").

- ``labtests.sample.deposit_lowest`` (lowest position in an open box, every placed disk a
  candidate) against ``scene.deposition.deposit`` on the box as a polygon, with the sample's
  diameters in the sample's order (UniformByVolume(1, 4 m), the box of ``make_sample``);
- ``packing.dense_packing`` (drop and roll from lattice sites) against the same section kernel
  on its box and diameters.

For each: how many centres are bit-identical, where the first one differs, the CPU times (s),
and for the piles the solid fraction below the free surface.
Run: ``python benchmarks/deposition_kernels.py [--lab 150:1,400:1 ...] [--piles 1000,8000]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import shapely

from slidesim.labtests.sample import deposit_lowest
from slidesim.packing import default_width, dense_packing
from slidesim.scene import UniformByVolume
from slidesim.scene.crosssection import CrossSection, Domain
from slidesim.scene.deposition.fill import _deposit_domain


class GivenDiameters:
    """A size distribution handing out given diameters (m) in their order; once they are used
    up, disks too large for any box, so that the deposition ends by ``max_misses``."""

    def __init__(self, diameters, d_min: float, d_max: float):
        self.diameters = np.asarray(diameters, float)
        self.d_min, self.d_max = float(d_min), float(d_max)
        self.used = 0

    def mean_area_by_number(self) -> float:
        return float(np.mean(0.25 * np.pi * self.diameters ** 2))

    def sample(self, n: int, rng) -> np.ndarray:
        out = self.diameters[self.used:self.used + n]
        self.used += len(out)
        return np.concatenate([out, np.full(n - len(out), 1e3 * self.d_max)])


def section_kernel(diameters, d_min: float, d_max: float, width: float, height: float):
    """(centres (n, 2) m, radii (n,) m, CPU s) of the section kernel in [0, width] × [0, height]
    (one domain filled as ``deposit`` fills each; the section checks are skipped: a box has no
    line under it)."""
    section = CrossSection(domains=[Domain("box", shapely.box(0.0, 0.0, width, height), "m")])
    start = time.process_time()
    x, r, _ = _deposit_domain(section, "box", GivenDiameters(diameters, d_min, d_max),
                              np.random.default_rng(0), 0.0, None, 1)
    return x, r, time.process_time() - start


def _differences(xa, xb) -> str:
    m = min(len(xa), len(xb))
    dev = np.linalg.norm(xa[:m] - xb[:m], axis=1)
    first = int(np.argmax(dev > 0)) if np.any(dev > 0) else m
    return (f"bit-identical centres {np.count_nonzero(dev == 0)}/{m}, first difference at "
            f"disk {first}, median |Δx| {np.median(dev):.3g} m")


def lab(n: int, seed: int) -> str:
    d = UniformByVolume(1.0, 4.0).sample(n, np.random.default_rng(seed))
    area = float(np.sum(0.25 * np.pi * d ** 2))
    width = float(np.sqrt(area / 0.8 / 2.0))  # make_sample's box, aspect 2
    start = time.process_time()
    xa = deposit_lowest(d, width)
    t_lab = time.process_time() - start
    xb, _, t_section = section_kernel(d, 1.0, 4.0, width, 4.0 * area / width + 40.0)
    first_y = int(np.argmax(xa[:, 1] != xb[:, 1])) if np.any(xa[:, 1] != xb[:, 1]) else n
    return (f"lab sample n={n} seed={seed}: {_differences(xa, xb)}; first height differing at "
            f"disk {first_y}; first centres lab {np.round(xa[:2], 3).tolist()}, section "
            f"{np.round(xb[:2], 3).tolist()}; CPU lab {t_lab:.2f} s, section {t_section:.2f} s")


def _solid_fraction(x, r, width: float, d_max: float) -> float:
    """Disk area / box area below the 95th percentile of the tops less one d_max."""
    top = float(np.percentile(x[:, 1] + r, 95)) - 2.0 * d_max
    below = x[:, 1] < top
    return float(np.sum(np.pi * r[below] ** 2) / (width * top))


def pile(n: int) -> str:
    d_min, d_max = 0.8, 1.2
    start = time.process_time()
    xa, r = dense_packing(n, d_min, d_max, seed=0)
    t_pile = time.process_time() - start
    width = default_width(n, d_min, d_max)
    area = float(np.sum(np.pi * r ** 2))
    xb, rb, t_section = section_kernel(2.0 * r, d_min, d_max, width, 4.0 * area / width + 20.0)
    return (f"pile n={n}: {_differences(xa, xb)}; ν drop-and-roll "
            f"{_solid_fraction(xa, r, width, d_max):.3f}, section "
            f"{_solid_fraction(xb, rb, width, d_max):.3f}; CPU drop-and-roll {t_pile:.2f} s, "
            f"section {t_section:.2f} s")


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--lab", default="150:1,400:1,400:2,400:3,2000:1",
                        help="n:seed of the laboratory samples, comma-separated")
    parser.add_argument("--piles", default="1000,8000,32000", help="n of the piles")
    args = parser.parse_args()
    deposit_lowest(np.full(3, 1.0), 4.0)  # compile or load the kernels first
    dense_packing(10, 0.8, 1.2)
    section_kernel(np.full(3, 1.0), 1.0, 1.0, 4.0, 4.0)
    for item in args.lab.split(","):
        n, seed = item.split(":")
        print(lab(int(n), int(seed)), flush=True)
    for n in args.piles.split(","):
        print(pile(int(n)), flush=True)


if __name__ == "__main__":
    main()
