"""Analysis of taichi_dem run directories with xarray (never imports Taichi).

Typical use::

    import analysis as an
    run = an.load_run("runs/quick_baseline")
    rise = an.period_average(run.series.capillary_rise, run.period)
    stages = an.detect_stages(run.series.column_height, run.period)
"""

import os

os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")  # read runs that are still writing

from .heights import period_average, steady_state  # noqa: E402
from .load import Run, load_run, load_runs  # noqa: E402
from .profiles import radial_profile, stage_profile_errors, stage_profiles, standard_error  # noqa: E402
from .stages import Stage, detect_stages, persistent_kinds, spectral_power, window_kinds, window_table  # noqa: E402
from .sweep import final_rise, load_sweep  # noqa: E402
from .tracers import acceleration_phases, oscillation_amplitude, phase_lag, tracer_kinematics  # noqa: E402

__all__ = ["Run", "load_run", "load_runs", "period_average", "steady_state", "Stage",
           "detect_stages", "spectral_power", "acceleration_phases", "phase_lag",
           "tracer_kinematics", "oscillation_amplitude", "stage_profiles", "stage_profile_errors", "standard_error",
           "radial_profile", "window_kinds", "window_table", "persistent_kinds", "load_sweep", "final_rise"]
