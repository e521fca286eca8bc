import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "1")

from taichi_dem.engine import backend  # noqa: E402
from taichi_dem.model.spec import load_spec  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
REGISTRY = ROOT / "registry"
PAPER = REGISTRY / "paper_baseline.json"

# the backend of this test session: the CPU, or (TAICHI_DEM_TEST_ARCH=vulkan) the GPU scheme on
# Vulkan for the tests marked gpu_scheme (tests/test_vulkan.py runs them in a subprocess)
TEST_ARCH = os.environ.get("TAICHI_DEM_TEST_ARCH", "cpu")
backend.init(TEST_ARCH, cpu_threads=2)


@pytest.fixture
def paper_spec():
    return load_spec(PAPER)


def spec_with(*overrides):
    return load_spec(PAPER, list(overrides))


def edited_spec(tmp_path, source, edit):
    """A copy of the spec file ``source`` changed in place by ``edit(data)``, in tmp_path."""
    data = json.loads(Path(source).read_text())
    edit(data)
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(data))
    return path


TINY = ROOT / "tests" / "data" / "tiny.json"
PERIODS = "vibration.periods=0.4"  # 20 samples, a checkpoint every 3


def run_cli(*args, spec=TINY, wait=True):
    """``python -m taichi_dem.run SPEC --quiet ARGS`` in a subprocess."""
    cmd = [sys.executable, "-m", "taichi_dem.run", str(spec), "--quiet", *args]
    if not wait:
        return subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)


@pytest.fixture(scope="session")
def cache_dir(tmp_path_factory):
    """One filling cache for the whole session (subprocesses inherit it)."""
    path = tmp_path_factory.mktemp("fill-cache")
    os.environ["TAICHI_DEM_CACHE"] = str(path)
    return path


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory, cache_dir):
    """The tiny system for 0.4 periods."""
    out = tmp_path_factory.mktemp("runs") / "tiny"
    res = run_cli("--out", str(out), "--set", PERIODS)
    assert res.returncode == 0, res.stderr
    return out


@pytest.fixture(scope="session")
def analysis_run(tmp_path_factory, cache_dir):
    """The tiny system for 1.2 periods: one whole profile period, for analysis and notebooks."""
    out = tmp_path_factory.mktemp("runs") / "tiny_long"
    res = run_cli("--out", str(out), "--set", "vibration.periods=1.2")
    assert res.returncode == 0, res.stderr
    return out
