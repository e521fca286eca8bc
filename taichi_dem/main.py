"""The ``taichi-dem`` console script's entry point (pyproject.toml): taichi_dem/apps/main.py."""
from taichi_dem.apps.main import main  # noqa: F401
