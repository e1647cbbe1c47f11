"""The one JSON sanitiser of slidesim: every summary.json, calibration table and report passes
through :func:`finite` before ``json.dumps(..., allow_nan=False)``."""

from __future__ import annotations

import math

import numpy as np


def finite(obj):
    """A JSON-ready copy of ``obj``: non-finite floats (an undefined fit, a missing estimate)
    become None, numpy scalars and arrays become Python numbers and lists, tuples lists;
    dicts and lists are copied recursively, anything else is returned as it is."""
    if isinstance(obj, dict):
        return {k: finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.ndarray):
        return finite(obj.tolist())
    return obj
