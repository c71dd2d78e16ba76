#!/bin/bash
# Walker2D end-to-end seed 0 again (its committed CSVs: results/fig_sample_efficiency/run_csvs/walker2d_end_to_end_s0),
# for the RL-comparison figure's end-to-end checkpoint; outputs kept apart from the committed 3-seed figure.
cd "$(dirname "$0")/../.."  # the repository root
OMP_NUM_THREADS=1 python recipes/fig_sample_efficiency.py --mode run --robot walker2d --seeds 0 --methods end_to_end \
  --iterations 250 --e2e-setting kp_x2 --runs-root runs/sample_efficiency --out runs/se_walker2d_rerun
