"""result.h5: every dataset is in the output registry with units and a description (STYLE 8),
the root is self-describing, and docs/outputs.md is the registry's rendering."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from slidesim.errors import InputError

from slidesim.io.hdf5 import ROOT_ATTRS, field_for, fields, read_result

ROOT = Path(__file__).resolve().parents[2]


def _datasets(path):
    """Registered datasets (name → attributes) and root attributes; the dimension scales the
    writer adds (``frames/disk``, ``frames/contact`` …) are left out (tested below)."""
    from slidesim.io.hdf5 import _is_dimension_only

    found = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: found.__setitem__(name, dict(obj.attrs))
                     if isinstance(obj, h5py.Dataset) and not _is_dimension_only(obj) else None)
        root = dict(f.attrs)
    return found, root


def test_every_dataset_is_registered_and_described(tiny_result):
    found, _ = _datasets(tiny_result.result_path)
    for name, attrs in found.items():
        spec = field_for(name)
        assert attrs["units"] == spec.units, name
        assert attrs["description"] == spec.description and spec.description, name


@pytest.mark.parametrize("spec", fields(), ids=[f.path for f in fields()])
def test_every_registered_field_is_written(tiny_result, spec):
    found, _ = _datasets(tiny_result.result_path)
    names = [spec.path.replace("{line}", line) for line in ("SR", "BF", "SS", "HS")]
    assert all(n in found for n in names), f"{spec.path} missing from result.h5"
    assert spec.units and spec.description.endswith(".")


def test_every_output_mask_has_its_frames_and_its_count():
    from slidesim.loads.triggers import output_masks

    specs = {spec.path: spec for spec in fields()}
    assert [m.name for m in output_masks()] == ["submerged", "weakened"]
    for mask in output_masks():
        assert specs[f"frames/{mask.name}"].shape == "(f, n)", mask.name
        assert specs[f"frames/{mask.name}"].description == mask.frames
        assert specs[f"series/n_{mask.name}"].shape == "(s,)", mask.name
        assert specs[f"series/n_{mask.name}"].description == mask.series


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
    from slidesim.report.summary_keys import outputs_markdown

    assert doc == outputs_markdown(), (
        "docs/outputs.md is out of date: regenerate with "
        "`python -m slidesim.report.summary_keys > docs/outputs.md`")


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


# ---------------------------------------------------------------- named dimensions, xarray, pandas
def test_every_axis_is_a_named_dimension(tiny_result):
    """Issue 17 (5): every axis of every registered dataset has a dimension scale attached whose
    name is the registry's (time, disk, xy, contact …), so netCDF readers see no phony_dim."""
    from slidesim.io.hdf5 import dimensions_of

    found, _ = _datasets(tiny_result.result_path)
    with h5py.File(tiny_result.result_path, "r") as f:
        for name in found:
            ds = f[name]
            expected = [dim for dim, _ in dimensions_of(name)]
            got = []
            for axis in range(ds.ndim):
                scales = list(ds.dims[axis].values())
                if not scales:  # a coordinate is its own scale (frames/time, series/time)
                    assert ds.attrs.get("CLASS") == b"DIMENSION_SCALE", name
                    got.append(name.split("/")[-1])
                    continue
                assert len(scales) == 1, name
                got.append(scales[0].name.split("/")[-1])
                assert scales[0].shape[0] == ds.shape[axis], name
            assert got == expected, name


def test_xarray_opens_each_group_with_named_dimensions(tiny_result):
    """`xarray.open_dataset(..., group=..., engine="h5netcdf")` gives the registry's names and
    the time coordinate equals frames/time and series/time."""
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    res = read_result(tiny_result.result_path)
    path = tiny_result.result_path
    for group in ("frames", "series", "disks", "section", "materials", "events",
                  "series/lines/SR", "section/lines"):
        with xr.open_dataset(path, group=group, engine="h5netcdf") as ds:
            assert not [d for d in ds.dims if str(d).startswith("phony_dim")], group
    with xr.open_dataset(path, group="frames", engine="h5netcdf") as ds:
        assert ds["position"].dims == ("time", "disk", "xy")
        assert ds["contact_normal_force"].dims == ("contact",)
        np.testing.assert_array_equal(ds["time"].values, res["frames/time"])
        np.testing.assert_array_equal(ds["position"].values, res["frames/position"])
        assert list(ds["xy"].values) == ["x", "y"]
        assert ds["position"].attrs["units"] == "m"
    with xr.open_dataset(path, group="series", engine="h5netcdf") as ds:
        np.testing.assert_array_equal(ds["time"].values, res["series/time"])
        assert ds["kinetic_energy"].dims == ("time",)


def test_result_to_xarray_and_to_dataframe(tiny_result):
    pytest.importorskip("xarray")
    pytest.importorskip("pandas")
    res = read_result(tiny_result.result_path)
    frames = res.to_xarray("frames")
    assert frames["position"].dims == ("time", "disk", "xy")
    np.testing.assert_array_equal(frames["time"].values, res["frames/time"])
    series = res.to_xarray("series")
    np.testing.assert_array_equal(series["tangential_SR"].values,
                                  res["series/lines/SR/tangential"])
    assert series["tangential_SR"].attrs["units"] == "N"
    df = res.to_dataframe("series")
    assert df.index.name == "time" and len(df) == len(res["series/time"])
    np.testing.assert_array_equal(df["force_y_SR"].to_numpy(), res["series/lines/SR/force"][:, 1])
    assert df.attrs["units"]["kinetic_energy"] == "J"
    table = res.to_dataframe("frames")
    alive = np.isfinite(res["frames/position"]).all(axis=2)
    assert len(table) == alive.sum()
    last = table[table["time"] == res["frames/time"][-1]]
    np.testing.assert_array_equal(last["x"].to_numpy(), res["frames/position"][-1][:, 0])
    contacts = res.to_dataframe("contacts")
    assert len(contacts) == len(res["frames/contact_disk"])
    materials = res.to_dataframe("materials")
    own = materials[(materials.group_a == "L1") & (materials.group_b == "SR")]
    assert own["mu_s"].tolist() == [0.25]  # tiny.py: set_interaction("SR", "L1", mu_s=0.25)
    lines = res.to_dataframe("lines")
    assert lines["line_names"].tolist() == ["SR", "BF", "SS", "HS"]
    np.testing.assert_allclose(lines["line_length"].iloc[0], 10.0, rtol=1e-12)  # SR: 10 m
    with pytest.raises(InputError, match="choose one of"):
        res.to_dataframe("nonsense")


def test_a_missing_extra_names_it(tiny_result, monkeypatch):
    """Without the analysis extra, the accessor says what to install (an InputError: exit 2
    from a command, not a traceback)."""
    import sys

    from slidesim.io.result_tables import MissingExtraError

    monkeypatch.setitem(sys.modules, "xarray", None)  # makes `import xarray` fail
    res = read_result(tiny_result.result_path)
    with pytest.raises(MissingExtraError, match=r"slidesim\[analysis\]"):
        res.to_xarray("frames")


def test_contact_forces_obey_coulomb(tiny_result):
    """Tangential forces are recorded and, off bonds, stay inside the Coulomb cone |T| ≤ μ N
    (the solver projects on it; the largest μ of the tiny scene is 0.5)."""
    res = read_result(tiny_result.result_path)
    fn = res["frames/contact_normal_force"]
    ft = res["frames/contact_tangential_force"]
    free = res["frames/contact_bonded"] == 0
    assert np.any(np.abs(ft[free]) > 0)
    mu_max = res["materials/mu_s"].max()
    assert mu_max == 0.5
    assert np.all(np.abs(ft[free]) <= mu_max * fn[free] * (1 + 1e-9) + 1e-9)
