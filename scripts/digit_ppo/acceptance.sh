#!/usr/bin/env bash
# Digit HL acceptance: every evaluation of one checkpoint on one held-out seed, the other Digit
# figures (ALIP comparison, policy actions), then the table (recipes/acceptance.py ->
# OUT/acceptance.csv). Run once per final checkpoint and seed:
#   bash scripts/digit_ppo/acceptance.sh CHECKPOINT SEED OUT [WORKERS]
# e.g. bash scripts/digit_ppo/acceptance.sh runs/digit_paper_s1/checkpoints/iter_000600_<id>.pt 424242 results/digit_ppo/paper_s1_seed424242 2
set -euo pipefail
cd "$(dirname "$0")/../.."  # the repository root
ck=$1; seed=$2; out=$3; workers=${4:-1}
export OMP_NUM_THREADS=1 WANDB_MODE=offline
grid="python recipes/fig_slope_grid.py --robot digit --checkpoint $ck --episodes 3 --seed $seed --workers $workers --no-wandb"
# command grid: the paper's v_x x v_y ranges, flat, 9 s
$grid --speeds -1 -0.5 0 0.5 1 1.5 --speeds-y -0.5 0 0.5 --slopes 0 --out "$out/command_grid"
# SWEEP and STAIRS, 5 worlds, flat, settled = without 1.5 s (50 HL steps) after each command change
for p in SWEEP STAIRS; do
  name=$(echo $p | tr A-Z a-z)
  python recipes/evaluate_policy.py --checkpoint "$ck" --worlds 5 --seed "$seed" --settle-steps 50 --profile $p \
    --slope-deg 0 --out "$out/$name" --name "$name"
done
# slope grid: 9 v_x in [-1, 1] x 5 v_y x 5 slopes in -10..10 deg
$grid --speeds -1 -0.75 -0.5 -0.25 0 0.25 0.5 0.75 1 --speeds-y -0.5 -0.25 0 0.25 0.5 --slopes -10 -5 0 5 10 \
  --out "$out/slope_grid"
# push grid: 8 forces x 5 durations x 3 phases x 2 initial states at v_d = 0.5 m/s
python recipes/fig_force_push.py --robot digit --checkpoint "$ck" --repeats 2 --seed "$seed" --workers "$workers" \
  --out "$out/force_push" --no-wandb
# the other Digit figures from the same checkpoint: ALIP comparison (SWEEP) and policy actions
python recipes/fig_alip_comparison.py --robots digit --checkpoints "$ck" --seed "$seed" --out "$out/alip_comparison" --no-wandb
python recipes/fig_policy_actions.py --checkpoint "$ck" --seed "$seed" --out "$out/policy_actions" --no-wandb
python recipes/acceptance.py --robot digit --folders "$out"
