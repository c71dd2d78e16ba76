#!/bin/bash
# Walker2D continuation of seed 2 from iteration 735 with a linear lr decay 5e-4 -> 5e-5 (2026-12-12)
cd "$(dirname "$0")/../.."  # the repository root
OMP_NUM_THREADS=1 python recipes/walker2d_ppo.py default --train.log.run-dir runs/walker2d_ppo_anneal --train.log.no-progress \
  --train.ppo.gamma 0.95 --train.ppo.lr 5e-4 --train.seed 2 --speed-reward-scale 0.5 --speed-resample-prob 0.02 \
  --train.iterations 885 --train.ppo.lr-final 5e-5 --train.ppo.lr-anneal-start 735 --resume runs/walker2d_ppo_anneal
