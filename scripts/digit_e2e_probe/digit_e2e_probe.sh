#!/bin/bash
# Digit end-to-end baseline, short probe (2026-12-12): does the same PPO learn on digit_e2e?
cd "$(dirname "$0")/../.."  # the repository root
if [ -f runs/digit_e2e_probe/metrics.csv ]; then R="--resume runs/digit_e2e_probe"; else R=""; fi
OMP_NUM_THREADS=1 nice -n 10 python recipes/digit_ppo.py --env digit_e2e --collector single --train.log.run-dir runs/digit_e2e_probe \
  --train.log.no-progress --train.iterations 40 --train.steps-per-iter 300 --num-worlds 8 \
  --train.ppo.gamma 0.95 --train.ppo.lr 5e-4 --speed-reward-scale 0.5 --speed-resample-prob 0.02 $R
