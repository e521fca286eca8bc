"""The applications: the command lines and what only they need.

It owns the vibrated-tube run (``run``: fill or restore, then the sample loop, its outputs
and checkpoints), one impact (``collide``), sweeps and their spec files (``sweep``,
``sweep_spec``), the JSON Schema of the spec (``schema``), the shared command-line plumbing
(``cli``), the ``taichi-dem`` dispatcher (``main``) and the run's signal handling
(``interrupt``). It is the top floor: it may import every other sub-package, and none of
them imports it. The top-level modules taichi_dem/run.py, collide.py, sweep.py, schema.py,
variables.py and main.py are two-line shims that keep ``python -m taichi_dem.run`` and the
other documented commands working.
"""
