"""The run's flow outputs: fields.nc (every particle of every sample in the grid once per
frame), frames.nc (the slab of the snapshot at the same instant) and contacts.nc (the
snapshot's contacts)."""

import math

import numpy as np
import pytest
import xarray as xr

from taichi_dem.model.spec import load_spec

from conftest import TINY, run_cli


def test_fields_hold_every_particle_of_every_sample(analysis_run):
    spec = load_spec(TINY)
    f = xr.open_dataset(analysis_run / "fields.nc")
    assert f.sizes["period"] == 1
    per_period = spec.particles.count * spec.output.samples_per_period
    for suffix in ("", "_tube_frame"):
        assert int(f["particle_samples" + suffix].sum()) == per_period
    # the packing fraction integrates to the particles' volume
    edges = np.arange(f.sizes["r"] + 1) * f.attrs["cell_width_r_m"]
    cell = math.pi * np.diff(edges**2) * f.attrs["cell_height_m"]
    volume = (f.packing_fraction.isel(period=0) * cell).sum().item()
    assert volume == pytest.approx(spec.particles.count * math.pi / 6 * spec.particles.diameter**3, rel=1e-12)
    bed = f.packing_fraction.isel(period=0).where(f.z < 0.0, drop=True)  # below the tube, inside the bed
    assert 0.45 < float(bed.isel(z=slice(1, None)).mean()) < 0.7
    for name in ("mean_vz", "granular_temperature", "mean_vz_tube_frame"):
        assert np.isfinite(f[name].isel(period=0).where(f["particle_samples"].isel(period=0) > 100)).any()


def test_frames_are_the_snapshots_slab(tiny_run):
    frames = xr.open_dataset(tiny_run / "frames.nc")
    snaps = xr.open_dataset(tiny_run / "snapshots.nc")
    half = frames.attrs["slab_half_width_m"]
    assert half == 0.5 * load_spec(TINY).output.frame_slab_diameters * load_spec(TINY).particles.diameter
    ends = np.concatenate([[0], np.cumsum(frames.slab_particles.values)])
    for k, t in enumerate(frames.time.values):
        s = snaps.sel(snapshot=int(np.argmin(np.abs(snaps.time.values - t))))
        assert float(s.time) == t
        ids = frames.slab_id.values[ends[k]:ends[k + 1]]
        inside = np.nonzero(np.abs(s.y.values) < half)[0]
        np.testing.assert_array_equal(np.sort(ids), inside)
        for name in ("x", "z", "vz"):  # CF-packed int16: within half a step (and float32 rounding)
            var = frames[f"slab_{name}"]
            assert var.encoding["dtype"] == np.int16 and var.attrs["clipped_values"] == 0
            step = float(var.encoding["scale_factor"])
            error = np.abs(var.values[ends[k]:ends[k + 1]].astype(float) - s[name].values[ids])
            assert error.max() <= 0.5 * step + 1e-6 * np.abs(s[name].values[ids]).max() + 1e-12, name


def test_contacts_are_the_snapshots(tiny_run):
    c = xr.open_dataset(tiny_run / "contacts.nc")
    snaps = xr.open_dataset(tiny_run / "snapshots.nc")
    np.testing.assert_array_equal(c.time, snaps.time)
    ends = np.concatenate([[0], np.cumsum(c.pairs.values)])
    for k in range(c.sizes["snapshot"]):
        i, j = c.pair_i.values[ends[k]:ends[k + 1]], c.pair_j.values[ends[k]:ends[k + 1]]
        per_particle = np.bincount(np.concatenate([i, j]), minlength=snaps.sizes["particle"])
        np.testing.assert_array_equal(per_particle, snaps.contacts.isel(snapshot=k))


def test_force_chain_analysis(tiny_run):
    import analysis as an
    from analysis.chains import fig_force_chains, load_contacts, network, wall_support

    run = an.load_run(tiny_run)
    contacts = load_contacts(run)
    support = wall_support(run, contacts)
    spec = load_spec(TINY)
    weight = spec.particles.count * math.pi / 6 * spec.particles.diameter**3 * spec.particles.density * spec.gravity
    np.testing.assert_allclose(support.weight, weight, rtol=1e-12)
    assert (support.column_weight > 0).all() and (support.column_weight < weight).all()
    last = network(contacts, contacts.sizes["snapshot"] - 1)
    assert last.sizes["pair"] == int(contacts.pairs[-1])
    fig = fig_force_chains(run)
    assert len(fig.axes[0].collections[0].get_segments()) > 0


def test_fields_do_not_depend_on_threads_restarts_or_the_runs_length(analysis_run, tmp_path):
    """0.6 periods on one thread (its own packing), extended to 1 period from its final
    checkpoint (the period's field sums restored mid-period), against the first period of
    the 1.2-period run on two threads: the same fields to the bit."""
    out = tmp_path / "one_period"
    common = ("--threads", "1", "--cache", str(tmp_path / "own-cache"))
    res = run_cli("--out", str(out), "--set", "vibration.periods=0.6", *common)
    assert res.returncode == 0, res.stderr
    assert xr.open_dataset(out / "fields.nc").sizes["period"] == 0
    res = run_cli("--out", str(out), "--set", "vibration.periods=0.6", "--extend", "1", *common)
    assert res.returncode == 0, res.stderr
    a, b = xr.open_dataset(analysis_run / "fields.nc"), xr.open_dataset(out / "fields.nc")
    assert b.sizes["period"] == 1
    for name in a.data_vars:
        assert np.array_equal(a[name].isel(period=0).values, b[name].isel(period=0).values, equal_nan=True), name
