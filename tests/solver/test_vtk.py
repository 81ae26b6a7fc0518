"""VTK XML output read back by independent readers: meshio for .vtu (points, cells and every
array bit for bit), VTK's own XML readers for .vtp when the vtk package is importable, and the
.pvd collection by XML parsing."""

import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pandas as pd
import pytest

from screwdoe.solver import vtk


@pytest.fixture
def particles():
    rng = np.random.default_rng(3)
    n = 257
    return {
        "positions": rng.normal(size=(n, 3)),
        "radius": rng.uniform(1e-3, 2e-3, n),
        "velocity": rng.normal(size=(n, 3)),
        "angular_velocity": rng.normal(size=(n, 3)) * 100,
        "ids": rng.permutation(10 * n)[:n].astype(np.int64),
        "extra": {
            "material": rng.integers(0, 3, n).astype(np.int32),
            "stress": rng.normal(size=(n, 2)),
            "inserted": rng.uniform(size=n) < 0.5,
        },
    }


@pytest.fixture
def mesh():
    rng = np.random.default_rng(4)
    v = rng.normal(size=(40, 3))
    f = np.array([rng.choice(40, 3, replace=False) for _ in range(70)])
    fields = pd.DataFrame(
        {
            "area": rng.uniform(0.1, 1, 70),
            "shear_intensity": rng.exponential(size=70),
            "contacts": rng.integers(0, 9, 70),
            "mean_force_x": rng.normal(size=70),
        }
    )
    return v, f, fields


def _as_2d(a):
    a = np.asarray(a)
    return a.reshape(len(a), -1)


@pytest.mark.parametrize("binary", [True, False])
def test_particles_vtu_round_trip_through_meshio(tmp_path, particles, binary):
    p = particles
    path = vtk.write_particles(
        tmp_path / "particles.vtu", p["positions"], p["radius"], velocity=p["velocity"],
        angular_velocity=p["angular_velocity"], ids=p["ids"], point_data=p["extra"],
        binary=binary,
    )  # fmt: skip
    back = meshio.read(path)
    np.testing.assert_array_equal(back.points, p["positions"])
    assert [c.type for c in back.cells] == ["vertex"]
    np.testing.assert_array_equal(back.cells[0].data.ravel(), np.arange(len(p["radius"])))
    expected = {
        "radius": p["radius"],
        "velocity": p["velocity"],
        "angular_velocity": p["angular_velocity"],
        "id": p["ids"],
        **p["extra"],
    }
    assert set(back.point_data) == set(expected)
    for name, values in expected.items():
        got = back.point_data[name]
        np.testing.assert_array_equal(_as_2d(got), _as_2d(values).astype(got.dtype))
        if name == "inserted":
            assert got.dtype == np.uint8
        else:
            assert got.dtype == np.asarray(values).dtype


@pytest.mark.parametrize("binary", [True, False])
def test_mesh_vtu_with_wall_fields_round_trips_through_meshio(tmp_path, mesh, binary):
    v, f, fields = mesh
    nodal = np.random.default_rng(5).normal(size=(len(v), 3))
    path = vtk.write_mesh(
        tmp_path / "screw.vtu", v, f, cell_data=fields, point_data={"nodal_force": nodal},
        binary=binary,
    )  # fmt: skip
    back = meshio.read(path)
    np.testing.assert_array_equal(back.points, v)
    assert [c.type for c in back.cells] == ["triangle"]
    np.testing.assert_array_equal(back.cells[0].data, f)
    assert set(back.cell_data) == set(fields.columns)
    for name in fields.columns:
        got = back.cell_data[name][0]
        np.testing.assert_array_equal(got.ravel(), fields[name].to_numpy())
        assert got.dtype == fields[name].dtype
    np.testing.assert_array_equal(back.point_data["nodal_force"], nodal)


def test_vtp_files_read_back_with_vtk(tmp_path, particles, mesh):
    vtk_lib = pytest.importorskip("vtk")
    from vtk.util.numpy_support import vtk_to_numpy

    p = particles
    path = vtk.write_particles(
        tmp_path / "p.vtp", p["positions"], p["radius"], velocity=p["velocity"], ids=p["ids"]
    )
    reader = vtk_lib.vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    poly = reader.GetOutput()
    assert poly.GetNumberOfVerts() == len(p["radius"])
    np.testing.assert_array_equal(vtk_to_numpy(poly.GetPoints().GetData()), p["positions"])
    pd_ = poly.GetPointData()
    np.testing.assert_array_equal(vtk_to_numpy(pd_.GetArray("radius")), p["radius"])
    np.testing.assert_array_equal(vtk_to_numpy(pd_.GetArray("velocity")), p["velocity"])
    np.testing.assert_array_equal(vtk_to_numpy(pd_.GetArray("id")), p["ids"])

    v, f, fields = mesh
    path = vtk.write_mesh(tmp_path / "m.vtp", v, f, cell_data=fields, binary=False)
    reader = vtk_lib.vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    poly = reader.GetOutput()
    assert poly.GetNumberOfPolys() == len(f)
    conn = vtk_to_numpy(poly.GetPolys().GetConnectivityArray())
    np.testing.assert_array_equal(conn.reshape(-1, 3), f)
    for name in fields.columns:
        arr = vtk_to_numpy(poly.GetCellData().GetArray(name))
        np.testing.assert_array_equal(arr, fields[name].to_numpy())


def test_pvd_collection_lists_files_relative_with_times(tmp_path, mesh):
    v, f, fields = mesh
    out = tmp_path / "run"
    out.mkdir()
    files, times = [], []
    for k in range(3):
        files.append(vtk.write_mesh(out / f"screw_{k:04d}.vtu", v + k, f, cell_data=fields))
        times.append(0.05 * k)
    pvd = vtk.write_pvd(tmp_path / "screw.pvd", files, times, parts=[1, 1, 1])
    root = ET.parse(pvd).getroot()
    assert root.get("type") == "Collection"
    entries = root.find("Collection").findall("DataSet")
    assert [float(e.get("timestep")) for e in entries] == times
    assert [e.get("part") for e in entries] == ["1", "1", "1"]
    for k, e in enumerate(entries):
        assert e.get("file") == f"run/screw_{k:04d}.vtu"
        back = meshio.read(tmp_path / e.get("file"))
        np.testing.assert_array_equal(back.points, v + k)


def test_bad_input_is_rejected(tmp_path, mesh):
    v, f, _ = mesh
    with pytest.raises(ValueError, match="path must end in .vtp or .vtu"):
        vtk.write_mesh(tmp_path / "m.vtk", v, f)
    with pytest.raises(ValueError, match=r"cell_data 'a' must have shape \(70,\)"):
        vtk.write_mesh(tmp_path / "m.vtu", v, f, cell_data={"a": np.ones(3)})
    with pytest.raises(ValueError, match="faces must index vertices"):
        vtk.write_mesh(tmp_path / "m.vtu", v, f + 100)
    with pytest.raises(ValueError, match="positions must be finite"):
        vtk.write_particles(tmp_path / "p.vtp", np.full((2, 3), np.nan), np.ones(2))
    with pytest.raises(ValueError, match="must not repeat built-in arrays"):
        vtk.write_particles(tmp_path / "p.vtp", np.zeros((2, 3)), np.ones(2),
                            point_data={"radius": np.ones(2)})  # fmt: skip
    with pytest.raises(ValueError, match="files must exist"):
        vtk.write_pvd(tmp_path / "x.pvd", [tmp_path / "none.vtu"], [0.0])
    with pytest.raises(ValueError, match="equal lengths"):
        vtk.write_pvd(tmp_path / "x.pvd", [], [0.0])
