"""Recording: what a run measures on the device and how it lands on disk.

It owns the one table of output variables (``variables``), the device reductions of the
observables (``observables``), the coarse-grained (r, z) grid (``field_grid``), the animation
slab (``slab_frames``), the contact network (``contact_network``), the NetCDF writers
(``writers``), the run directory with its status, checkpoints and provenance (``rundir``),
the run log (``runlog``) and the fault-safe file tools: atomic writes and checksummed arrays
(``atomic``) and the run lock (``lock``). It may import taichi_dem.model and
taichi_dem.engine, not the experiment or the applications: it knows a state and a variable
table, not the silo.
"""
