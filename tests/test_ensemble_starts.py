"""validation/ensemble_starts.py and validation/ensemble_compare.py: the two-code ensembles of
docs/CROSSCHECK.md. The starts perturb only the velocities, seeded; the comparison's mean,
spread and separation are the textbook ones."""

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def module(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "validation" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_starts_perturb_only_the_velocities_seeded(tmp_path):
    starts = module("ensemble_starts")
    rng = np.random.default_rng(7)
    bed = {"x": rng.random((4000, 3)), "v": rng.normal(0, 1e-3, (4000, 3)), "w": rng.random((4000, 3)),
           "radius": np.full(4000, 5e-4)}
    np.savez(tmp_path / "bed.npz", **bed)
    assert starts.main([str(tmp_path / "bed.npz"), "--out", str(tmp_path / "s"), "--starts", "2",
                        "--speed", "5e-6"]) == 0
    a, b = (np.load(tmp_path / "s" / f"start_{k}.npz") for k in (0, 1))
    for k in ("x", "w", "radius"):
        assert np.array_equal(a[k], bed[k]) and np.array_equal(b[k], bed[k])
    dv = a["v"] - bed["v"]
    assert abs(dv.std() / 5e-6 - 1) < 0.05 and abs(dv.mean()) < 5e-7
    assert not np.array_equal(a["v"], b["v"])
    again = starts.perturbed(bed, 5e-6, 0)["v"]
    assert np.array_equal(again, a["v"])  # the start's number is its seed
    assert json.loads((tmp_path / "s" / "starts.json").read_text())["seeds"] == [0, 1]


def test_a_file_without_velocities_is_refused(tmp_path, capsys):
    starts = module("ensemble_starts")
    np.savez(tmp_path / "bad.npz", x=np.zeros((3, 3)))
    assert starts.main([str(tmp_path / "bad.npz"), "--out", str(tmp_path / "s")]) == 2
    assert "not a taichi_dem state" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


def test_ensemble_spread_and_separation():
    pytest.importorskip("xarray")
    cmp = module("ensemble_compare")
    a = [[100, 110, 120], [100, 112, 126], [100, 108, 123]]
    b = [[100, 100, 101], [100, 102, 99], [100, 101, 100]]
    mean, sd = cmp.ensemble(a)
    assert np.allclose(mean, [100, 110, 123]) and np.allclose(sd, [0, 2, 3])
    z = cmp.separation(a, b)
    assert z[0] == 0  # t = 0: the same bed, no spread
    assert np.isclose(z[1], (110 - 101) / np.sqrt(4 / 3 + 1 / 3))
    assert np.isclose(z[2], (123 - 100) / np.sqrt(9 / 3 + 1 / 3))


def test_inventory_rise_in_diameters_is_eq_29():
    cmp = module("ensemble_compare")
    s = {"column_height": np.array([0.026, 0.03]), "tube_bottom": 0.0, "d": 0.001}
    # 1,000 grains in 26 mm at t = 0: 10 grains more are 0.26 mm, 0.26 d
    assert np.allclose(cmp.inventory_rise_d(s, [1000, 1010, 990]), [0.26, -0.26])


def test_the_two_code_verdicts_read_our_digest_as_analysis_verdict_does():
    """The per-start verdict of docs/CROSSCHECK.md's two-code table (from the grain counts any
    code writes) is the one docs/RESULTS.md's table gives for the same digest."""
    pytest.importorskip("xarray")
    from analysis.verdict import control_row

    cmp = module("ensemble_compare")
    digest = ROOT / "results" / "X1_ours_k0"
    row = control_row(digest)
    line = cmp.verdicts({"ours": [str(digest)]}, periods=7).splitlines()[-1]
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[2] == f"{row['first']}–{row['last']}"
    assert cells[3] == f"{row['R']:.1f} ± {row['SE']:.1f}" and cells[4] == f"{row['s']:+.2f} ± {row['SE_s']:.2f}"
    assert cells[5].startswith(row["verdict"])


def test_the_cross_check_page_quotes_the_1mm_ensembles_as_their_digests_give():
    """docs/CROSSCHECK.md's two-code tables at 1 mm are what ensemble_compare prints from the
    six digests in results/."""
    pytest.importorskip("xarray")
    cmp = module("ensemble_compare")
    groups = {label: [str(ROOT / "results" / f"X1_{code}_k{k}") for k in range(3)]
              for label, code in (("ours", "ours"), ("LIGGGHTS", "lig"))}
    page = (ROOT / "docs" / "CROSSCHECK.md").read_text()
    for table in (cmp.markdown(groups, 7), cmp.verdicts(groups, 7)):
        assert table.count("\n") >= 4 and table in page
