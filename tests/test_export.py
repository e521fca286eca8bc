"""Exports read back by the viewers' own readers (analysis/export.py): VTK's XML reader and
meshio for the .vtu files, OVITO's import_file for the LAMMPS dump; compared with
snapshots.nc."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest
import xarray as xr

from analysis.export import main as export_main

meshio = pytest.importorskip("meshio")
vtk = pytest.importorskip("vtk")


def snapshot(run_dir, k):
    snap = xr.open_dataset(run_dir / "snapshots.nc").isel(snapshot=k)
    x = np.column_stack([snap[c].values for c in "xyz"])
    return snap, x


def test_vtu_series_read_by_vtk_and_meshio(tiny_run, tmp_path):
    out = tmp_path / "vtu"
    assert export_main([str(tiny_run), "--format", "vtu", "--out", str(out)]) == 0
    steps = ET.parse(out / "particles.pvd").getroot().findall(".//DataSet")
    snaps = xr.open_dataset(tiny_run / "snapshots.nc")
    assert len(steps) == snaps.sizes["snapshot"]
    np.testing.assert_allclose([float(s.get("timestep")) for s in steps], snaps.time.values, rtol=0, atol=0)
    k = len(steps) - 1
    snap, x = snapshot(tiny_run, k)
    from vtk.util.numpy_support import vtk_to_numpy

    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(out / steps[k].get("file")))
    reader.Update()
    grid = reader.GetOutput()
    assert grid.GetNumberOfPoints() == x.shape[0] and grid.GetNumberOfCells() == x.shape[0]
    np.testing.assert_array_equal(vtk_to_numpy(grid.GetPoints().GetData()), x)
    data = grid.GetPointData()
    np.testing.assert_array_equal(vtk_to_numpy(data.GetArray("radius")), snap.radius.values)
    np.testing.assert_array_equal(vtk_to_numpy(data.GetArray("velocity")),
                                  np.column_stack([snap[c].values for c in ("vx", "vy", "vz")]))
    np.testing.assert_array_equal(vtk_to_numpy(data.GetArray("angular_velocity")),
                                  np.column_stack([snap[c].values for c in ("wx", "wy", "wz")]))
    mesh = meshio.read(out / steps[k].get("file"))
    np.testing.assert_array_equal(mesh.points, x)
    np.testing.assert_array_equal(mesh.point_data["contacts"].ravel(), snap.contacts.values)
    np.testing.assert_array_equal(mesh.point_data["id"].ravel(), np.arange(x.shape[0]))
    assert snap.contacts.values.sum() > 0  # a settled bed touches


def test_vtu_walls_move_with_the_tube(tiny_run, tmp_path):
    out = tmp_path / "vtu"
    assert export_main([str(tiny_run), "--format", "vtu", "--out", str(out)]) == 0
    series = xr.open_dataset(tiny_run / "timeseries.nc")
    snaps = xr.open_dataset(tiny_run / "snapshots.nc")
    lows = []
    for k in range(snaps.sizes["snapshot"]):
        walls = meshio.read(out / f"walls_{k:04d}.vtu")
        r = np.hypot(walls.points[:, 0], walls.points[:, 1])
        tube = walls.points[(r > 0.0029) & (r < 0.0037)]  # the tube: radii 3.0 to 3.6 mm
        lows.append(tube[:, 2].min())
        t = float(snaps.time[k])
        assert lows[-1] == pytest.approx(float(series.tube_z.sel(time=t, method="nearest")), abs=1e-12)
        assert walls.cells[0].type == "quad" and len(walls.cells[0].data) > 0
    assert np.ptp(lows) > 1e-3  # it moved


def test_force_chains_read_by_vtk_and_meshio(tiny_run, tmp_path):
    """contacts_NNNN.vtu: a line per contact of contacts.nc, between the right points, with its forces."""
    out = tmp_path / "vtu"
    assert export_main([str(tiny_run), "--format", "vtu", "--out", str(out)]) == 0
    net = xr.open_dataset(tiny_run / "contacts.nc")
    steps = ET.parse(out / "contacts.pvd").getroot().findall(".//DataSet")
    assert len(steps) == net.sizes["snapshot"]
    k = len(steps) - 1
    _snap, x = snapshot(tiny_run, k)
    pairs, walls = int(net.pairs[k]), int(net.wall_contacts[k])
    p0, w0 = int(net.pairs[:k].sum()), int(net.wall_contacts[:k].sum())
    mesh = meshio.read(out / steps[k].get("file"))
    lines = mesh.cells_dict["line"]
    assert len(lines) == pairs + walls and pairs > 0 and walls > 0
    ends = mesh.points[lines]
    np.testing.assert_array_equal(ends[:pairs, 0], x[net.pair_i.values[p0:p0 + pairs]])
    np.testing.assert_array_equal(ends[:pairs, 1], x[net.pair_j.values[p0:p0 + pairs]])
    np.testing.assert_array_equal(ends[pairs:, 0], x[net.wall_particle.values[w0:w0 + walls]])
    np.testing.assert_array_equal(ends[pairs:, 1, 2], net.wall_point_z.values[w0:w0 + walls])
    force = np.concatenate([net.pair_normal_force.values[p0:p0 + pairs], net.wall_normal_force.values[w0:w0 + walls]])
    np.testing.assert_array_equal(mesh.cell_data["normal_force"][0].ravel(), force)
    from vtk.util.numpy_support import vtk_to_numpy

    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(out / steps[k].get("file")))
    reader.Update()
    grid = reader.GetOutput()
    assert grid.GetNumberOfCells() == pairs + walls
    np.testing.assert_array_equal(vtk_to_numpy(grid.GetCellData().GetArray("normal_force")), force)
    wall = vtk_to_numpy(grid.GetCellData().GetArray("wall"))
    assert (wall[:pairs] == -1).all() and set(wall[pairs:]) <= {0, 1, 2}


def test_exported_floor_forces_carry_a_resting_beds_weight(tmp_path, cache_dir):
    """A bed at rest (no drive, control a's frictionless silo, the session's packing): in the
    exported force chains, the lines to the floor carry the bed's weight but what the tube's
    frictional wall holds (measured: 0.98 of it), within 3 %."""
    from taichi_dem.model.spec import load_spec

    from conftest import TINY, run_cli

    run_dir, out = tmp_path / "resting", tmp_path / "vtu"
    sets = ("controls.frictionless_silo=both", "vibration.amplitude=0",
            "vibration.periods=0.3", "output.snapshot_every_periods=0.3")
    res = run_cli("--out", str(run_dir), *[a for s in sets for a in ("--set", s)])
    assert res.returncode == 0, res.stderr
    assert export_main([str(run_dir), "--format", "vtu", "--out", str(out)]) == 0
    mesh = meshio.read(out / "contacts_0001.vtu")  # t = 0.3 T
    wall = mesh.cell_data["wall"][0].ravel()
    force = mesh.cell_data["normal_force"][0].ravel()
    spec = load_spec(TINY)
    p = spec.particles
    weight = p.count * np.pi / 6 * p.diameter**3 * p.density * spec.gravity
    assert force[wall == 0].sum() == pytest.approx(weight, rel=0.03)


def test_dump_read_by_ovito(tiny_run, tmp_path):
    ovito_io = pytest.importorskip("ovito.io")
    out = tmp_path / "dump"
    assert export_main([str(tiny_run), "--format", "dump", "--out", str(out)]) == 0
    pipeline = ovito_io.import_file(str(out / "particles.dump"))
    snaps = xr.open_dataset(tiny_run / "snapshots.nc")
    assert pipeline.source.num_frames == snaps.sizes["snapshot"]
    k = snaps.sizes["snapshot"] - 1
    snap, x = snapshot(tiny_run, k)
    data = pipeline.compute(k)
    np.testing.assert_allclose(np.asarray(data.particles.positions), x, rtol=1e-15, atol=1e-18)
    np.testing.assert_allclose(np.asarray(data.particles["Radius"]), snap.radius.values, rtol=1e-6)  # OVITO: float32
    np.testing.assert_allclose(np.asarray(data.particles["Angular Velocity"]),
                               np.column_stack([snap[c].values for c in ("wx", "wy", "wz")]), rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(np.asarray(data.particles["contacts"]), snap.contacts.values)


def test_export_refuses_a_non_run(tmp_path, capsys):
    assert export_main([str(tmp_path), "--format", "vtu"]) == 2
    assert "not a run directory" in capsys.readouterr().err
