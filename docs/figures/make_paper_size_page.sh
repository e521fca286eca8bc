#!/bin/bash
# Remakes docs/figures/paper_size.md and its figures from the committed digest of the paper-size
# run (results/paper_size_s0) and the ladder's digests: bash docs/figures/make_paper_size_page.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
export TI_SKIP_VERSION_CHECK=1
RUN=${RUN:-results/paper_size_s0}  # the digest (another run directory for a look before it is digested)
# the ladder's pours, as in make_ladder_page.sh
BASE12=results/W_baseline_s0_70,results/W_baseline_s1
BASE1=results/L1mm_baseline_s0,results/L1mm_baseline_s1
BASE085=results/L0p85mm_baseline_s0
CTRL12=results/W_side_floor_s0,results/W_side_floor_s1
CTRL1=results/L1mm_side_floor_s0,results/L1mm_side_floor_s1
CTRL085=results/L0p85mm_side_floor_s0
CTRL=${CTRL:-results/paper_size_frictionless_s0}  # its side + floor frictionless control, from the same pour
whole_periods() {  # a run's (or digest's) whole periods
  python -c "from analysis.load import load_run; r = load_run('$1'); print(int(float(r.series.time[-1]) / r.period + 1e-9))"
}
PERIODS=$(whole_periods "$RUN")
PAGE="python -m analysis.run_page $RUN --figures docs/figures --prefix paper_size"
RUNGS="--rung $BASE12 --rung $BASE1 --rung $BASE085"
AT="$RUN"
TITLE="The paper-size run: its first $PERIODS periods"
CONTROL_PAGE=""
CONTROL_NOTE=""
if [ -d "$CTRL" ]; then  # the control has run: its own page section, and set against the rungs' controls
  CONTROL_PERIODS=$(whole_periods "$CTRL")
  CONTROL_PAGE="python -m analysis.run_page $CTRL --figures docs/figures --prefix paper_size_frictionless"
  RUNGS="--rung $BASE12 $CTRL12 --rung $BASE1 $CTRL1 --rung $BASE085 $CTRL085"
  AT="$RUN $CTRL"
  TITLE="$TITLE, its control's first $CONTROL_PERIODS"
  CONTROL_NOTE="
The control is set against the rungs' controls the same way, over its first
$(( CONTROL_PERIODS < PERIODS ? CONTROL_PERIODS : PERIODS )) periods (the second table, the figure's second row; each control from its
baseline's bed)."
fi
LADDER="python -m analysis.ladder --block 1 --periods $PERIODS $RUNGS --at-target $AT --period-figure docs/figures/paper_size_vs_ladder.png"
{
cat <<HEAD
# $TITLE

The paper's own system (\`registry/deep/paper_size.json\`: 200,000 spheres of 0.6 mm in the
paper's 28.2 mm silo, the 8 mm tube, tube/d 13.3, A = 12.42 mm, f = 10 Hz, poured at random,
seed 0), one realization, run on the two cores of the project's CPU machine as far as a
session allowed (results/README.md gives the command and where the run stands). This page is
remade from its digest by \`bash docs/figures/make_paper_size_page.sh\`; made by

    $PAGE

HEAD
eval "$PAGE" | grep -v '^wrote'
if [ -n "$CONTROL_PAGE" ]; then
cat <<CONTROL

## Its control: the side wall and floor frictionless

\`registry/deep/paper_size_frictionless_silo.json\`: the same pour (the same packing, from the
cache) with no friction on the silo's side wall and floor, the tube's kept; one realization,
paired with the baseline above (results/README.md says where it stands). Made by

    $CONTROL_PAGE

CONTROL
eval "$CONTROL_PAGE" | grep -v '^wrote' | sed -E 's/^(#+) /#\1 /'  # its headings one level down
fi
cat <<MID

## Against the ladder, period by period

Each whole period's inventory rise (Eq. 29) and period-mean rise of the ladder's baselines
(1.2, 1.0 and 0.85 mm in the same silo, tube and drive: docs/figures/ladder.md), a line in
d/tube through them, set against this run at its own tube/d (not fitted; its error from the
ladder's pooled pour-to-pour variance, as for a rung of one pour); the figure draws the line's
value at tube/d 13.3 with its band against the period, the run as stars, each rung's own
periods faint beside.$CONTROL_NOTE Made by

    $LADDER

![the paper-size run against the ladder](paper_size_vs_ladder.png)

MID
eval "$LADDER" | grep -v '^wrote' | sed -n '/^At the target/,$p'
} > docs/figures/paper_size.md
