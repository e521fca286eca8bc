"""A run continued by a later version (docs/reference/reliability.md): a spec field added since the run
began takes its default, recorded in history.jsonl; a checkpoint whose layout
(recording/layout.py) this code cannot continue is refused naming what changed, with
nothing in the run directory touched; one it can continue across resumes as before."""

import json
import shutil

import pytest
from test_faults import assert_equal_outputs, killed_after_last_checkpoint

from taichi_dem.recording.atomic import read_arrays, save_arrays
from taichi_dem.recording.layout import fingerprint
from taichi_dem.recording.rundir import read_history

from conftest import PERIODS, run_cli

FIELD = ("filling", "extra_fraction")  # a field with a default that tests/data/tiny.json does not set


def without_field(out):
    """The run's spec.json as a version before FIELD existed wrote it."""
    path = out / "spec.json"
    spec = json.loads(path.read_text())
    default = spec[FIELD[0]].pop(FIELD[1])
    path.write_text(json.dumps(spec, indent=2))
    return default


def edit_checkpoint(path, edit):
    """The checkpoint's arrays changed by ``edit(arrays)``, saved by the project's own writer:
    its checksum is valid."""
    arrays, _ = read_arrays(path)
    edit(arrays)
    save_arrays(path, arrays)


def edit_layout(change, refingerprint=True):
    """An edit of a checkpoint's recorded layout by ``change(layout)``, its fingerprint made
    to match unless ``refingerprint`` is False."""
    def edit(arrays):
        layout = json.loads(str(arrays["layout"]))
        change(layout)
        arrays["layout"] = json.dumps(layout, indent=1)
        if refingerprint:
            arrays["layout_fingerprint"] = fingerprint(layout)
    return edit


def files(out):
    return {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in sorted(out.iterdir())}


def test_a_run_made_before_a_spec_field_resumes_and_extends_with_its_default(tiny_run, tmp_path):
    out = tmp_path / "older"
    killed_after_last_checkpoint(tiny_run, out)
    default = without_field(out)
    name = ".".join(FIELD)
    res = run_cli("--out", str(out), "--set", PERIODS, "--resume")
    assert res.returncode == 0, res.stderr
    entry = read_history(out)[-1]
    assert entry["event"] == "resume" and entry["spec_defaults"] == {name: default}
    assert json.loads((out / "spec.json").read_text())[FIELD[0]][FIELD[1]] == default  # now recorded
    assert f"take their defaults: {name} = {default}" in (out / "run.log").read_text()
    assert_equal_outputs(tiny_run, out)
    without_field(out)
    res = run_cli("--out", str(out), "--set", PERIODS, "--extend", "0.44")
    assert res.returncode == 0, res.stderr
    entry = read_history(out)[-1]
    assert entry["event"] == "extend" and entry["spec_defaults"] == {name: default}


def test_a_field_the_stored_spec_lacks_must_be_at_its_default(tiny_run, tmp_path):
    out = tmp_path / "older"
    killed_after_last_checkpoint(tiny_run, out)
    without_field(out)
    before = files(out)
    res = run_cli("--out", str(out), "--set", PERIODS, "--set", f"{'.'.join(FIELD)}=0.2", "--resume")
    assert res.returncode == 2 and "spec differs" in res.stderr and "(sections: filling)" in res.stderr, res.stderr
    assert files(out) == before


def _rename_w(layout):
    layout["particles"] = {("spin" if k == "w" else k): v for k, v in layout["particles"].items()}


def _wider_history(layout):
    layout["contacts"]["width"] = 6


def _slab_x_dims(layout):
    layout["outputs"]["variables"]["frames/slab_x"][0] = ["frame", "slab"]


def _height_as_integer(layout):
    layout["outputs"]["variables"]["timeseries/column_height"][1] = "i8"


@pytest.mark.parametrize("change, named", [
    (_rename_w, ["per-particle record: 'w' added", "per-particle record: 'spin' removed"]),
    (_wider_history, ["contact history: history components per contact 6 -> 3"]),
    (_slab_x_dims, ["variable frames/slab_x: dims (frame, slab) -> (slab,)"]),
    (_height_as_integer, ["variable timeseries/column_height: dtype i8 -> f8 (the file's i8 cannot hold"]),
])
def test_a_checkpoint_of_another_layout_is_refused_naming_the_change(tiny_run, tmp_path, change, named):
    out = tmp_path / "changed"
    killed_after_last_checkpoint(tiny_run, out)
    edit_checkpoint(out / "checkpoint.npz", edit_layout(change))
    before = files(out)
    res = run_cli("--out", str(out), "--set", PERIODS, "--resume")
    errors = [line for line in res.stderr.splitlines() if line.startswith("error:")]
    assert res.returncode == 2 and len(errors) == 1 and "Traceback" not in res.stderr, res.stderr
    assert all(text in errors[0] for text in named) and "checkpoint.npz" in errors[0], errors[0]
    assert "--force" in errors[0]
    assert files(out) == before  # nothing written, nothing moved


def test_a_layout_not_matching_its_fingerprint_is_refused(tiny_run, tmp_path):
    out = tmp_path / "forged"
    killed_after_last_checkpoint(tiny_run, out)
    edit_checkpoint(out / "checkpoint.npz", edit_layout(_rename_w, refingerprint=False))
    before = files(out)
    res = run_cli("--out", str(out), "--set", PERIODS, "--resume")
    assert res.returncode == 2 and "does not match its fingerprint" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr and files(out) == before


def test_a_layout_change_the_files_hold_is_continued_and_recorded(tiny_run, tmp_path):
    """frames' slab_x float32 in the checkpoint's table (a run begun before it was CF-packed):
    the file keeps its type, the run goes on, the history names the change."""
    out = tmp_path / "packed_later"
    killed_after_last_checkpoint(tiny_run, out)

    def as_float(layout):
        layout["outputs"]["variables"]["frames/slab_x"][1:] = ["f4", False]
    edit_checkpoint(out / "checkpoint.npz", edit_layout(as_float))
    res = run_cli("--out", str(out), "--set", PERIODS, "--resume")
    assert res.returncode == 0, res.stderr
    entry = read_history(out)[-1]
    assert entry["layout_changes"] == ["variable frames/slab_x: dtype f4 -> i2 (CF-packed) (the file keeps f4)"]
    assert_equal_outputs(tiny_run, out)


def _format_3(arrays):
    """The checkpoint as taichi_dem wrote it before layouts were recorded."""
    del arrays["layout"], arrays["layout_fingerprint"]
    arrays["checkpoint_format"] = 3


def test_a_checkpoint_without_a_layout_has_it_reconstructed(tiny_run, tmp_path):
    out = tmp_path / "format3"
    killed_after_last_checkpoint(tiny_run, out)
    shutil.copy(out / "checkpoint.npz", tmp_path / "kept.npz")
    edit_checkpoint(out / "checkpoint.npz", _format_3)
    res = run_cli("--out", str(out), "--set", PERIODS, "--resume")
    assert res.returncode == 0, res.stderr
    assert "layout_changes" not in read_history(out)[-1]
    assert_equal_outputs(tiny_run, out)
    shutil.copy(tmp_path / "kept.npz", out / "checkpoint.npz")  # and one lacking a quantity of the record
    (out / "status.json").write_text(json.dumps({"state": "running"}))

    def lacking_w(arrays):
        _format_3(arrays)
        del arrays["w"]
    edit_checkpoint(out / "checkpoint.npz", lacking_w)
    before = files(out)
    res = run_cli("--out", str(out), "--set", PERIODS, "--resume")
    assert res.returncode == 2 and "per-particle record: 'w' added" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr and files(out) == before
