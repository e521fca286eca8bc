"""The model: what is simulated, in numbers, with no Taichi (docs/MODEL.md).

It owns the run spec (``spec``: the validated JSON entry), the contact constants derived
from it (``constants``), the exact single-collision theory (``theory``), the derived sizes
of the silo-tube system (``geometry``) and the tube's drive law (``drive``). Pure Python,
NumPy and SciPy only: it imports no other sub-package of taichi_dem and never Taichi (a test,
tests/test_layers.py, checks both), so the specs and the analysis can use it anywhere.
"""
