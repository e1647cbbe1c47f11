"""VTK export: a .pvd collection and readable .vtu frames with the documented fields."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from slidesim.io.hdf5 import read_result


def _read(path):
    from slidesim.io.vtu import read_vtu

    return read_vtu(path)


def test_vtk_series(tiny_result, tmp_path):
    """Issue 17 (4): disks alone in their own files (no contact end points among them), with
    radius, rotation, velocity, displacement vector, layer id and names, flags."""
    from slidesim.io.vtk import SERIES, export_vtk_series

    written = export_vtk_series(tiny_result.result_path, tmp_path)
    res = read_result(tiny_result.result_path)
    f = len(res["frames/time"])
    assert written.frames == f
    for prefix, pvd in SERIES.items():
        assert (tmp_path / pvd).read_text().count("<DataSet") == f, pvd
        assert len(list(tmp_path.glob(f"{prefix}_*.vtu"))) == f, prefix
    last = _read(tmp_path / f"frame_{f - 1:05d}.vtu")
    n = len(res["disks/radius"])
    assert len(last["points"]) == n  # the disks only (none removed in the tiny run)
    pd = last["point_data"]
    for name in ("radius", "rotation", "velocity", "speed", "spin", "displacement",
                 "displacement_distance", "layer", "submerged", "weakened", "disk_id"):
        assert name in pd, name
    np.testing.assert_allclose(pd["radius"], res["disks/radius"])
    np.testing.assert_allclose(pd["rotation"], res["frames/rotation"][-1])
    vector = res["frames/position"][-1] - res["disks/reference_position"]
    np.testing.assert_allclose(pd["displacement"][:, :2], vector)
    np.testing.assert_allclose(np.linalg.norm(pd["displacement"], axis=1),
                               res["frames/displacement"][-1], rtol=1e-9, atol=1e-12)
    assert set(pd["layer"]) == {0, 1}
    assert last["field_data"]["layer_names"] == ["L1", "L2"]
    assert last["field_data"]["TimeValue"][0] == res["frames/time"][-1]
    assert set(last["types"]) == {1}  # vertex cells only


def test_contacts_are_a_separate_series_of_lines(tiny_result, tmp_path):
    from slidesim.io.vtk import export_vtk_series

    export_vtk_series(tiny_result.result_path, tmp_path)
    res = read_result(tiny_result.result_path)
    k = len(res["frames/time"]) - 1
    off = res["frames/contact_offset"]
    c = _read(tmp_path / f"contacts_{k:05d}.vtu")
    m = int(off[k + 1] - off[k])
    assert set(c["types"]) == {3} and len(c["types"]) == m  # one line cell per contact
    cd = c["cell_data"]
    np.testing.assert_allclose(cd["normal_force"], res["frames/contact_normal_force"][off[k]:])
    np.testing.assert_allclose(cd["tangential_force"],
                               res["frames/contact_tangential_force"][off[k]:])
    np.testing.assert_allclose(cd["force"], np.hypot(cd["normal_force"], cd["tangential_force"]))
    assert {"bonded", "on_line", "disk_id", "other_id"} <= set(cd)
    # each line starts at the centre of its disk i
    pos = res["frames/position"][k]
    np.testing.assert_allclose(c["points"][0::2, :2], pos[cd["disk_id"]])


def test_section_names_its_lines(tiny_result, tmp_path):
    from slidesim.io.vtk import export_vtk_series

    export_vtk_series(tiny_result.result_path, tmp_path)
    res = read_result(tiny_result.result_path)
    section = _read(tmp_path / "section.vtu")
    assert section["field_data"]["line_names"] == ["SR", "BF", "SS", "HS"]
    assert list(section["cell_data"]["line_id"]) == [0, 1, 2, 3]
    assert len(section["points"]) == sum(len(res[f"section/lines/{k}"]) for k in res.line_names)
    roles = section["field_data"]["line_roles"]
    assert roles[section["cell_data"]["role_id"][0]] == "rupture_surface"
    water = _read(tmp_path / "water_table_00003.vtu")
    np.testing.assert_allclose(water["points"][:, :2], res["frames/water_table"][3])
    assert water["field_data"]["water_level"][0] == res["frames/water_level"][3]


def test_files_open_in_vtk(tiny_result, tmp_path):
    """What ParaView reads: VTK's own XML reader gets the arrays and the string field data."""
    vtk = pytest.importorskip("vtk")
    from slidesim.io.vtk import export_vtk_series

    export_vtk_series(tiny_result.result_path, tmp_path)
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(tmp_path / "frame_00003.vtu"))
    reader.Update()
    grid = reader.GetOutput()
    assert grid.GetNumberOfPoints() == len(read_result(tiny_result.result_path)["disks/radius"])
    assert grid.GetPointData().GetArray("velocity").GetNumberOfComponents() == 3
    names = grid.GetFieldData().GetAbstractArray("layer_names")
    assert [names.GetValue(i) for i in range(names.GetNumberOfValues())] == ["L1", "L2"]


def test_paraview_script_runs_against_the_export(tiny_result, tmp_path, monkeypatch):
    """open_in_paraview.py, executed with a stand-in for paraview.simple that records each
    reader's file and each array asked for: every file exists and every array is in it."""
    import sys
    import types

    from slidesim.io.vtk import export_vtk_series

    export_vtk_series(tiny_result.result_path, tmp_path)
    opened, arrays = [], []

    class Proxy:
        def __init__(self, *args, **kwargs):
            self.__dict__["kwargs"] = kwargs
            for value in kwargs.values():
                for name in (value if isinstance(value, list) else [value]):
                    if isinstance(name, str) and name.endswith((".pvd", ".vtu")):
                        opened.append(name)

        def __getattr__(self, name):
            return Proxy()

        def __setattr__(self, name, value):
            if name in ("Scalars", "ScaleArray"):
                arrays.append(value[1])
            self.__dict__[name] = value

        def __call__(self, *args, **kwargs):
            return Proxy()

    simple = types.ModuleType("paraview.simple")
    for name in ("ColorBy", "Glyph", "GetActiveViewOrCreate", "GetAnimationScene",
                 "GetColorTransferFunction", "Hide", "PVDReader", "Render", "Show",
                 "Threshold", "XMLUnstructuredGridReader"):
        setattr(simple, name, Proxy)

    def color_by(rep, value):
        if value is not None:
            arrays.append(value[1])

    simple.ColorBy = color_by
    monkeypatch.setitem(sys.modules, "paraview", types.ModuleType("paraview"))
    monkeypatch.setitem(sys.modules, "paraview.simple", simple)
    script = tmp_path / "open_in_paraview.py"
    exec(compile(script.read_text(), str(script), "exec"), {"__file__": str(script)})
    assert {Path(p).name for p in opened} == {"result.pvd", "contacts.pvd", "bond_breaks.pvd",
                                               "water_table.pvd", "section.vtu"}
    assert all(Path(p).is_file() for p in opened)
    frame = _read(tmp_path / "frame_00000.vtu")
    contacts = _read(tmp_path / "contacts_00000.vtu")
    have = set(frame["point_data"]) | set(contacts["cell_data"])
    assert arrays and set(arrays) <= have, set(arrays) - have


def test_export_vtk_command(tiny_result, tmp_path):
    from slidesim.cli_run import export_vtk_command

    result = CliRunner().invoke(export_vtk_command, [str(tiny_result.result_path),
                                                     str(tmp_path / "v"), "--json"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "v" / "result.pvd").is_file()
    # it reports the frames it wrote, as the .pvd lists them, even over a longer earlier export
    for every in (1, 2):
        out = CliRunner().invoke(export_vtk_command, [str(tiny_result.result_path),
                                                      str(tmp_path / "v"), "--every", str(every),
                                                      "--json"])
        frames = json.loads(out.stdout)["frames"]
        listed = (tmp_path / "v" / "result.pvd").read_text().count("<DataSet")
        assert frames == listed == (4 if every == 1 else 3)  # 0, 2 and the last, 3
    bad = CliRunner().invoke(export_vtk_command, [str(tmp_path / "missing.h5"), str(tmp_path)])
    assert bad.exit_code == 2


def _flip_data_byte(path, dataset: str) -> None:
    """Flip one byte inside ``dataset``'s stored data (contiguous or the first chunk)."""
    import h5py

    with h5py.File(path, "r") as f:
        ds = f[dataset]
        offset = ds.id.get_offset()
        if offset is None:  # chunked (compressed)
            offset = ds.id.get_chunk_info(0).byte_offset
    data = bytearray(path.read_bytes())
    data[offset + 5] ^= 0xFF
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("dataset", ["series/time", "frames/position"])
def test_export_vtk_refuses_a_corrupted_result(tiny_result, tmp_path, dataset):
    """Defect 16 (checksums): corrupted data inside result.h5 were exported without complaint;
    now a changed value is caught by the dataset's sha256: exit 2 naming it."""
    import shutil

    from slidesim.cli_run import export_vtk_command

    broken = tmp_path / "result.h5"
    shutil.copyfile(tiny_result.result_path, broken)
    _flip_data_byte(broken, dataset)
    result = CliRunner().invoke(export_vtk_command, [str(broken), str(tmp_path / "v"),
                                                     "--json"])
    assert result.exit_code == 2, result.output
    error = json.loads(result.stdout)["error"]
    assert dataset in error and ("corrupted" in error or "damaged" in error)
    assert not (tmp_path / "v" / "result.pvd").exists()


def test_a_second_export_leaves_no_stale_frames(tiny_result, tmp_path):
    """Defect 8: frames of an earlier, longer series stayed beside the new one."""
    from slidesim.io.vtk import export_vtk

    export_vtk(tiny_result.result_path, tmp_path)
    n = len(list(tmp_path.glob("frame_*.vtu")))
    export_vtk(tiny_result.result_path, tmp_path, every=2)
    for prefix in ("frame", "contacts", "bond_breaks", "water_table"):
        kept = sorted(p.name for p in tmp_path.glob(f"{prefix}_*.vtu"))
        assert kept == [f"{prefix}_{k:05d}.vtu" for k in sorted({*range(0, n, 2), n - 1})]
