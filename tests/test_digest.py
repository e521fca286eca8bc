"""A run's digest (analysis/digest.py): what it holds, that the tables and the report's stages
read it as they read the run, and the faults it refuses."""

import json
import shutil

import pandas as pd
import pytest

from analysis import digest, ensemble, ladder
from analysis.load import load_run
from analysis.report import report_run, summarize


@pytest.fixture
def digested(analysis_run, tmp_path):
    assert digest.main([str(analysis_run), "--out", str(tmp_path / "digests")]) == 0
    return tmp_path / "digests" / analysis_run.name


def test_a_digest_holds_the_small_files_only(digested, analysis_run):
    names = {p.name for p in digested.iterdir()}
    assert set(digest.REQUIRED) <= names and not names & {"snapshots.nc", "tracers.nc", "fields.nc", "checkpoint.npz"}
    run = load_run(digested)
    assert run.tracers is None and run.snapshots is None
    assert run.series.identical(load_run(analysis_run).series)


def test_tables_and_stages_from_a_digest_are_those_of_its_run(digested, analysis_run):
    full, small = load_run(analysis_run), load_run(digested)
    assert ensemble.per_period(small).equals(ensemble.per_period(full))
    assert pd.Series(ladder.run_row(small, 1, 1)).equals(pd.Series(ladder.run_row(full, 1, 1)))
    a, b = summarize(small)[0], summarize(full)[0]
    assert a["stages"] == b["stages"] and a["steady_state"] == b["steady_state"]
    assert a["rise_measures"] == b["rise_measures"] and a["tracers"] == [] and b["tracers"]


def test_the_report_of_a_digest_names_the_figures_it_leaves_out(digested, tmp_path):
    summary = report_run(digested, tmp_path / "report")
    assert "fig2_column_height.png" in summary["figures"]
    assert [f.split()[0] for f in summary["figures_left_out"]] == ["fig1_snapshot", "fig3_tracers"]
    assert json.loads((tmp_path / "report" / "summary.json").read_text())["figures_left_out"]


def test_an_existing_digest_is_kept_unless_replaced(digested, analysis_run, capsys):
    out = str(digested.parent)
    assert digest.main([str(analysis_run), "--out", out]) == 0
    assert "already there" in capsys.readouterr().out
    (digested / "run.log").write_text("another run's log\n")
    assert digest.main([str(analysis_run), "--out", out]) == 2
    assert "a different digest is already there" in capsys.readouterr().err
    assert (digested / "run.log").read_text() == "another run's log\n"  # nothing overwritten
    assert digest.main([str(analysis_run), "--out", out, "--replace"]) == 0
    assert (digested / "run.log").read_bytes() == (analysis_run / "run.log").read_bytes()


def test_not_a_run_and_a_running_run_are_refused(analysis_run, tmp_path, capsys):
    assert digest.main([str(tmp_path), "--out", str(tmp_path / "d")]) == 2
    assert "missing timeseries.nc" in capsys.readouterr().err
    running = tmp_path / "running"
    shutil.copytree(analysis_run, running, ignore=shutil.ignore_patterns("snapshots.nc", "fields.nc", "*.npz"))
    status = json.loads((running / "status.json").read_text())
    (running / "status.json").write_text(json.dumps({**status, "state": "running"}))
    (running / "run.lock").unlink(missing_ok=True)  # no lock record: the reader cannot tell it is gone
    assert digest.main([str(running), "--out", str(tmp_path / "d")]) == 2
    assert "still running" in capsys.readouterr().err and not (tmp_path / "d" / "running").exists()
    (running / "status.json").write_text('{"state": "compl')  # truncated
    assert digest.main([str(running), "--out", str(tmp_path / "d")]) == 2
    assert "status.json cannot be read" in capsys.readouterr().err and not (tmp_path / "d" / "running").exists()
