#!/bin/bash
# The figure and table of docs/CROSSCHECK.md, "The frictionless control", from the run
# directories of validation/damping/README.md (R: where they are, default $TAICHI_DEM_RUNS, else
# runs/ in the checkout).
R=${R:-${TAICHI_DEM_RUNS:-runs}}
cd "$(dirname "$0")/../.." && python validation/damping/compare.py \
 --panel "(a) the code: one law (constant ε in LIGGGHTS and B, viscoelastic in LAMMPS and A), rolling off, one start;ours A (viscoelastic), control=$R/A_visco_control;LAMMPS (viscoelastic), control=$R/L_visco_control;ours B (constant ε), control=$R/B_const_control;LIGGGHTS (constant ε), control=$R/G_liggghts_control;ours A, baseline=$R/A_visco_baseline;LAMMPS, baseline=$R/L_visco_baseline;LIGGGHTS, baseline=$R/G_liggghts_baseline" \
 --panel "(b) the damping law, rolling off, one start;viscoelastic, control=$R/A_visco_control;constant ε, control=$R/B_const_control;viscoelastic, baseline=$R/A_visco_baseline;constant ε, baseline=$R/B_const_baseline" \
 --panel "(c) the damping law, rolling on (the registry's law), two pours;viscoelastic, control=$R/C_visco_control;constant ε, control=$R/D_const_control;viscoelastic, baseline=$R/C_visco_baseline;constant ε, baseline=$R/D_const_baseline;viscoelastic, control, 2nd pour=$R/C1_visco_control;constant ε, control, 2nd pour=$R/D1_const_control;viscoelastic, baseline, 2nd pour=$R/C1_visco_baseline" \
 --panel "(d) the control itself, rolling on, viscoelastic;control, the baseline's bed=$R/C_visco_control;control, its own frictionless-walled bed=$R/E_visco_control_ownbed;control, spring-dashpot rolling=$R/F_visco_control_sdroll;baseline=$R/C_visco_baseline" \
 --fig docs/figures/control_laws.png --table docs/figures/control_laws.md
