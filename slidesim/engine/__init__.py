"""The numba kernels: arrays and scalars in, no I/O.

Threading layer: numba picks TBB first when a system libtbb is installed, and TBB's scheduler
can spin for ever in its finalisation at interpreter exit (a process that has run a parallel
kernel then never ends). Unless the user chose a layer (``NUMBA_THREADING_LAYER`` or
``NUMBA_THREADING_LAYER_PRIORITY``), the parallel kernels prefer OpenMP, then the workqueue, then
TBB. The layer does not change the results: the coloured sweeps' sums are taken in fixed blocks
(docs/engine.md, "Solvers")."""

import os

import numba

if not {"NUMBA_THREADING_LAYER", "NUMBA_THREADING_LAYER_PRIORITY"} & set(os.environ):
    numba.config.THREADING_LAYER_PRIORITY = ["omp", "workqueue", "tbb"]
