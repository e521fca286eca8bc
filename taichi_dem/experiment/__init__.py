"""The experiment: the vibrated silo-tube system built from a spec, and its initial bed.

It owns the system's walls (``silo``: their list and outlines, no Taichi), the engine of a
spec (``system``), the pour or the packing read from a file and its cache (``filling``,
``packing``, ``packing_files``), the measures of the initial bed (``bed_metrics``) and the
single-impact experiment of ``python -m taichi_dem.collide`` (``impact``). It may import
taichi_dem.model, taichi_dem.engine and taichi_dem.recording (the observer that measures
the poured bed, the atomic cache files), not the applications.
"""
