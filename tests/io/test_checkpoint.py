"""slidesim.io.checkpoint: data only, exact round trip, and every bad file refused with the fix
(issue 18, defect 1)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from slidesim.errors import InputError
from slidesim.io import checkpoint

IDENTITY = {"scene": "key:case", "case": "case"}


def _state():
    rng = np.random.default_rng(7)
    rng.random(3)  # not at its seed's start
    return {"sim": {"disks.x": np.arange(6.0).reshape(3, 2), "clock": np.array([0.1, 3.0])},
            "series": [0.1, 0.2, float("nan"), float("inf")],
            "counts": [1, 2, 3], "flags": [True, False],
            "frames": [np.zeros((2, 2)), np.ones((0, 2)), np.full((3, 2), 2.5)],
            "ids": [np.arange(3, dtype=np.int32), np.arange(1, dtype=np.int32)],
            "mixed": [1, 2.5, None, "a"], "empty": [], "pair": (1, 2.0),
            "scalar": np.float64(0.30000000000000004), "count": np.int64(5),
            "t0": 0.1 + 0.2, "none": None, "rng": rng}


def test_round_trip_is_exact(tmp_path):
    state = _state()
    path = checkpoint.write(tmp_path / checkpoint.NAME, state, IDENTITY)
    back = checkpoint.read(path, IDENTITY)
    np.testing.assert_array_equal(back["sim"]["disks.x"], state["sim"]["disks.x"])
    assert back["sim"]["clock"].dtype == np.float64
    assert back["series"][:2] == [0.1, 0.2] and np.isnan(back["series"][2])
    assert back["series"][3] == float("inf")
    assert back["counts"] == [1, 2, 3] and back["flags"] == [True, False]
    assert [f.shape for f in back["frames"]] == [(2, 2), (0, 2), (3, 2)]
    assert back["frames"][2][0, 0] == 2.5
    assert [a.dtype for a in back["ids"]] == [np.int32, np.int32]
    assert back["mixed"] == [1, 2.5, None, "a"] and back["empty"] == []
    assert back["pair"] == (1, 2.0)
    assert back["scalar"] == state["scalar"] and isinstance(back["scalar"], np.float64)
    assert isinstance(back["count"], np.int64) and back["count"] == 5
    assert back["t0"] == 0.1 + 0.2 and back["none"] is None
    # the generator continues where it was, not from its seed
    np.testing.assert_array_equal(back["rng"].random(4), state["rng"].random(4))


def test_objects_are_refused_at_write_time(tmp_path):
    with pytest.raises(TypeError, match="cannot checkpoint"):
        checkpoint.write(tmp_path / "c.npz", {"f": open}, IDENTITY)
    with pytest.raises(TypeError, match="objects"):
        checkpoint.write(tmp_path / "c.npz", {"a": np.array([open], dtype=object)}, IDENTITY)
    assert not list(tmp_path.iterdir())  # nothing half written


class _Exploit:
    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


@pytest.mark.parametrize("name", [checkpoint.NAME, checkpoint.OLD_NAME])
def test_a_crafted_pickle_never_runs(tmp_path, name):
    marker = tmp_path / "pwned"
    (tmp_path / name).write_bytes(pickle.dumps({"format": 1, "x": _Exploit(marker)}))
    with pytest.raises(InputError, match="pickle") as info:
        checkpoint.read(tmp_path / checkpoint.NAME, IDENTITY)
    assert not marker.exists()
    assert name in str(info.value) and "without --resume" in str(info.value)


def _damage(path, how):
    data = path.read_bytes()
    if how == "empty":
        path.write_bytes(b"")
    elif how == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif how == "garbage":
        path.write_bytes(b"\x00garbage" * 50)
    elif how == "flipped":  # one byte inside the first array's data
        at = data.index(np.arange(6.0).tobytes()) + 3
        path.write_bytes(data[:at] + bytes([data[at] ^ 0xFF]) + data[at + 1:])
    elif how == "other_npz":
        np.savez(path, x=np.zeros(3))


@pytest.mark.parametrize("how", ["empty", "truncated", "garbage", "flipped", "other_npz"])
def test_a_damaged_or_foreign_file_is_refused_with_the_fix(tmp_path, how):
    path = checkpoint.write(tmp_path / checkpoint.NAME, _state(), IDENTITY)
    _damage(path, how)
    with pytest.raises(InputError) as info:
        checkpoint.read(path, IDENTITY)
    message = str(info.value)
    assert str(path) in message and "without --resume" in message


def test_another_case_or_schema_is_refused(tmp_path):
    path = checkpoint.write(tmp_path / checkpoint.NAME, _state(), IDENTITY)
    with pytest.raises(InputError, match="another case or scene .*case differ"):
        checkpoint.read(path, {**IDENTITY, "case": "edited"})
    old_schema = checkpoint.SCHEMA
    try:
        checkpoint.SCHEMA = old_schema + 1
        with pytest.raises(InputError, match="schema"):
            checkpoint.read(path, IDENTITY)
    finally:
        checkpoint.SCHEMA = old_schema


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="no checkpoint"):
        checkpoint.read(tmp_path / checkpoint.NAME, IDENTITY)
