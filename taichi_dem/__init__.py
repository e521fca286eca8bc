"""taichi_dem: a Discrete Element Method engine on Taichi for vibration-induced
granular capillarity (the model: docs/MODEL.md)."""

import re
from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _installed_version
from pathlib import Path


def _version() -> str:
    """The installed distribution's version; in a source tree never installed, pyproject.toml's."""
    try:
        return _installed_version("taichi_dem")
    except PackageNotFoundError:
        pyproject = Path(__file__).resolve().parents[1] / "pyproject.toml"
        found = re.search(r'^version\s*=\s*"([^"]+)"', pyproject.read_text(), re.M) if pyproject.is_file() else None
        return found.group(1) if found else "0+unknown"


__version__ = _version()  # the one static version is pyproject.toml's [project] version
