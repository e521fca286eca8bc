#!/bin/bash
# Remakes docs/figures/ladder.md and docs/figures/ladder.png from the committed digests (results/):
# bash docs/figures/make_ladder_page.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
export TI_SKIP_VERSION_CHECK=1
# each rung's pours, written once (comma-separated digests; the ladder and the ensemble read the same)
BASE12=results/W_baseline_s0_70,results/W_baseline_s1
CTRL12=results/W_side_floor_s0,results/W_side_floor_s1
BASE1=results/L1mm_baseline_s0,results/L1mm_baseline_s1
CTRL1=results/L1mm_side_floor_s0,results/L1mm_side_floor_s1
BASE085=results/L0p85mm_baseline_s0
CTRL085=results/L0p85mm_side_floor_s0
LADDER="python -m analysis.ladder --periods 20 --rung $BASE12 $CTRL12 --rung $BASE1 $CTRL1 --rung $BASE085 $CTRL085 --figure docs/figures/ladder.png"
ENSEMBLE="python -m analysis.ensemble --periods 16 20 \"baseline, tube/d 6.67=$BASE12\" \"side wall + floor frictionless, tube/d 6.67=$CTRL12\" \"baseline, tube/d 8=$BASE1\" \"side wall + floor frictionless, tube/d 8=$CTRL1\" \"baseline, tube/d 9.41=$BASE085\" \"side wall + floor frictionless, tube/d 9.41=$CTRL085\""
{
cat <<HEAD
# The ladder in grain size: tables

The paper's silo, tube and drive with grains of 1.2 mm (tube/d 6.67), 1.0 mm (tube/d 8) and
0.85 mm (tube/d 9.41), each rung a baseline and its side + floor frictionless control (two
pours each at 1.2 and 1.0 mm; one pour each at 0.85 mm), from the committed digests (results/README.md says which run made each). This page is remade by
\`bash docs/figures/make_ladder_page.sh\`. The ladder's table, made by

    $LADDER

(the pours: ± is the standard error across them, none for a rung of one pour; the rungs'
stages, each pour's; the extrapolation: a weighted line in d/tube through the rungs, each
rung's error from the pours' variance pooled over the rungs with two pours (2 degrees of
freedom), so the single 0.85 mm pours get an error too; with three rungs the line is tested,
its χ² on one degree of freedom against that variance (an F test on (1, 2)), and its ± pools
the pours' and the line's residuals' estimates of the variance; beside it the line through
the finest two rungs alone, the model's systematic; baselines and controls alike):

HEAD
eval "$LADDER" | grep -v '^wrote'
cat <<MID

Each pour over periods 16–20 (the window's mean ± the standard deviation of its period means,
the run's own fluctuation), made by

    $ENSEMBLE

The costs are those of four sessions on the same kind of 2-core VM (seed 0's 1.2 mm
baseline and control and 1 mm baseline on 2026-12-22, the 0.85 mm baseline in the eighth
session, its control in the ninth, the others in the seventh, all three on 2026-12-24, each
run alone on both threads); the hosts' speeds differ by 20 % to a factor of two (the ninth
session's host ran the 1 mm control at half the seventh's speed), so a cost is compared
within a session only (benchmarks/RESULTS.md).

MID
eval "$ENSEMBLE" | sed -n '/^Each realization/,$p' | tail -n +2
} > docs/figures/ladder.md
