"""The variable table (taichi_dem/variables.py) is what the run writes and what the README says."""

import re

import xarray as xr

from taichi_dem.observables import SUMS
from taichi_dem.variables import FILES, VARIABLES, markdown, of_file

from conftest import ROOT


def test_readme_table_is_the_generated_one():
    text = (ROOT / "README.md").read_text()
    block = re.search(r"<!-- variables:[^\n]*-->\n(.*?)<!-- /variables -->", text, re.S)
    assert block, "README.md: the variables block is missing"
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
