"""Analysis of taichi_dem run directories with xarray (never imports Taichi).

Typical use::

    import analysis as an
    run = an.load_run("runs/quick_baseline")
    rise = an.period_average(run.series.capillary_rise, run.period)
    gained = an.run_rise_measures(run).inventory_rise      # grains gained, as a height
    per_period = an.period_measures(run)                   # period means, drive phases, 2T means
    stages = an.detect_stages(run.series.column_height, run.period, tol=run.diameter)
"""

import os

os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")  # read runs that are still writing

from .heights import pair_mean, period_average, steady_state, two_period_average  # noqa: E402
from .load import Run, load_run, load_runs  # noqa: E402
from .phases import drive_phases, phase_locked  # noqa: E402
from .profiles import radial_profile, stage_profile_errors, stage_profiles, standard_error  # noqa: E402
from .rise import period_measures, rise_measures, run_rise_measures  # noqa: E402
from .stages import Stage, alternation, detect_stages, persistent_kinds, spectral_power, window_kinds, window_table  # noqa: E402
from .sweep import final_rise, load_sweep  # noqa: E402
from .tracers import acceleration_phases, oscillation_amplitude, phase_lag, tracer_kinematics  # noqa: E402

__all__ = ["Run", "load_run", "load_runs", "period_average", "pair_mean", "two_period_average", "steady_state",
           "drive_phases", "phase_locked", "rise_measures", "run_rise_measures", "period_measures", "alternation",
           "Stage",
           "detect_stages", "spectral_power", "acceleration_phases", "phase_lag",
           "tracer_kinematics", "oscillation_amplitude", "stage_profiles", "stage_profile_errors", "standard_error",
           "radial_profile", "window_kinds", "window_table", "persistent_kinds", "load_sweep", "final_rise"]
