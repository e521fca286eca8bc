"""Analysis of taichi_dem run directories with xarray (never imports Taichi).

Typical use::

    import analysis as an
    run = an.load_run("runs/quick_baseline")
    rise = an.period_average(run.series.capillary_rise, run.period)
    stages = an.detect_stages(run.series.column_height, run.period)
"""

from .load import Run, load_run, load_runs
from .heights import period_average, steady_state
from .stages import Stage, detect_stages, spectral_power
from .tracers import acceleration_phases, phase_lag, tracer_kinematics
from .profiles import stage_profiles, radial_profile
from .sweep import final_rise, load_sweep

__all__ = ["Run", "load_run", "load_runs", "period_average", "steady_state", "Stage",
           "detect_stages", "spectral_power", "acceleration_phases", "phase_lag",
           "tracer_kinematics", "stage_profiles", "radial_profile", "load_sweep", "final_rise"]
