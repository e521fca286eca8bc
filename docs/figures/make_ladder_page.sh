#!/bin/bash
# Remakes docs/figures/ladder.md and docs/figures/ladder.png from the committed digests (results/):
# bash docs/figures/make_ladder_page.sh
cd "$(dirname "$0")/../.."
export TI_SKIP_VERSION_CHECK=1
CTRL1=results/L1mm_side_floor_s0,results/L1mm_side_floor_s1
LADDER="python -m analysis.ladder --periods 20 --rung results/W_baseline_s0_70,results/W_baseline_s1 results/W_side_floor_s0,results/W_side_floor_s1 --rung results/L1mm_baseline_s0,results/L1mm_baseline_s1 $CTRL1 --figure docs/figures/ladder.png"
ENSEMBLE="python -m analysis.ensemble --periods 16 20 \"baseline, tube/d 6.67=results/W_baseline_s0_70,results/W_baseline_s1\" \"side wall + floor frictionless, tube/d 6.67=results/W_side_floor_s0,results/W_side_floor_s1\" \"baseline, tube/d 8=results/L1mm_baseline_s0,results/L1mm_baseline_s1\" \"side wall + floor frictionless, tube/d 8=$CTRL1\""
{
cat <<HEAD
# The ladder in grain size: tables

The paper's silo, tube and drive with grains of 1.2 mm (tube/d 6.67) and 1.0 mm (tube/d 8),
each rung a baseline and its side + floor frictionless control, from the committed digests
(results/README.md says which run made each). This page is remade by
\`bash docs/figures/make_ladder_page.sh\`. The ladder's table, made by

    $LADDER

(the pours: ± is the standard error across them; the rungs' stages, each pour's; the
extrapolation: a line in d/tube through the two rungs, its ± the pours' spread only, pooled
over the rungs, not the error of assuming a line):

HEAD
eval "$LADDER" | grep -v '^wrote'
cat <<MID

Each pour over periods 16–20 (the window's mean ± the standard deviation of its period means,
the run's own fluctuation), made by

    $ENSEMBLE

The costs are those of two sessions on the same kind of 2-core VM (seed 0's 1.2 mm baseline
and control and 1 mm baseline on 2026-12-22, the others on 2026-12-24, each run alone on both
threads); the later session's host ran the same runs 20–40 % faster, so a cost is compared
within a session only (benchmarks/RESULTS.md).

MID
eval "$ENSEMBLE" | sed -n '/^Each realization/,$p' | tail -n +2
} > docs/figures/ladder.md
