#!/usr/bin/env bash
# Digit critic diagnosis (2026-12-20, code 5a2c424, when the paper preset still had gamma 0.99):
# 20-iteration runs of the paper preset with 2,400 samples per iteration and one change each,
# single collector, two runs at a time on the 2 vCPUs. Gamma is explicit here so that the runs
# reproduce after the preset moved to 0.95.
cd "$(dirname "$0")/../../.."  # the repository root
export OMP_NUM_THREADS=1 WANDB_MODE=offline
common="--preset paper --collector single --train.seed 1 --train.iterations 20 --train.log.eval-every 0 --train.log.no-wandb --train.log.no-progress"
run() { name=$1; shift; python recipes/digit_ppo.py $common --train.log.run-dir runs/diag/$name "$@" > runs/diag/$name.log 2>&1; }
mkdir -p runs/diag
run D1_rows300 --num-worlds 8 --train.ppo.gamma 0.99 &
run D2_rows150 --num-worlds 16 --train.steps-per-iter 150 --train.ppo.gamma 0.99 &
wait
run D3_gamma095 --num-worlds 8 --train.ppo.gamma 0.95 &
run D4_old_recipe --num-worlds 16 --train.steps-per-iter 150 --speed-reward-scale 0.5 --speed-resample-prob 0.01 --speed-ramp-prob 0.0 --train.ppo.lr 5e-4 --train.ppo.gamma 0.99 &
wait

# 2026-12-22 (commit 12c8e3b): does a longer horizon (gamma 0.98, 1.5 s at 33 Hz) let the critic
# learn on the paper2 preset? The same 20-iteration setup, one worker, 8 worlds, two runs at once
# beside the paper2 seed-1 run (nice 19)
common2="--preset paper2 --collector single --train.seed 1 --train.iterations 20 --train.log.eval-every 0 --train.log.no-wandb --train.log.no-progress --num-worlds 8"
python recipes/digit_ppo.py $common2 --train.log.run-dir runs/diag/D5_paper2_gamma095 --train.ppo.gamma 0.95 > runs/diag/D5.log 2>&1 &
python recipes/digit_ppo.py $common2 --train.log.run-dir runs/diag/D6_paper2_gamma098 --train.ppo.gamma 0.98 > runs/diag/D6.log 2>&1 &
wait
