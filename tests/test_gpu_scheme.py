"""The GPU scheme (full list, gathered forces) on a GPU backend against the CPU: a short
vibrated run from the same packing. In the CPU session it has nothing to compare and skips;
tests/test_vulkan.py runs it on Vulkan."""

import numpy as np
import pytest
import xarray as xr

from conftest import PERIODS, TEST_ARCH, run_cli


@pytest.mark.gpu_scheme
@pytest.mark.skipif(TEST_ARCH == "cpu", reason="compares a GPU backend with the CPU: run with TAICHI_DEM_TEST_ARCH")
def test_vibrated_run_on_the_gpu_scheme_agrees_with_the_cpu(tmp_path, cache_dir):
    runs = {}
    for arch in ("cpu", TEST_ARCH):  # the CPU first: it pours the packing both start from
        out = tmp_path / arch
        res = run_cli("--out", str(out), "--set", PERIODS, "--arch", arch)
        assert res.returncode == 0, res.stderr
        runs[arch] = xr.load_dataset(out / "timeseries.nc")
    cpu, gpu = runs["cpu"], runs[TEST_ARCH]
    np.testing.assert_array_equal(cpu.time, gpu.time)
    # the first impacts: the same state to round-off, so the same observables
    assert float(gpu.kinetic_energy[0]) == pytest.approx(float(cpu.kinetic_energy[0]), rel=1e-9)
    np.testing.assert_allclose(gpu.kinetic_energy[:3], cpu.kinetic_energy[:3], rtol=1e-3)
    np.testing.assert_allclose(gpu.contacts[:3], cpu.contacts[:3], rtol=0.02)
    # then round-off grows (chaos): statistically alike over the window
    for var, tol in (("kinetic_energy", 0.2), ("contacts", 0.05)):
        a, b = float(cpu[var].mean()), float(gpu[var].mean())
        assert b == pytest.approx(a, rel=tol), var
    assert float(np.abs(gpu.capillary_rise - cpu.capillary_rise).mean()) < 1.5e-3  # within 1.25 d on average
