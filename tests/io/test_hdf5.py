"""result.h5: every dataset is in the output registry with units and a description (STYLE 8),
the root is self-describing, and docs/outputs.md is the registry's rendering."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from slidesim.io.hdf5 import FIELDS, ROOT_ATTRS, field_for, read_result, registry_markdown

ROOT = Path(__file__).resolve().parents[2]


def _datasets(path):
    found = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: found.__setitem__(name, dict(obj.attrs))
                     if isinstance(obj, h5py.Dataset) else None)
        root = dict(f.attrs)
    return found, root


def test_every_dataset_is_registered_and_described(tiny_result):
    found, _ = _datasets(tiny_result.result_path)
    for name, attrs in found.items():
        spec = field_for(name)
        assert attrs["units"] == spec.units, name
        assert attrs["description"] == spec.description and spec.description, name


@pytest.mark.parametrize("spec", FIELDS, ids=[f.path for f in FIELDS])
def test_every_registered_field_is_written(tiny_result, spec):
    found, _ = _datasets(tiny_result.result_path)
    names = [spec.path.replace("{line}", line) for line in ("SR", "BF", "SS", "HS")]
    assert all(n in found for n in names), f"{spec.path} missing from result.h5"
    assert spec.units and spec.description.endswith(".")


def test_root_attributes(tiny_result):
    _, root = _datasets(tiny_result.result_path)
    for key in ROOT_ATTRS:
        assert key in root, key
    assert root["format"] == "slidesim-result"
    assert "tiny test scene" in root["case_text"]


def test_shapes_and_reader(tiny_result):
    res = read_result(tiny_result.result_path)
    n = len(res["disks/radius"])
    f = len(res["frames/time"])
    s = len(res["series/time"])
    assert res["frames/position"].shape == (f, n, 2)
    assert res["frames/submerged"].shape == (f, n)
    assert res["series/lines/SR/force"].shape == (s, 2)
    assert res["frames/contact_offset"][-1] == len(res["frames/contact_disk"])
    assert res.summary["n_steps"] == s
    assert res.line_names == ["SR", "BF", "SS", "HS"]
    # frames every output interval (0.1 s) from 0, and the last at the end
    np.testing.assert_allclose(res["frames/time"], [0.0, 0.1, 0.2, 0.3], atol=1e-9)
    # the water rises, so the pore pressure on SR grows
    u = res["series/lines/SR/pore_pressure"]
    assert u[-1] > u[0] >= 0


def test_atomic_write_leaves_no_temporary(tiny_result):
    assert not list(Path(tiny_result.out_dir).glob("*.tmp"))


def test_unknown_dataset_is_refused(tmp_path):
    from slidesim.io.hdf5 import write_result

    with pytest.raises(KeyError, match="registry"):
        write_result(tmp_path / "x.h5", {"frames/nonsense": np.zeros(3)}, {})


def test_not_a_result_file(tmp_path):
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["a"] = 1
    with pytest.raises(ValueError, match="not a slidesim result"):
        read_result(tmp_path / "other.h5")


def test_docs_outputs_is_generated_from_the_registry():
    doc = (ROOT / "docs" / "outputs.md").read_text(encoding="utf-8")
    assert doc == registry_markdown(), (
        "docs/outputs.md is out of date: regenerate with "
        "`python -m slidesim.io.hdf5 > docs/outputs.md`")


@pytest.mark.parametrize("n", [10, 5000], ids=["contiguous", "compressed"])
def test_a_changed_byte_is_refused_naming_the_dataset(tmp_path, n):
    """Checksums: a small dataset is stored as it is (a flipped byte changes a value: its
    sha256 no longer matches), a large one gzip-compressed (a flipped byte breaks the chunk:
    HDF5's filter refuses it); both raise CorruptResultError, an InputError (exit 2)."""
    from slidesim.errors import InputError
    from slidesim.io.hdf5 import CorruptResultError, write_result

    path = write_result(tmp_path / "r.h5", {"series/time": np.linspace(0.0, 1.0, n),
                                            "series/sweeps": np.arange(n, dtype=np.int32)}, {})
    assert read_result(path)["series/time"][-1] == 1.0
    with h5py.File(path, "r") as f:
        ds = f["series/time"]
        offset = ds.id.get_offset()
        if offset is None:
            offset = ds.id.get_chunk_info(0).byte_offset
    data = bytearray(path.read_bytes())
    data[offset + 20] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(CorruptResultError, match="dataset series/time (is corrupted|cannot be "
                       "read)") as info:
        read_result(path)
    assert isinstance(info.value, InputError)
