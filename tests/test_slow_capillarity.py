"""The phenomenon itself (docs/RESULTS.md), at the reduced scale: slow, run with -m slow.

The baseline's column must climb at least 5 diameters above the outside bed within 6
periods; with frictionless silo walls it must not rise (period mean at most 1 d over the
last three periods). About 8 minutes on 2 cores.
"""

import pytest

import analysis as an

from conftest import REGISTRY, run_cli

pytestmark = pytest.mark.slow


def rise_in_diameters(run_dir):
    run = an.load_run(run_dir)
    return (an.period_average(run.series.capillary_rise, run.period) / run.diameter).values


def test_capillary_rise_in_baseline_and_none_without_wall_friction(tmp_path, cache_dir):
    periods = "vibration.periods=6"
    for name in ("baseline", "frictionless_silo"):
        res = run_cli("--out", str(tmp_path / name), "--set", periods, spec=REGISTRY / "reduced" / f"{name}.json")
        assert res.returncode == 0, res.stderr
    base = rise_in_diameters(tmp_path / "baseline")
    control = rise_in_diameters(tmp_path / "frictionless_silo")
    assert base[-1] >= 5.0 and base[-1] > base[1]
    assert control[-3:].max() <= 1.0
