"""VTK export: a .pvd collection and readable .vtu frames with the documented fields."""

from __future__ import annotations

import json
from pathlib import Path

import meshio
import numpy as np
import pytest
from click.testing import CliRunner

from slidesim.io.hdf5 import read_result


def test_vtk_series(tiny_result, tmp_path):
    from slidesim.io.vtk import export_vtk

    pvd = export_vtk(tiny_result.result_path, tmp_path)
    text = pvd.read_text()
    res = read_result(tiny_result.result_path)
    frames = sorted(tmp_path.glob("frame_*.vtu"))
    assert len(frames) == len(res["frames/time"]) == text.count("<DataSet")
    mesh = meshio.read(frames[-1])
    n = len(res["disks/radius"])
    for name in ("radius", "velocity", "layer", "displacement", "submerged", "weakened"):
        assert name in mesh.point_data, name
    np.testing.assert_allclose(mesh.point_data["radius"][:n], res["disks/radius"])
    assert "normal_force" in mesh.cell_data
    kinds = [c.type for c in mesh.cells]
    assert "vertex" in kinds and "line" in kinds
    forces = mesh.cell_data["normal_force"][kinds.index("line")]
    assert np.all(forces > 0)
    section = meshio.read(tmp_path / "section.vtu")
    assert len(section.cells[0].data) == sum(len(res[f"section/lines/{k}"]) - 1
                                             for k in res.line_names)


def test_export_vtk_command(tiny_result, tmp_path):
    from slidesim.cli_run import export_vtk_command

    result = CliRunner().invoke(export_vtk_command, [str(tiny_result.result_path),
                                                     str(tmp_path / "v"), "--json"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "v" / "result.pvd").is_file()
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
    error = json.loads(result.output)["error"]
    assert dataset in error and ("corrupted" in error or "damaged" in error)
    assert not (tmp_path / "v" / "result.pvd").exists()


def test_a_second_export_leaves_no_stale_frames(tiny_result, tmp_path):
    """Defect 8: frames of an earlier, longer series stayed beside the new one."""
    from slidesim.io.vtk import export_vtk

    export_vtk(tiny_result.result_path, tmp_path)
    n = len(list(tmp_path.glob("frame_*.vtu")))
    export_vtk(tiny_result.result_path, tmp_path, every=2)
    kept = sorted(p.name for p in tmp_path.glob("frame_*.vtu"))
    assert kept == [f"frame_{k:05d}.vtu" for k in range(0, n, 2)]
