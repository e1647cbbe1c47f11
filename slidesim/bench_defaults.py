"""The benchmark's pile sizes and solver variants, importable without the engine (numba), so
that ``slidesim --help`` stays fast. :mod:`slidesim.bench` re-exports both."""

SIZES = (1000, 4000, 16000, 64000)
"""Default pile sizes, disks."""

SOLVERS = ("gauss_seidel", "coloured_gauss_seidel", "domain_gauss_seidel",
           "gauss_seidel+anderson", "coloured_gauss_seidel+anderson", "mprgp")
"""The solver variants compared: a method, "+anderson" for the accelerated sweeps."""
