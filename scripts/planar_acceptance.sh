#!/usr/bin/env bash
# Planar HL acceptance (Rabbit, Walker2D): the held-out evaluations of one checkpoint on one seed,
# then the table (recipes/acceptance.py -> OUT/acceptance.csv). Run once per final checkpoint:
#   bash scripts/planar_acceptance.sh ROBOT CHECKPOINT SEED OUT [WORKERS]
# e.g. bash scripts/planar_acceptance.sh rabbit runs/rabbit_slope_push_s1/checkpoints/iter_000550_<id>.pt 424242 results/rabbit_slope/push_s1_seed424242 2
# The table over the training seeds: python recipes/acceptance.py --robot ROBOT --folders OUT1 OUT2 OUT3 --out MEAN.csv
set -euo pipefail
cd "$(dirname "$0")/.."  # the repository root
robot=$1; ck=$2; seed=$3; out=$4; workers=${5:-1}
export OMP_NUM_THREADS=1 WANDB_MODE=offline
# slope grid: 9 v_x in [-1, 1] x 9 slopes in -20..20 deg x 3 episodes (fig_slope_grid's defaults)
python recipes/fig_slope_grid.py --robot "$robot" --checkpoint "$ck" --episodes 3 --seed "$seed" --workers "$workers" \
  --out "$out/slope_grid" --no-wandb
# push grid as committed: 8 forces x 5 durations x 3 phases x 2 initial states (fig_force_push's defaults)
python recipes/fig_force_push.py --robot "$robot" --checkpoint "$ck" --repeats 2 --seed "$seed" --workers "$workers" \
  --out "$out/force_push" --no-wandb
# SWEEP and AGGRESSIVE under FL and ID-QP, each with both gain sets, 5 worlds
python recipes/fig_speed_tracking.py --checkpoints "$ck" --robots "$robot" --seed "$seed" --out "$out/speed_tracking" \
  --no-wandb
python recipes/acceptance.py --robot "$robot" --folders "$out"
