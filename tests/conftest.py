import os
from pathlib import Path

import pytest

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "1")

from taichi_dem import backend  # noqa: E402
from taichi_dem.spec import load_spec  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
REGISTRY = ROOT / "registry"
PAPER = REGISTRY / "paper_baseline.json"

backend.init("cpu", cpu_threads=2)


@pytest.fixture
def paper_spec():
    return load_spec(PAPER)


def spec_with(*overrides):
    return load_spec(PAPER, list(overrides))
