"""The variable table (taichi_dem/recording/variables.py) is what the run writes and what the
output reference (docs/reference/outputs.md) says."""

import re

import numpy as np
import xarray as xr

from taichi_dem.recording.observables import SUMS
from taichi_dem.recording.variables import FILES, VARIABLES, markdown, of_file

from conftest import ROOT


def test_output_reference_table_is_the_generated_one():
    text = (ROOT / "docs" / "reference" / "outputs.md").read_text()
    block = re.search(r"<!-- variables:[^\n]*-->\n(.*?)<!-- /variables -->", text, re.S)
    assert block, "docs/reference/outputs.md: the variables block is missing"
    assert block.group(1) == markdown(), "regenerate it: python -m taichi_dem.variables"


def test_run_files_hold_exactly_the_tables_variables(tiny_run):
    for file, (record, fixed) in FILES.items():
        ds = xr.open_dataset(tiny_run / f"{file}.nc")
        rows = of_file(file)
        assert set(ds.variables) == {v.name for v in rows}, file
        for v in rows:
            var = ds[v.name]
            assert var.dims == v.dims, (file, v.name)
            assert (var.attrs["units"], var.attrs["long_name"]) == (v.units, v.long_name), (file, v.name)
        assert set(ds.dims) == {record, *fixed}, file


def test_device_sums_feed_table_variables():
    series = {v.name for v in VARIABLES if v.file == "timeseries"}
    assert {"kinetic_energy", "contacts", "tube_particles"} <= set(SUMS) & series
    assert "tube_vz_sum" in SUMS and "tube_mean_vz" in series  # the mean is the sum over the count


def test_a_file_written_before_a_variable_existed_gains_it_missing(tmp_path):
    """--resume or --extend of a run started before ``bed_particles`` existed: the time series
    gains the variable, its earlier records read as missing (NaN), later ones as written,
    also after the truncation to the checkpoint."""
    from taichi_dem.recording.writers import RecordFile, open_outputs

    old = [v for v in of_file("timeseries") if v.name != "bed_particles"]
    record = {v.name: 1 for v in old}
    f = RecordFile(tmp_path / "timeseries.nc", "time", {}, old, {"title": "old"})
    for k in range(3):
        f.append(**{**record, "time": float(k)})
    f = open_outputs(tmp_path, ["timeseries"], {}, {"title": "new"})["timeseries"]
    f.truncate(2)  # the checkpoint was at sample 1
    f.append(**{**record, "time": 2.0, "bed_particles": 7})
    ds = xr.load_dataset(tmp_path / "timeseries.nc")
    assert np.isnan(ds.bed_particles.values[:2]).all()
    assert float(ds.bed_particles[2]) == 7 and ds.sizes["time"] == 3
    assert ds.bed_particles.attrs["units"] == "1" and "long_name" in ds.bed_particles.attrs
    assert ds.tube_particles.dtype.kind == "i"  # variables there from the start are untouched


def test_every_output_file_has_one_recorder_and_the_run_names_none():
    """The recorder seam (taichi_dem/apps/recorders.py): each file of the table is written by
    exactly one recorder, and run.py writes no file by name (it drives the recorders)."""
    from pathlib import Path

    from taichi_dem.apps import recorders, run
    from taichi_dem.recording.variables import FILES

    assert sorted(r.file for r in recorders.RECORDERS) == sorted(FILES)
    source = Path(run.__file__).read_text()
    named = [name for name in FILES if f'"{name}"' in source or f"'{name}'" in source]
    assert not named, f"run.py writes {named} by name instead of through a recorder"
