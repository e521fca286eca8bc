"""A run's health as it goes (issue 46, item 4): at each checkpoint run.log and status.json
carry the resident memory (now and peak), the bytes written against the dry run's estimate,
steps per second, neighbour-list rebuilds per period and their share of the wall time, and
the expected end; ``taichi-dem status`` prints them for a run, and a table for a sweep."""

import json
import re
import shutil

import pytest

from taichi_dem.apps import health, status
from taichi_dem.apps.main import main as dispatch
from taichi_dem.recording.lock import DirLock

HEALTH_KEYS = {"at", "sample", "samples", "period", "periods", "rss_bytes", "peak_rss_bytes", "estimated_peak_bytes",
               "rss_first_bytes", "rss_first_period", "written_bytes", "compressed_bytes", "estimated_bytes_now",
               "estimated_bytes_end", "interval_periods",
               "steps_per_s", "rebuilds", "rebuilds_per_period", "rebuild_share", "remaining_s", "expected_end"}


def test_each_checkpoint_writes_a_health_line_and_status_json_keeps_the_last(tiny_run):
    log = (tiny_run / "run.log").read_text()
    checkpoints = re.findall(r"checkpoint at sample (\d+)", log)
    lines = re.findall(r"health at sample (\d+) \(period [\d.]+ of 0.4\): RSS [\d.]+ MB"
                       r"( \([+-][\d.]+ [kM]?B since period [\d.]+\))?, peak [\d.]+ MB; disk .* "
                       r"written of .* estimated by now .*; \d+ steps/s; [\d.]+ rebuilds per period \([\d.]+ % of the "
                       r"wall time\); end (expected \S+ \(in .*\)|reached)", log)
    assert checkpoints and [m[0] for m in lines] == checkpoints, log
    h = json.loads((tiny_run / "status.json").read_text())["health"]
    assert set(h) == HEALTH_KEYS
    assert h["sample"] == h["samples"] == 20 and h["remaining_s"] == 0
    assert 50e6 < h["rss_bytes"] <= h["peak_rss_bytes"] < 4e9 and h["rss_first_period"] == 0.06
    assert h["steps_per_s"] > 0 and h["rebuilds"] > 0 and h["rebuilds_per_period"] > 0 and 0 < h["rebuild_share"] < 1
    covered = h["written_bytes"] - h["compressed_bytes"]
    assert h["estimated_bytes_now"] == h["estimated_bytes_end"]  # at the end the two agree
    assert abs(covered / h["estimated_bytes_now"] - 1) < 0.2  # the estimate, held to what was written
    assert h["compressed_bytes"] > 0  # the tiny spec writes fields, frames and contacts


def test_status_prints_a_runs_health(tiny_run, capsys):
    assert dispatch(["status", str(tiny_run)]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{tiny_run}: complete")
    for measure in ("memory    RSS", "disk      ", "rate      ", "rebuilds  ", "end       reached"):
        assert measure in out, out
    assert status.main([str(tiny_run), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["health"]["sample"] == 20


def test_status_prints_a_table_of_a_sweeps_runs(tiny_run, tmp_path, capsys):
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    shutil.copytree(tiny_run, sweep / "r_done")
    shutil.copytree(tiny_run, sweep / "r_running")
    st = json.loads((tiny_run / "status.json").read_text())
    h = {**st["health"], "sample": 9, "period": 0.18, "remaining_s": 30.0, "expected_end": "2030-01-01T00:00:00+0000"}
    (sweep / "r_running" / "status.json").write_text(json.dumps({"state": "running", "progress": 0.45, "health": h}))
    (sweep / "sweep.json").write_text(json.dumps({"name": "s", "axes": ["tube.inner_diameter"], "runs": [
        {"run_id": "r_done", "point": {"tube.inner_diameter": 0.006}, "state": "complete"},
        {"run_id": "r_running", "point": {"tube.inner_diameter": 0.008}, "state": "pending"},
        {"run_id": "r_queued", "point": {"tube.inner_diameter": 0.010}, "state": "pending"}]}))
    lock = DirLock(sweep / "r_running")  # a live process holds it, as a running run does
    lock.acquire()
    try:
        assert dispatch(["status", str(sweep)]) == 0
    finally:
        lock.release()
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"{sweep}: 3 runs (1 complete, 1 running, 1 queued)"
    assert out[1].split()[:4] == ["run", "point", "state", "period"]
    done, running, queued = out[2:5]
    assert done.split()[:4] == ["r_done", "tube.inner_diameter=0.006", "complete", "0.4/0.4"] and done.endswith("done")
    assert running.split()[:4] == ["r_running", "tube.inner_diameter=0.008", "running", "0.18/0.4"]
    assert running.endswith("2030-01-01T00:00:00+0000")
    assert queued.split()[:3] == ["r_queued", "tube.inner_diameter=0.01", "queued"]
    # the lock released with status.json saying running: its process is gone, a reader sees it stopped
    assert dispatch(["status", str(sweep)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "1 stopped" in out[0] and out[3].split()[2] == "stopped" and out[3].endswith("-")


def test_a_sweeps_table_says_which_run_fills_and_which_waits_for_a_pour():
    waiting = {"seen": "running", "phase": "filling",
               "waiting_for": "PID 4242 on host h, pouring the same bed into the filling cache"}
    rows = status.table([("r_pours", "", {"seen": "running", "phase": "filling"}), ("r_waits", "", waiting),
                         ("r_vibrates", "", {"seen": "running", "phase": "vibrating"})])
    pours, waits, vibrates = rows[1:]
    assert "running: filling" in pours
    assert "running: waiting for PID 4242's pour" in waits
    assert vibrates.split()[2] == "running" and "filling" not in vibrates and "waiting" not in vibrates


def test_status_of_a_directory_without_runs_exits_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as stop:
        dispatch(["status", str(tmp_path)])
    assert stop.value.code == 2 and "holds no run" in capsys.readouterr().err


def test_the_health_lines_name_every_measure():
    h = {"at": "2026-12-25T11:00:00+0000", "sample": 50, "samples": 500, "period": 1.0, "periods": 10.0,
         "rss_bytes": 300_000_000, "rss_first_bytes": 298_800_000, "rss_first_period": 0.1,
         "peak_rss_bytes": 310_000_000, "estimated_peak_bytes": 320_000_000,
         "written_bytes": 5_000_000, "compressed_bytes": 1_000_000, "estimated_bytes_now": 4_100_000,
         "estimated_bytes_end": 30_000_000, "interval_periods": 1.0, "steps_per_s": 2000.0, "rebuilds": 400,
         "rebuilds_per_period": 400.0, "rebuild_share": 0.05, "remaining_s": 3600.0,
         "expected_end": "2026-12-25T12:00:00+0000"}
    text = "\n".join(health.lines(h))
    for part in ("RSS 300 MB now (+1.2 MB since period 0.1), 310 MB at its peak (the dry run's estimated peak: 320 MB)",
                 "4 MB in the files the estimate covers, against 4.1 MB estimated by now and 30 MB at the end",
                 "1 MB in compressed files", "2000 steps/s over the last 1 periods",
                 "400.0 neighbour-list rebuilds per period, 5.0 % of the wall time",
                 "expected 2026-12-25T12:00:00+0000 (in 60 min, at this rate)"):
        assert part in text, text
    assert "end expected 2026-12-25T12:00:00+0000 (in 60 min)" in health.line(h)
    assert health.rss_peak(health.rss_now()) >= (health.rss_now() or 0) > 0
