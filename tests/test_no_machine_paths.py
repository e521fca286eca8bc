"""No committed file names an absolute path of the machine that made it:
home directories, checkout and run folders (the root's work, mnt, scratch, data and srv) in
every git-tracked text file, and the temporary folder as well in the digests of results/ (their
text files and the NetCDF files' string attributes) and in the notebooks' outputs. A command in
the docs may write into the temporary folder (``--out`` under it); a digest or an output that
does so names the machine's folder.

Not machine paths: system paths (/usr, /dev, /proc, ...: never matched), a shebang line, the
placeholders of analysis.digest (``<run>/...``, ``~/...``), and documented examples, whose
user or folder is a placeholder (``/home/USER``, ``/scratch/me/sweep``)."""

import json
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BINARY = {".png", ".gif", ".mp4", ".jpg", ".npz", ".nc", ".pdf"}
_START = r"(?<![\w.~>$/\\-])"  # a path's first slash: not inside a word, a relative path or a URL
_REST = r"[^\s\"'<>,;:()\[\]{}|`\\*]"  # a path's characters
_MACHINE = re.compile(_START + rf"/(?:(?:home|Users)/{_REST}+|(?:root|work|mnt|scratch|data|srv)/{_REST}+)")
_TMP = re.compile(_START + rf"/(?:var/)?tmp/{_REST}+")
# a user or folder name that says "yours": a documented example, not this machine's
_PLACEHOLDER = re.compile(r"/(?:USER|user|username|NAME|me|you|\$\w+|\.\.\.)(?=/|$)")


def machine_paths(text: str, tmp: bool = False) -> list[str]:
    """The machine paths in ``text`` (with ``tmp``, those in the temporary folder too), shebangs and
    documented examples left out."""
    if text.startswith("#!"):
        text = text.partition("\n")[2]
    found = _MACHINE.findall(text) + (_TMP.findall(text) if tmp else [])
    return [p for p in found if not _PLACEHOLDER.search(p)]


def _tracked() -> list[Path]:
    names = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, text=True,
                           check=True).stdout.split("\0")
    return [ROOT / n for n in names if n and (ROOT / n).is_file() and not (ROOT / n).is_symlink()]


def _notebook_texts(path: Path) -> list[tuple[str, bool]]:
    """(text, whether the temporary folder counts) of a notebook: its sources, then its outputs (images left out)."""
    nb = json.loads(path.read_text(encoding="utf-8"))
    out = []
    for cell in nb["cells"]:
        out.append(("".join(cell.get("source", "")), False))
        for o in cell.get("outputs", []):
            texts = [o.get("text", ""), o.get("traceback", "")] + [
                v for k, v in o.get("data", {}).items() if k.startswith("text/") or k.endswith("json")]
            out += [("".join(t) if isinstance(t, list) else json.dumps(t) if isinstance(t, dict) else t, True)
                    for t in texts]
    return out


def _nc_strings(path: Path) -> list[str]:
    import netCDF4

    with netCDF4.Dataset(path) as ds:
        return [v for h in [ds, *ds.variables.values()] for k in h.ncattrs()
                if isinstance(v := h.getncattr(k), str)]


def found_in(path: Path, rel: str | None = None) -> list[str]:
    """'file: path' for each machine path in a tracked file (``rel``: its path in the checkout)."""
    rel = rel or path.relative_to(ROOT).as_posix()
    digest = rel.startswith("results/") and rel != "results/README.md"
    if path.suffix == ".nc":
        texts = [(t, True) for t in _nc_strings(path)] if digest else []
    elif path.suffix == ".ipynb":
        texts = _notebook_texts(path)
    elif path.suffix in BINARY:
        texts = []
    else:
        raw = path.read_bytes()
        texts = [] if b"\0" in raw[:8192] else [(raw.decode("utf-8", errors="replace"), digest)]
    return [f"{rel}: {p}" for text, tmp in texts for p in machine_paths(text, tmp)]


def test_no_committed_file_names_a_machine_path():
    found = [hit for path in _tracked() for hit in found_in(path)]
    assert not found, "absolute paths of a machine in committed files:\n" + "\n".join(found)


@pytest.mark.parametrize("text, tmp, hits", [
    ("into " + "/wo" + "rk/runs/W_baseline_s1\n", False, 1),
    ('"command": ["' + "/ro" + 'ot/.cache/taichi_dem/fill-0a.npz"]', False, 1),
    ("cd " + "/ho" + "me/alice/taichi_dem && ls " + "/mn" + "t/data/x", False, 2),
    ("--out " + "/tm" + "p/qd", False, 0),      # a command in the docs
    ("--out " + "/tm" + "p/qd", True, 1),       # a digest's or an output's
    ("#!" + "/ho" + "me/alice/venv/bin/python\nprint()\n", False, 0),
    ("/usr/bin/time, /dev/null, /proc/cpuinfo, https://doi.org/10.1103/PhysRevLett.118.218001", True, 0),
    ("<run>/report, <repo>/registry/deep/wide_silo.json, ~/.cache/taichi_dem, <tmp>/qdcache", True, 0),
    ("docs/work/x, runs/tmp/y, --out /scratch/me/sweep, /home/USER/.cache", True, 0),
    ("the roots " + "/wo" + "rk, /mnt and /scratch/; a pattern r\"" + "/wo" + "rk/|" + "/ro" + "ot/\"", False, 0),
])
def test_what_counts_as_a_machine_path(text, tmp, hits):
    assert len(machine_paths(text, tmp)) == hits, machine_paths(text, tmp)


def test_a_planted_path_is_found(tmp_path):
    """A digest's log, a notebook's output and a doc, each with a machine path, fail the scan."""
    log, nb, doc = tmp_path / "run.log", tmp_path / "nb.ipynb", tmp_path / "page.md"
    log.write_text("2026-12-24T03:14:40 start: deep on cpu, 20 periods, into " + "/wo" + "rk/runs/x\n")
    nb.write_text(json.dumps({"cells": [{"cell_type": "code", "source": "run = load_run('/tm' + 'p/qd')",
                                         "outputs": [{"output_type": "stream", "text": ["/tm" + "p/qd\n"]}]}]}))
    doc.write_text("python -m analysis.report runs/x --out " + "/tm" + "p/report  # a command: fine\n"
                   "see " + "/ho" + "me/alice/notes.md\n")
    assert found_in(log, "results/x/run.log") == ["results/x/run.log: " + "/wo" + "rk/runs/x"]
    assert found_in(nb, "notebooks/nb.ipynb") == ["notebooks/nb.ipynb: " + "/tm" + "p/qd"]  # the output's only
    assert found_in(doc, "docs/page.md") == ["docs/page.md: " + "/ho" + "me/alice/notes.md"]
