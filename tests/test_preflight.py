"""The preflight (taichi_dem/apps/preflight.py): a run that cannot fit this machine is refused
before anything is allocated, poured or written (exit 2, one message with need and have);
``--no-preflight`` overrides it; the disk is checked again at each checkpoint; a failure
that ``--resume`` cannot mend does not suggest it."""

import json
import subprocess
import sys
import time
from argparse import Namespace
from types import SimpleNamespace

import pytest

from taichi_dem.apps import cost, preflight
from taichi_dem.apps import run as run_mod
from taichi_dem.experiment.system import build_engine
from taichi_dem.model.constants import derive
from taichi_dem.model.spec import load_spec

from conftest import ROOT, TINY

GB = 10**9


def errors_of(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("error:")]


def test_500_million_particles_refused_in_seconds_leaving_nothing(tmp_path):
    out, cache = tmp_path / "out", tmp_path / "cache"
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "taichi_dem.run", "quick_baseline", "--set",
                          "particles.count=500000000", "--out", str(out), "--cache", str(cache)],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    seconds = time.perf_counter() - t0
    assert res.returncode == 2, res.stderr
    assert seconds < 30, seconds  # no allocation, no pour: the spec, the estimate and the machine's figures
    (error,) = errors_of(res.stderr)
    assert "does not fit this machine" in error and "memory: needs about" in error and "available" in error
    assert "the pour's 575,000,000" in error and "free there" in error  # the pour's engine; the disk
    assert "lower particles.count" in error and "--no-preflight" in error
    assert "Traceback" not in res.stderr and "--resume" not in res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no run directory, no cache, no status
    dry = subprocess.run([sys.executable, "-m", "taichi_dem.run", "quick_baseline", "--set",
                          "particles.count=500000000", "--dry-run", "--cache", str(cache)],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert dry.returncode == 0, dry.stderr
    assert "peak memory: " in dry.stdout and "preflight: the run would be refused: memory: needs" in dry.stdout
    assert list(tmp_path.iterdir()) == []


def test_a_small_run_fits_here_and_the_flag_overrides_a_refusal(tmp_path, monkeypatch):
    """The tiny spec fits this machine (the dry run says so); on a machine faked to have
    1 MB it is refused with nothing written, and --no-preflight starts it (the run itself
    stubbed: what is shown is that it gets past the preflight)."""
    spec = load_spec(TINY)
    want = preflight.need(spec, "cpu", tmp_path / "run", tmp_path / "cache")
    assert preflight.shortfalls(want, preflight.have("cpu", want)) == []
    dry = subprocess.run([sys.executable, "-m", "taichi_dem.run", str(TINY), "--dry-run", "--cache",
                          str(tmp_path / "cache")], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert dry.returncode == 0 and "preflight: fits this machine" in dry.stdout, dry.stdout + dry.stderr

    monkeypatch.setattr(preflight, "available_memory", lambda: (10**6, "a fake machine"))
    out = tmp_path / "run"
    args = [str(TINY), "--out", str(out), "--cache", str(tmp_path / "cache"), "-q"]
    with pytest.raises(SystemExit) as refused:
        run_mod.main(args)
    assert refused.value.code == 2 and not out.exists()
    started = []
    monkeypatch.setattr(run_mod, "execute", lambda spec, run_dir, event, *a, **k: started.append(event) or 0)
    assert run_mod.main(args + ["--no-preflight"]) == 0 and started == ["start"]
    assert run_mod.run(TINY, out, cache=tmp_path / "cache", preflight=False, force=True) == 0
    assert started == ["start", "start"]


def test_a_disk_too_small_is_refused_before_the_run(tmp_path):
    """A real shortfall: the tiny run's directory on a 256 KiB tmpfs (its outputs and
    checkpoints need some MB): refused, exit 2, the disk named, nothing written on it."""
    from test_faults import _can_mount_tmpfs

    if not _can_mount_tmpfs(tmp_path):
        pytest.skip("needs a mount namespace (unshare -m) to mount a small tmpfs")
    disk = tmp_path / "disk"
    disk.mkdir()
    cmd = [sys.executable, "-m", "taichi_dem.run", str(TINY), "--quiet", "--out", str(disk / "run")]
    script = f"mount -t tmpfs -o size=256k tmpfs {disk} && {{ {' '.join(cmd)}; rc=$?; ls -A {disk}; exit $rc; }}"
    res = subprocess.run(["unshare", "-m", "sh", "-c", script], capture_output=True, text=True, cwd=ROOT,
                         timeout=120)
    assert res.returncode == 2, res.stderr
    (error,) = errors_of(res.stderr)
    assert f"for outputs and checkpoints in {disk / 'run'}" in error and "free there" in error
    assert "write elsewhere (--out, --cache)" in error and "memory:" not in error
    assert res.stdout.strip().splitlines()[-1:] != ["run"]  # the tmpfs is left empty


def fake_have(memory=16 * GB, device=None, disks=None):
    return preflight.Have(memory, "fake", device, "fake device", disks or {})


def test_shortfalls_compare_need_with_have():
    need = preflight.Need(8 * GB, None, {preflight.OUT: ("/runs/x", 3 * GB), preflight.CACHE: ("/cache", 2 * GB)},
                          "how", 1_000_000)
    one_disk = {preflight.OUT: preflight.Disk("/runs/x", 1, 6 * GB),
                preflight.CACHE: preflight.Disk("/cache", 1, 6 * GB)}
    assert preflight.shortfalls(need, fake_have(disks=one_disk)) == []
    (memory,) = preflight.shortfalls(need, fake_have(memory=4 * GB, disks=one_disk))
    assert memory.startswith("memory: needs about 8 GB at its peak (how), 4 GB available (fake)")
    assert "about 480,519 particles would fit" in memory  # (4 GB - 0.3 GB) / (8 GB - 0.3 GB) of them
    # one file system: the outputs and the cache summed against its free space
    tight = {k: preflight.Disk(d.where, 1, 4 * GB) for k, d in one_disk.items()}
    (disk,) = preflight.shortfalls(need, fake_have(disks=tight))
    assert disk == ("disk: needs about 5 GB (3 GB for outputs and checkpoints in /runs/x and 2 GB for the packing "
                    "cache in /cache), 4 GB free there")
    # two: each against its own
    apart = {preflight.OUT: preflight.Disk("/runs/x", 1, 4 * GB), preflight.CACHE: preflight.Disk("/cache", 2, 1 * GB)}
    (disk,) = preflight.shortfalls(need, fake_have(disks=apart))
    assert disk == "disk: needs about 2 GB (2 GB for the packing cache in /cache), 1 GB free there"
    # unknown memory is not a refusal; a GPU's memory is compared where it is known
    assert preflight.shortfalls(need, fake_have(memory=None, disks=one_disk)) == []
    gpu = preflight.Need(2 * GB, 90 * GB, need.disk, "how", 1_000_000)
    (dev,) = preflight.shortfalls(gpu, fake_have(device=80 * GB, disks=one_disk))
    assert dev.startswith("GPU memory: needs about 90 GB for its fields, 80 GB (fake device)")
    assert preflight.shortfalls(gpu, fake_have(device=None, disks=one_disk)) == []
    text = preflight.refusal([memory, disk])
    assert "lower particles.count" in text and "write elsewhere" in text and "--no-preflight" in text


def test_the_estimate_counts_every_engine_the_run_builds():
    """engine_bytes is what Engine.field_bytes counts (to the cell grid's scan blocks), in
    float64 and mixed precision; the peak of a start that pours holds the pour's engine for
    1.15 N and the levelled bed's for N beside the run's, one with a cached packing the
    run's only."""
    for sets in ([], ["numerics.precision=mixed"], ["numerics.contact_capacity=20"]):
        spec = load_spec(TINY, sets)
        for n in (300, 345):
            built = sum(build_engine(spec, n, vibrating=False).field_bytes().values())
            assert cost.engine_bytes(spec, n, "cpu") == pytest.approx(built, abs=1024), sets
    spec = load_spec(TINY)
    n = spec.particles.count
    poured, cached = cost.peak_memory(spec, "cpu", True), cost.peak_memory(spec, "cpu", False)
    state = cost.memory_bytes(spec, 12)
    assert poured.host - cached.host == cost.engine_bytes(spec, 1150, "cpu") + cost.engine_bytes(spec, n, "cpu") \
        + int(state / n * (2 * n + 1150)) - int(state / n * 2 * n)  # the poured grains' state on the host
    assert "the pour's 1,150" in poured.how and "pour" not in cached.how
    level_off = cost.peak_memory(load_spec(TINY, ["filling.level=false"]), "cpu", True)
    assert "the pour's 1,000" in level_off.how and "levelled" not in level_off.how
    gpu = cost.peak_memory(spec, "cuda", True)
    assert gpu.device == sum(cost.engine_bytes(spec, k, "cuda") for k in (n, 1150, n)) and gpu.host < poured.host


def test_a_resume_needs_what_its_files_still_lack(tmp_path):
    spec = load_spec(TINY)
    fresh = preflight.need(spec, "cpu", tmp_path, tmp_path / "cache")
    plan, slots = cost.Plan.of(spec), cost.contact_slots(spec, "cpu")
    est = cost.disk_bytes(spec, plan, slots)
    ckpt = cost.memory_bytes(spec, slots)
    known = sum(v for v in est.values() if v is not None)
    assert fresh.disk[preflight.OUT][1] == known + ckpt + preflight.RESERVE_MARGIN
    assert fresh.disk[preflight.CACHE][1] == ckpt  # it pours: the cache entry
    for name, n in est.items():
        if n is not None and name.endswith(".nc"):
            (tmp_path / name).write_bytes(b"\0" * n)
    for name in ("checkpoint.npz", "checkpoint.prev.npz"):
        (tmp_path / name).write_bytes(b"\0" * ckpt)
    done = preflight.need(spec, "cpu", tmp_path, tmp_path / "cache", continued=True)
    assert done.disk == {preflight.OUT: (str(tmp_path), ckpt + preflight.RESERVE_MARGIN)}  # no pour, no cache
    assert done.memory == cost.peak_memory(spec, "cpu", False).host


def stopped_run(tmp_path, free: int, no_preflight=False):
    """A VibratedRun just past its checkpoint at sample 3 (of the tiny run's 10), on a disk
    faked to have ``free`` bytes: what check_stop does."""
    spec = load_spec(TINY)
    run = run_mod.VibratedRun.__new__(run_mod.VibratedRun)
    run.spec, run.run_dir, run.args = spec, tmp_path, Namespace(no_preflight=no_preflight)
    run.signals = SimpleNamespace(requested=None)
    run.sched = run_mod.Schedule(spec, derive(spec).dt)
    run.k0, run.k_ckpt, run.ckpt_bytes = 0, 3, 10_000
    return run


def test_the_disk_is_checked_at_each_checkpoint_against_the_rest_of_the_run(tmp_path, monkeypatch):
    reserve = 2 * 10_000 + run_mod.RESERVE_MARGIN
    rest = stopped_run(tmp_path, 0).rest_bytes(3)
    assert rest == cost.output_bytes_after(load_spec(TINY), 3) > 0
    (tmp_path / "fields.nc").write_bytes(b"\0" * 3000)  # a compressed file: at the rate it grew, 3000 B per 3 samples
    assert stopped_run(tmp_path, 0).rest_bytes(3) == rest + 7000
    rest += 7000

    def with_free(free):
        monkeypatch.setattr(run_mod.shutil, "disk_usage", lambda path: SimpleNamespace(free=free))

    with_free(reserve + rest + 1)
    stopped_run(tmp_path, 0).check_stop(3)  # room: goes on
    stopped_run(tmp_path, 0).check_stop(2)  # no checkpoint here: not checked
    with_free(reserve + rest - 1)
    with pytest.raises(run_mod.DiskFull, match="less than the rest of the run will write") as err:
        stopped_run(tmp_path, 0).check_stop(3)
    assert "stopped after sample 3 (period 0.06) with a checkpoint" in str(err.value)
    stopped_run(tmp_path, 0, no_preflight=True).check_stop(3)  # --no-preflight: only the reserve
    with_free(reserve - 1)
    with pytest.raises(run_mod.DiskFull, match="nearly full"):
        stopped_run(tmp_path, 0, no_preflight=True).check_stop(3)


class Log:
    def __init__(self):
        self.lines = []

    def error(self, text):
        self.lines.append(text)

    alert = error


@pytest.mark.parametrize("err, resume", [
    (RuntimeError("[taichi] Failed to allocate 76000000000 bytes"), False),
    (MemoryError("Unable to allocate 76 GiB for an array"), False),
    (ValueError("neighbour grid of (9000, 9000, 9000) cells is too large: shrink the domain"), False),
    (run_mod.DiskFull("the disk of X is nearly full"), True),
    (KeyError("something unexpected"), True),
])
def test_only_a_failure_resume_can_mend_suggests_it(tmp_path, err, resume):
    from taichi_dem.apps.interrupt import Interrupted

    log = Log()
    assert run_mod._failure(err, tmp_path, "cpu", load_spec(TINY), log) == 1
    (line,) = log.lines
    status = json.loads((tmp_path / "status.json").read_text())
    assert status["state"] == "failed" and ("--resume" in status["reason"]) == resume, status["reason"]
    if isinstance(err, (RuntimeError, MemoryError)) and not isinstance(err, run_mod.DiskFull):
        assert status["reason"].startswith("out of memory:") and "lower particles.count" in status["reason"]
    interrupted = Log()
    run_mod._failure(Interrupted("SIGTERM", " after sample 3"), tmp_path, "cpu", load_spec(TINY), interrupted)
    assert "continue with --resume" in interrupted.lines[0]
