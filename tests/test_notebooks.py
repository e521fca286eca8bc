"""The analysis CLI and every notebook, executed against a small run made once per session."""

import json

import nbformat
import pytest
from nbclient import NotebookClient

from analysis.report import main as report_main

from conftest import ROOT

NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


def test_report_writes_every_figure_and_a_summary(analysis_run, tmp_path):
    out = tmp_path / "report"
    assert report_main([str(analysis_run), "--out", str(out)]) == 0
    for name in ("fig1_snapshot", "fig2_column_height", "fig3_tracers", "fig4_profiles", "fig5_convection_tube",
                 "fig5_convection_lab", "fig6_rise_measures"):
        png = out / f"{name}.png"
        assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "complete" and summary["periods"] == pytest.approx(1.2)
    assert summary["stages"][0]["name"] == "inertial"
    assert len(summary["tracers"]) == 3
    for tr in summary["tracers"]:
        assert tr["mean_down_acceleration_g"] > 0 and tr["mean_up_acceleration_g"] > 0
        assert 0 <= tr["phase_lag_periods"] < 1
    assert summary["profiles"]
    rise = summary["rise_measures"]
    assert rise["phases"] == {"lowest": 0.75, "mid_rising": 0.0, "top": 0.25} and len(rise["per_period"]) == 1
    assert set(rise["per_period"][0]["capillary_rise_phase_m"]) == {"lowest", "mid_rising", "top"}
    assert rise["tube_particles_t0"] > 0 and rise["bed_particles_t0"] > 0
    assert summary["stage_rule"]["doubling_tolerance_m"] == summary["diameter_m"]


def test_report_compares_several_runs(analysis_run, tiny_run, tmp_path):
    out = tmp_path / "cmp"
    assert report_main([str(analysis_run), str(tiny_run), "--out", str(out)]) == 0
    assert (out / "comparison_rise.png").exists()
    assert len(json.loads((out / "summary.json").read_text())["runs"]) == 2


def test_report_rejects_a_non_run(tmp_path):
    assert report_main([str(tmp_path)]) == 2


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path, analysis_run, monkeypatch):
    assert len(NOTEBOOKS) == 3
    monkeypatch.setenv("TAICHI_DEM_RUN", str(analysis_run))
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    # the figures show inline (analysis.figures selects Agg on import; the notebooks switch back)
    assert any("image/png" in o.get("data", {}) for o in outputs), "no inline figure"
