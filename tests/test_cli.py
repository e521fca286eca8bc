"""Command-line behaviour: --json output, --set overrides, bad specs (exit code 2)."""

import json
import subprocess
import sys

import pytest

from taichi_dem.model.spec import SpecError, load_spec

from conftest import PAPER, REGISTRY, ROOT, edited_spec


def run_collide(*args, spec=PAPER):
    return subprocess.run([sys.executable, "-m", "taichi_dem.collide", str(spec), *args],
                          capture_output=True, text=True, cwd=ROOT, timeout=300)


def test_collide_json_prints_one_object_only():
    out = run_collide("--partner", "particle", "--vn", "1.0", "--json")
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)  # nothing but the JSON object on stdout
    for key in ("restitution", "contact_time", "max_overlap", "vt_out", "omega_out"):
        assert isinstance(result[key], float)
    assert result["restitution"] == pytest.approx(0.5, rel=0.01)


def test_set_override_reaches_the_engine():
    out = run_collide("--partner", "wall", "--vn", "0.5", "--json", "--set", "material.restitution=0.9")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["restitution"] > 0.85


BAD = {
    "unknown key": (lambda d: d["particles"].update(colour="red"), "particles.colour", "unknown key"),
    "negative diameter": (lambda d: d["particles"].update(diameter=-0.001), "particles.diameter", "greater than 0"),
    "restitution above 1": (lambda d: d["material"].update(restitution=1.5), "material.restitution", "(0, 1]"),
    "restitution zero": (lambda d: d["material"].update(restitution=0.0), "material.restitution", "(0, 1]"),
    "missing section": (lambda d: d.pop("friction"), "friction", "missing"),
}


@pytest.mark.parametrize("case", BAD)
def test_bad_spec_one_clear_message(tmp_path, case):
    edit, field, reason = BAD[case]
    out = run_collide("--partner", "wall", "--vn", "1", spec=edited_spec(tmp_path, PAPER, edit))
    assert out.returncode == 2
    assert "Traceback" not in out.stderr
    assert out.stderr.count("\n") == 1, out.stderr
    assert field in out.stderr and reason in out.stderr
    assert out.stdout == ""


@pytest.mark.parametrize("args, needle", [
    (("--set", "material.restitution=2"), "material.restitution"),
    (("--set", "numerics.dt_fraction=5"), "numerics.dt_fraction"),
    (("--set", "nonsense"), "dotted.key=value"),
])
def test_bad_override_one_clear_message(args, needle):
    out = run_collide("--partner", "wall", "--vn", "1", *args)
    assert out.returncode == 2 and "Traceback" not in out.stderr and needle in out.stderr


def test_malformed_json_and_missing_file(tmp_path):
    bad = tmp_path / "broken.json"
    bad.write_text('{"particles": {')
    for spec, needle in ((bad, "malformed JSON"), (tmp_path / "nope.json", "no such file")):
        out = run_collide("--partner", "wall", "--vn", "1", spec=spec)
        assert out.returncode == 2 and needle in out.stderr and "Traceback" not in out.stderr


def test_immersion_check_refuses_a_shallow_bed_unless_allowed(tmp_path):
    shallow = REGISTRY / "quick" / "quick_baseline.json"
    refused = subprocess.run([sys.executable, "-m", "taichi_dem.run", str(shallow), "--out", str(tmp_path / "r"),
                              "--set", "tube.may_leave_bed=false"],
                             capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert refused.returncode == 2 and "Traceback" not in refused.stderr
    assert not (tmp_path / "r").exists()  # nothing written
    assert "field 'particles.count'" in refused.stderr and "tube.may_leave_bed" in refused.stderr
    assert load_spec(shallow).regime() == "shallow"
    assert load_spec(REGISTRY / "deep" / "baseline.json").regime() == "deep"


def test_domain_height_rule_names_the_field():
    with pytest.raises(SpecError, match=r"field 'silo.height'.*thrown up from there at 2 x the tube's peak speed"):
        load_spec(REGISTRY / "deep" / "baseline.json", ["silo.height=0.3"])
