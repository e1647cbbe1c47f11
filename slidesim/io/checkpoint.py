"""The checkpoint file of ``slidesim run`` (``checkpoint.npz``): data only, checked, identified.

A checkpoint is a file users move between machines, so reading one must never run code: it is
a NumPy ``.npz`` archive read with ``allow_pickle=False`` (plain arrays, no objects), holding

- ``meta``: one JSON text: ``format`` ("slidesim-checkpoint"), ``schema`` (:data:`SCHEMA`),
  the slidesim version, the ``identity`` of what wrote it (``rebuild_id``: the prepared scene
  and the case; ``case_identity``: :func:`slidesim.run.case_identity`) and ``tree``, the
  checkpointed state as JSON in which every array is a reference to a member (below);
- ``a0``, ``a1``, …: the arrays;
- ``sha256``: the digest of ``meta`` and of every array (name, dtype, shape, bytes), so that a
  truncated or altered file is refused rather than resumed from.

:func:`encode` turns a state made of dicts (string keys), lists, tuples, None, bools, ints,
floats, strings, NumPy arrays and scalars and ``numpy.random.Generator`` (its bit generator's
state) into that JSON tree and arrays; :func:`decode` is its inverse. Lists of numbers and
lists of arrays (per-step series, frames) are stored as one array each; lists of numbers come
back as lists of Python numbers of the same values. Anything else is refused at write time.

:func:`read` refuses, with :class:`~slidesim.errors.InputError` naming the file and the fix, a
file that is empty, truncated, not an archive, pickled (``checkpoint.pkl`` of earlier versions
is never opened), of another schema, altered, or written for another case or scene.
"""

from __future__ import annotations

import hashlib
import json
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from slidesim import __version__
from slidesim.errors import InputError

NAME = "checkpoint.npz"
"""File name of the checkpoint in a run's output folder."""
OLD_NAME = "checkpoint.pkl"
"""The pickled checkpoint of earlier versions: recognised by name, never read."""
FORMAT = "slidesim-checkpoint"
SCHEMA = 2
"""Layout version (1 was the pickle); bumped when the meaning of the stored state changes."""

FRESH_START = "run without --resume to start the run again"

_ZIP_MAGIC = b"PK\x03\x04"
_RNG_NAMES = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")


# ------------------------------------------------------------------------------ encoding
class _Arrays:
    def __init__(self):
        self.arrays: dict[str, np.ndarray] = {}

    def add(self, arr: np.ndarray) -> str:
        if arr.dtype.kind in "OV":
            raise TypeError(f"cannot checkpoint an array of dtype {arr.dtype} (objects)")
        name = f"a{len(self.arrays)}"
        self.arrays[name] = arr
        return name


def _number_kind(values: list) -> str | None:
    """"b", "i" or "f" when every value is a bool, an integer or a float, else None."""
    if all(isinstance(v, (bool, np.bool_)) for v in values):
        return "b"
    if all(isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))
           for v in values):
        return "i"
    if all(isinstance(v, (float, np.floating)) for v in values):
        return "f"
    return None


def _same_arrays(values: list) -> bool:
    first = values[0]
    return all(isinstance(v, np.ndarray) and v.ndim >= 1 and v.dtype == first.dtype
               and v.shape[1:] == first.shape[1:] for v in values)


def _encode(obj: Any, store: _Arrays) -> Any:
    # NumPy first: np.float64 is also a Python float, and keeps its type this way
    if isinstance(obj, np.ndarray):
        return {"__array__": store.add(np.ascontiguousarray(obj))}
    if isinstance(obj, np.generic):
        return {"__scalar__": store.add(np.asarray(obj))}
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, int):
        return obj
    if isinstance(obj, float):
        return {"__float__": obj.hex()}  # exact, and NaN / inf stay strict JSON
    if isinstance(obj, np.random.Generator):
        return {"__rng__": _encode(obj.bit_generator.state, store)}
    if isinstance(obj, dict):
        if not all(isinstance(k, str) for k in obj):
            raise TypeError("cannot checkpoint a dict whose keys are not all strings")
        return {"__dict__": {k: _encode(v, store) for k, v in obj.items()}}
    if isinstance(obj, tuple):
        return {"__tuple__": [_encode(v, store) for v in obj]}
    if isinstance(obj, list):
        if obj:
            kind = _number_kind(obj)
            if kind is not None:
                dtype = {"b": bool, "i": np.int64, "f": np.float64}[kind]
                return {"__numbers__": store.add(np.asarray(obj, dtype))}
            if _same_arrays(obj):
                lengths = np.array([len(v) for v in obj], np.int64)
                return {"__arrays__": store.add(np.concatenate(obj)),
                        "lengths": store.add(lengths)}
        return {"__list__": [_encode(v, store) for v in obj]}
    raise TypeError(f"cannot checkpoint a {type(obj).__name__}")


def encode(state: Any) -> tuple[Any, dict[str, np.ndarray]]:
    """(JSON tree, arrays by member name) of ``state`` (see the module docstring)."""
    store = _Arrays()
    return _encode(state, store), store.arrays


def _array(name: Any, arrays: dict[str, np.ndarray]) -> np.ndarray:
    if not isinstance(name, str) or name not in arrays:
        raise ValueError(f"reference to a missing array {name!r}")
    return arrays[name]


def _rng(state: dict) -> np.random.Generator:
    name = state.get("bit_generator") if isinstance(state, dict) else None
    if name not in _RNG_NAMES:
        raise ValueError(f"unknown bit generator {name!r}")
    bit_generator = getattr(np.random, name)()
    bit_generator.state = state
    return np.random.Generator(bit_generator)


def decode(tree: Any, arrays: dict[str, np.ndarray]) -> Any:
    """The state :func:`encode` stored (raises ValueError on a malformed tree)."""
    if tree is None or isinstance(tree, (bool, int, str)):
        return tree
    if not isinstance(tree, dict) or not tree:
        raise ValueError(f"unexpected {type(tree).__name__} in the state tree")
    tag = next((key for key in tree if key.startswith("__")), None)
    value = tree.get(tag)
    if tag == "__float__":
        return float.fromhex(value)
    if tag == "__array__":
        return np.array(_array(value, arrays), copy=True)
    if tag == "__scalar__":
        return _array(value, arrays)[()]
    if tag == "__rng__":
        return _rng(decode(value, arrays))
    if tag == "__dict__":
        return {str(k): decode(v, arrays) for k, v in value.items()}
    if tag == "__tuple__":
        return tuple(decode(v, arrays) for v in value)
    if tag == "__list__":
        return [decode(v, arrays) for v in value]
    if tag == "__numbers__":
        return _array(value, arrays).tolist()
    if tag == "__arrays__":
        flat, lengths = _array(value, arrays), _array(tree.get("lengths"), arrays)
        if lengths.ndim != 1 or lengths.dtype.kind != "i" or np.any(lengths < 0) \
                or int(lengths.sum()) != len(flat):
            raise ValueError("array list lengths do not match their data")
        bounds = np.concatenate([[0], np.cumsum(lengths)])
        return [flat[bounds[k]:bounds[k + 1]].copy() for k in range(len(lengths))]
    raise ValueError(f"unknown tag {tag!r} in the state tree")


# ------------------------------------------------------------------------------ file
def _digest(meta_text: str, arrays: dict[str, np.ndarray]) -> str:
    digest = hashlib.sha256(meta_text.encode("utf-8"))
    for name in sorted(arrays):
        arr = np.ascontiguousarray(arrays[name])
        digest.update(f"\n{name}:{arr.dtype.str}:{arr.shape}\n".encode("ascii"))
        digest.update(arr.tobytes())
    return digest.hexdigest()


def write(path: str | Path, state: Any, identity: dict[str, str]) -> Path:
    """Write ``state`` with ``identity`` (str → str) to ``path`` atomically."""
    from slidesim.io.atomic import atomic_path

    tree, arrays = encode(state)
    meta = {"format": FORMAT, "schema": SCHEMA, "slidesim_version": __version__,
            "identity": dict(identity), "tree": tree}
    meta_text = json.dumps(meta, sort_keys=True, ensure_ascii=True, allow_nan=False)
    members = {"meta": np.array(meta_text), "sha256": np.array(_digest(meta_text, arrays)),
               **arrays}
    path = Path(path)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **members)
    return path


def _refuse(path: Path, problem: str, fix: str = FRESH_START) -> InputError:
    return InputError(f"checkpoint {path} {problem}; {fix}")


def _load(path: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """(meta, arrays) of an archive whose checksum holds."""
    with open(path, "rb") as fh:
        head = fh.read(4)
    if not head:
        raise _refuse(path, "is empty (a run killed while it was first written?)")
    if head[:1] == b"\x80":
        raise _refuse(path, "is a pickle, which slidesim does not open (it could run code)")
    if head != _ZIP_MAGIC:
        raise _refuse(path, "is not a slidesim checkpoint (not an .npz archive)")
    try:
        with np.load(path, allow_pickle=False) as data:
            members = {name: data[name] for name in data.files}
        meta_text = str(members.pop("meta")[()])
        stored = str(members.pop("sha256")[()])
    # a damaged archive fails in zipfile, zlib or numpy's parser, each with its own error
    except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
        raise _refuse(path, f"is damaged or truncated ({type(exc).__name__}: {exc})") from None
    if _digest(meta_text, members) != stored:
        raise _refuse(path, "is damaged: its sha256 does not match its content")
    try:
        meta = json.loads(meta_text)
    except ValueError as exc:
        raise _refuse(path, f"has unreadable metadata ({exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise _refuse(path, "is not a slidesim checkpoint")
    return meta, members


def read(path: str | Path, identity: dict[str, str],
         mismatch_fix: str = "resume with the case and the --cache-dir that wrote it, or "
         + FRESH_START) -> Any:
    """The state stored in the checkpoint at ``path``, if its ``identity`` equals ``identity``.

    Raises :class:`InputError` (naming the file and the fix) for a missing, empty, damaged,
    pickled, foreign or other-schema file, or one written for another case or scene.
    """
    path = Path(path)
    if not path.is_file():
        old = path.with_name(OLD_NAME)
        if old.is_file():
            raise _refuse(old, "is in the pickled format of earlier slidesim versions, which is "
                          "not read (a pickle can run code)")
        raise InputError(f"--resume: no checkpoint {path}; run without --resume to start")
    meta, arrays = _load(path)
    if meta.get("schema") != SCHEMA:
        raise _refuse(path, f"has schema {meta.get('schema')!r}, this slidesim "
                      f"({__version__}) reads schema {SCHEMA}")
    theirs = meta.get("identity") if isinstance(meta.get("identity"), dict) else {}
    differ = [key for key in identity if theirs.get(key) != identity[key]]
    if differ:
        raise _refuse(path, "belongs to another case or scene (its "
                      + " and ".join(differ) + " differ from this run's)", mismatch_fix)
    try:
        return decode(meta.get("tree"), arrays)
    except (ValueError, TypeError, KeyError, AttributeError) as exc:
        raise _refuse(path, f"holds a malformed state ({exc})") from None
