"""A run's digest (analysis/digest.py): what it holds, that the tables and the report's stages
read it as they read the run, that it names no machine path (and ``--clean`` rewrites an older
one), and the faults it refuses."""

import json
import shutil

import pandas as pd
import pytest
from test_no_machine_paths import found_in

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
    full = load_run(analysis_run).series
    assert run.series.equals(full) and {**run.series.attrs, "history": ""} == {**full.attrs, "history": ""}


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
    assert (digested / "run.log").read_text() == digest.PathRewrite([analysis_run]).text(
        (analysis_run / "run.log").read_text())


def test_a_digest_names_no_machine_path(digested, analysis_run):
    """The run directory, the checkout and the packing cache (in /tmp here) of the run's log,
    history and NetCDF history become <run>, <repo> and <tmp>; every other byte as it was."""
    assert not [hit for p in sorted(digested.iterdir()) for hit in found_in(p, f"results/{p.name}")]
    log, raw = (digested / "run.log").read_text(), (analysis_run / "run.log").read_text()
    assert str(analysis_run) in raw and "into <run>\n" in log and "<tmp>/" in log
    assert [x for x in log.splitlines() if " checkpoint at sample " in x] == \
        [x for x in raw.splitlines() if " checkpoint at sample " in x]
    command = json.loads((digested / "history.jsonl").read_text().splitlines()[0])["command"]
    assert command[0] == "<repo>/taichi_dem/run.py"
    history = load_run(digested).series.attrs["history"]
    assert "--out <run>" in history and "<repo>/taichi_dem/run.py" in history


def test_clean_rewrites_an_older_digest_in_place(digested, analysis_run, tmp_path, capsys):
    old = tmp_path / "old" / analysis_run.name  # a digest made before the rewrite: the run's files as they are
    old.mkdir(parents=True)
    for p in digest.digest_files(analysis_run):
        shutil.copy2(p, old / p.name)
    assert found_in(old / "run.log", "results/run.log")
    assert digest.main(["--clean", str(old)]) == 0
    assert "cleaned history.jsonl, profiles.nc, run.log, timeseries.nc" in capsys.readouterr().out
    assert digest.same_digest(old, digested)  # as a new digest of the run comes out
    assert digest.main(["--clean", str(old)]) == 0 and "already clean" in capsys.readouterr().out
    assert digest.main([str(analysis_run), "--out", str(old.parent)]) == 0
    assert "already there" in capsys.readouterr().out
    assert ensemble.per_period(load_run(old)).equals(ensemble.per_period(load_run(analysis_run)))
    assert digest.main(["--clean", str(analysis_run)]) == 2  # a run directory is no digest
    assert "not a digest" in capsys.readouterr().err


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
