"""The GPU code path, run on every CI run through Vulkan (Mesa's software driver where no GPU
is present), and the backend choice (taichi_dem/engine/backend.py)."""

import os
import subprocess
import sys

import pytest

from taichi_dem.engine import backend, devices

from conftest import PAPER, ROOT

VULKAN = devices.vulkan_devices()
GPU_TESTS = ["tests/test_collision.py", "tests/test_contact_network.py", "tests/test_engine_invariants.py",
             "tests/test_fields.py", "tests/test_gpu_scheme.py",
             "tests/test_precision.py"]


@pytest.mark.skipif(not VULKAN, reason="no Vulkan device: install mesa-vulkan-drivers and libvulkan1 (.ci/run does)")
def test_gpu_scheme_tests_pass_on_vulkan():
    """The tests marked gpu_scheme, in a session of their own on Vulkan: restitution against
    the exact integral, momentum, determinism, history across rebuilds, a vibrated run
    against the CPU."""
    env = {**os.environ, "TAICHI_DEM_TEST_ARCH": "vulkan"}
    res = subprocess.run([sys.executable, "-m", "pytest", "-q", "-m", "gpu_scheme", "-p", "no:cacheprovider",
                          *GPU_TESTS], cwd=ROOT, env=env, capture_output=True, text=True, timeout=2400)
    tail = res.stdout[-4000:]
    assert res.returncode == 0, tail
    summary = tail.strip().splitlines()[-1]
    assert "failed" not in summary and "skipped" not in summary and "passed" in summary, summary
    print(f"on Vulkan ({VULKAN[0][0]}): {summary}")


def fake_devices(monkeypatch, cuda=(), vulkan=()):
    monkeypatch.setattr(devices, "cuda_devices", lambda: list(cuda))
    monkeypatch.setattr(devices, "vulkan_devices", lambda: list(vulkan))


def test_gpu_and_auto_never_choose_a_software_driver(monkeypatch):
    fake_devices(monkeypatch, vulkan=[("llvmpipe (LLVM 15.0.6, 256 bits)", "cpu")])
    software = "numerics.arch = gpu: no such device.*llvmpipe.*only with arch = vulkan"
    with pytest.raises(backend.BackendError, match=software):
        backend.choose("gpu")
    with pytest.raises(backend.BackendError, match="numerics.arch = cuda"):
        backend.choose("cuda")
    assert backend.choose("auto")[0] == "cpu"
    assert backend.choose("vulkan") == ("vulkan", "llvmpipe (LLVM 15.0.6, 256 bits)")


def test_gpu_prefers_cuda_then_a_vulkan_gpu(monkeypatch):
    fake_devices(monkeypatch, vulkan=[("llvmpipe", "cpu"), ("AMD Radeon RX 7900", "discrete")])
    assert backend.choose("gpu") == ("vulkan", "AMD Radeon RX 7900")
    assert backend.choose("auto") == ("vulkan", "AMD Radeon RX 7900")
    assert backend.choose("vulkan") == ("vulkan", "AMD Radeon RX 7900")
    fake_devices(monkeypatch, cuda=["NVIDIA H100"], vulkan=[("NVIDIA H100", "discrete")])
    assert backend.choose("gpu") == ("cuda", "NVIDIA H100") and backend.choose("auto")[0] == "cuda"
    fake_devices(monkeypatch)
    with pytest.raises(backend.BackendError, match="numerics.arch = vulkan: no such device"):
        backend.choose("vulkan")


@pytest.mark.skipif(devices.cuda_devices() or any(k in devices.GPU_KINDS for _, k in VULKAN),
                    reason="this machine has a GPU")
@pytest.mark.parametrize("cli", [
    ["taichi_dem.collide", str(PAPER), "--partner", "particle", "--vn", "1", "--json", "--set", "numerics.arch=gpu"],
    ["taichi_dem.run", str(ROOT / "tests" / "data" / "tiny.json"), "--arch", "gpu", "--out", "never"],
])
def test_a_gpu_that_is_not_there_is_exit_2_not_a_cpu_run(cli, tmp_path):
    res = subprocess.run([sys.executable, "-m", *cli], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert res.returncode == 2, res.stderr
    assert "numerics.arch = gpu" in res.stderr and "no CUDA device" in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "never").exists()
