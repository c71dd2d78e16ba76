#!/bin/bash
# Digit end-to-end baseline on the Digit task-space run's schedule (results/digit_ppo/README.md),
# resumed across phases like that run; eval every 10 iterations on SWEEP (2 worlds, seed 900001).
#   iterations   1-375: 2,400 samples/iteration (16 worlds x 150 HL steps), lr 5e-4, speed-reward width 0.5
#   iterations 376-395: 4,800 samples/iteration (300 HL steps), lr 3e-4, width 0.5
#   iterations 396-495: 4,800 samples/iteration, lr 3e-4, width 1.0
# Iterations 1-40 ran with --collector single --num-worlds 16 (same 16 worlds in one process).
cd "$(dirname "$0")/../.."  # the repository root
COMMON="--env digit_e2e --collector multiprocess --num-worlds 8 --train.log.run-dir runs/digit_e2e --train.log.no-progress
  --train.ppo.gamma 0.95 --speed-resample-prob 0.02"
last() { ls runs/digit_e2e/checkpoints/iter_*.pt 2>/dev/null | sed 's/.*iter_0*//; s/\.pt//' | sort -n | tail -1; }
R() { if [ -f runs/digit_e2e/metrics.csv ]; then echo "--resume runs/digit_e2e"; fi; }
export OMP_NUM_THREADS=1
[ "$(last)" -lt 375 ] 2>/dev/null || [ -z "$(last)" ] && python recipes/digit_ppo.py $COMMON --train.iterations 375 \
  --train.steps-per-iter 150 --train.ppo.lr 5e-4 --speed-reward-scale 0.5 $(R)
[ "$(last)" -ge 375 ] && [ "$(last)" -lt 395 ] && python recipes/digit_ppo.py $COMMON --train.iterations 395 \
  --train.steps-per-iter 300 --train.ppo.lr 3e-4 --speed-reward-scale 0.5 $(R)
[ "$(last)" -ge 395 ] && [ "$(last)" -lt 495 ] && python recipes/digit_ppo.py $COMMON --train.iterations 495 \
  --train.steps-per-iter 300 --train.ppo.lr 3e-4 --speed-reward-scale 1.0 $(R)
