"""The device reductions against numpy: the cell list's prefix sum and the observables of a
sample (counts exactly, floating-point sums to round-off)."""

import math

import numpy as np
import pytest

from taichi_dem.experiment.packing import fcc_block
from taichi_dem.experiment.system import Geometry, build_engine
from taichi_dem.model.constants import derive
from taichi_dem.model.spec import load_spec
from taichi_dem.recording.observables import Observer

from conftest import REGISTRY

N = 900  # several blocks of the observables' reduction (Observer.BLOCK = 256)


@pytest.fixture(scope="module")
def system():
    spec = load_spec(REGISTRY / "quick" / "quick_baseline.json")
    c = derive(spec)
    geo = Geometry.of(spec)
    d = spec.particles.diameter
    half = geo.lateral_reach
    # a block from below the tube's lower end: particles inside the tube and around it
    x = fcc_block(4 * N, d, (-half, -half), (half, half), geo.tube_z_lo - 2 * d, jitter=0.05, seed=5)
    r = np.hypot(x[:, 0], x[:, 1])
    free = (r < geo.tube_r_in - d / 2) | (r > geo.tube_r_out + d / 2) | (x[:, 2] < geo.tube_z_lo - d / 2)
    x = x[free & (r < geo.silo_radius - d / 2)][:N]
    assert len(x) == N
    rng = np.random.default_rng(1)
    eng = build_engine(spec, n=N, consts=c)
    eng.set_state(x, v=rng.normal(0, 0.05, (N, 3)), w=rng.normal(0, 50.0, (N, 3)), consts=c)
    return spec, c, geo, eng


def test_cell_starts_are_the_prefix_sum_of_the_counts(system):
    *_, eng = system
    nl = eng.nlist
    ncell = nl.cell_count.shape[0]
    assert ncell > nl.scan_block  # several blocks of the scan
    counts = np.bincount(nl.cell_of.to_numpy(), minlength=ncell)
    start = nl.cell_start.to_numpy()
    np.testing.assert_array_equal(start, np.concatenate([[0], np.cumsum(counts)]))


def test_sample_matches_numpy(system):
    spec, c, geo, eng = system
    obs = Observer(eng, geo, c.radius, spec.profile_bin_count())
    tube_lo = geo.tube_z_lo
    got = obs.sample(tube_lo)
    st = eng.get_state()
    x, v, w = st["x"], st["v"], st["w"]
    ke = 0.5 * (st["mass"] * (v**2).sum(1)).sum() + 0.5 * (st["inertia"] * (w**2).sum(1)).sum()
    i = np.repeat(np.arange(N), st["contact_count"])
    j = np.concatenate([st["contact_partner"][k, :m] for k, m in enumerate(st["contact_count"])])
    touching = np.linalg.norm(x[j] - x[i], axis=1) < st["radius"][i] + st["radius"][j]
    contacts = int(touching.sum()) // (1 if eng.nlist.half else 2)
    r = np.hypot(x[:, 0], x[:, 1])
    inside = (r < geo.tube_r_in) & (x[:, 2] >= tube_lo)
    assert got["contacts"] == contacts > 0
    assert got["tube_particles"] == int(inside.sum()) > 0
    assert got["kinetic_energy"] == pytest.approx(ke, rel=1e-12)
    assert got["tube_mean_vz"] == pytest.approx(v[inside, 2].mean(), rel=1e-9)
    kz = np.clip(np.floor((x[:, 2] - obs.z0) / obs.dz).astype(int), 0, obs.nz - 1)
    core = r < geo.tube_r_in  # the column's histogram: the core cylinder at any height
    np.testing.assert_array_equal(obs.hist_in.to_numpy(), np.bincount(kz[core], minlength=obs.nz))
    outside = r > geo.tube_r_out
    np.testing.assert_array_equal(obs.hist_out.to_numpy(), np.bincount(kz[outside], minlength=obs.nz))
    assert got["bed_particles"] == int(outside.sum()) > 0
    nb = spec.profile_bin_count()
    assert (geo.tube_r_in - c.radius) / nb >= 2 * c.radius  # bins at least one diameter wide
    b = np.minimum(np.floor(r[inside] / (geo.tube_r_in - c.radius) * nb).astype(int), nb - 1)
    mean, count = obs.take_profile()
    np.testing.assert_array_equal(count, np.bincount(b, minlength=nb))
    sums = np.bincount(b, weights=v[inside, 2], minlength=nb)
    filled = count > 0
    np.testing.assert_allclose(mean[filled], sums[filled] / count[filled], rtol=1e-9)
    assert np.isnan(mean[~filled]).all()


def test_sample_is_reproducible(system):
    spec, c, geo, eng = system
    a = Observer(eng, geo, c.radius, spec.profile_bin_count()).sample(geo.tube_z_lo)
    b = Observer(eng, geo, c.radius, spec.profile_bin_count()).sample(geo.tube_z_lo)
    assert a.keys() == b.keys()
    for k in a:
        assert a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])), k


def test_column_height_is_finite_when_the_column_sinks_below_the_tube(system):
    """With the tube raised above every particle (the column below its end), H_c is the
    surface of the bed under the tube, never NaN; the tube's own counts are then zero."""
    spec, c, geo, eng = system
    x = eng.get_state()["x"]
    obs = Observer(eng, geo, c.radius, spec.profile_bin_count())
    got = obs.sample(x[:, 2].max() + 1e-3)  # tube end above the whole block
    assert got["tube_particles"] == 0 and math.isnan(got["tube_mean_vz"])
    core = np.sort(x[np.hypot(x[:, 0], x[:, 1]) < geo.tube_r_in, 2])
    assert math.isfinite(got["column_height"])
    # the z below which all but half a monolayer of the core's particles lie, plus a radius
    keep = int(np.floor(0.5 * obs.layer_in))
    assert abs(got["column_height"] - (core[-keep - 1] + c.radius)) <= obs.dz
    obs.take_profile()


def test_tracer_set_chosen_later_spans_the_column_at_that_time(system):
    from taichi_dem.apps.run import Schedule
    from taichi_dem.recording.observables import TracerSets

    spec, c, geo, eng = system
    output = spec.output.model_copy(update={"tracer_periods": [0.0, 2.0], "tracers": 4})
    spec = spec.model_copy(update={"output": output})
    sched = Schedule(spec, c.dt)
    sets = TracerSets(spec, sched, geo, 2 * c.radius)
    x = eng.get_state()["x"]
    top = float(x[np.hypot(x[:, 0], x[:, 1]) < 0.5 * geo.tube_r_in, 2].max())
    assert sets.choose_due(0, x, geo.tube_z_lo, top)
    assert not sets.choose_due(1, x, geo.tube_z_lo, top)
    later = x + np.array([0.0, 0.0, 0.004])  # the column moved up by 4 mm since
    z_lo = geo.tube_z_lo + 0.003  # and the tube's end is elsewhere
    assert sets.choose_due(2 * sched.samples_per_period, lambda: later, z_lo, top + 0.004)
    second = sets.ids[4:]
    assert len(set(second)) == 4 and not set(second) & set(sets.ids[:4])  # new particles
    z = later[second, 2]
    assert np.all(np.diff(z) > 0)  # bottom to top
    d = 2 * c.radius
    assert z[0] < z_lo + 2 * d and z[-1] > top + 0.004 - 2 * d  # bottom and top of the column then
    np.testing.assert_array_equal(sets.static()["tracer_period"], [0.0] * 4 + [2.0] * 4)
    np.testing.assert_array_equal(sets.z0[4:], z)


def column_and_bed(geo, d, n):
    """``n`` centres: an FCC column in the tube's core, from 2 d below its lower end to 10 d
    above it, and the rest as a bed outside the tube, layer by layer from below."""
    half = geo.lateral_reach
    x = fcc_block(40 * n, d, (-half, -half), (half, half), geo.tube_z_lo - 2 * d, jitter=0.05, seed=5)
    r = np.hypot(x[:, 0], x[:, 1])
    core = x[(r < geo.tube_r_in - d / 2) & (x[:, 2] < geo.tube_z_lo + 10 * d)]
    bed = x[(r > geo.tube_r_out + d / 2) & (r < geo.silo_radius - d / 2)][: n - len(core)]
    return np.concatenate([core, bed])


def rise_of(samples, tube_z, geo, spec):
    """analysis.rise_measures of the samples as a run's time series."""
    import xarray as xr

    from analysis import rise_measures

    keys = ("column_height", "bed_height", "tube_particles", "bed_particles")
    ds = xr.Dataset({k: ("time", [s[k] for s in samples]) for k in keys},
                    coords={"time": np.arange(len(samples), dtype=float)}, attrs={"tube_inner_radius_m": geo.tube_r_in})
    ds["tube_z"] = ("time", tube_z)
    return rise_measures(ds, spec.particles.diameter, geo.tube_z_lo, spec.silo.bottom)


def test_rigid_lift_and_grains_added_at_the_tube_end_on_device_counts(system):
    """Eqs. 29-30 on states counted by the device: lifting the column with the tube by 3 mm
    moves H_c by 3 mm and the inventory rise not at all; shifting the column up by one FCC
    cell (sqrt 2 d, two layers) and filling the gap at the tube's end with grains taken from
    the bed raises the inventory by the grains' count times the column's height per grain,
    which is that cell to a few per cent, and the bed's loss by its own."""
    spec, c, geo, eng = system
    saved = eng.get_state()
    d, lo = spec.particles.diameter, geo.tube_z_lo
    obs = Observer(eng, geo, c.radius, spec.profile_bin_count())
    x = column_and_bed(geo, d, N)
    r = np.hypot(x[:, 0], x[:, 1])
    column = (r < geo.tube_r_in) & (x[:, 2] >= lo)
    try:
        eng.set_state(x, consts=c)
        first = obs.sample(lo)
        lift = 0.003
        eng.set_state(x + np.where(column[:, None], [0.0, 0.0, lift], 0.0), consts=c)
        lifted = obs.sample(lo + lift)
        m = rise_of([first, lifted], [lo, lo + lift], geo, spec)
        assert lifted["capillary_rise"] - first["capillary_rise"] == pytest.approx(lift, abs=obs.dz)
        assert m.inventory_rise.values.tolist() == [0.0, 0.0] and m.bed_loss.values.tolist() == [0.0, 0.0]

        cell = math.sqrt(2.0) * d
        gap = column & (x[:, 2] < lo + cell)
        outside = np.nonzero(r > geo.tube_r_out)[0]
        taken = outside[np.argsort(x[outside, 2])[-gap.sum():]]  # the bed's highest grains
        y = x + np.where(column[:, None], [0.0, 0.0, cell], 0.0)
        y[taken] = x[gap]
        eng.set_state(y, consts=c)
        added = obs.sample(lo)
        m = rise_of([first, added], [lo, lo], geo, spec)
        n = int(gap.sum())
        assert added["tube_particles"] - first["tube_particles"] == n > 0
        assert first["bed_particles"] - added["bed_particles"] == n
        assert float(m.inventory_rise[1]) == pytest.approx(n * m.attrs["height_per_grain_column_m"], rel=1e-12)
        assert float(m.inventory_rise[1]) == pytest.approx(cell, rel=0.05)
        assert added["column_height"] - first["column_height"] == pytest.approx(cell, abs=obs.dz)
        assert float(m.bed_loss[1]) == pytest.approx(n * m.attrs["height_per_grain_bed_m"], rel=1e-12)
        assert m.attrs["height_per_grain_bed_m"] > 0
    finally:
        eng.restore(saved)
