#!/bin/bash
# Digit sample-efficiency figure from the two committed Digit runs (one seed each; their training
# is 5-6 h on this machine): results/digit_ppo (task space, TSID) and results/digit_e2e (end to end),
# both on the same schedule and periodic evaluation (SWEEP, 2 worlds, eval seed 900001).
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=runs/sample_efficiency_digit_committed
rm -rf "$ROOT" && mkdir -p "$ROOT/digit_task_space_s0" "$ROOT/digit_end_to_end_s0"
cp results/digit_ppo/eval.csv results/digit_ppo/metrics.csv results/digit_ppo/recipe.json "$ROOT/digit_task_space_s0/"
cp results/digit_e2e/eval.csv results/digit_e2e/metrics.csv "$ROOT/digit_end_to_end_s0/"
cp results/digit_e2e/actor_iter495.recipe.json "$ROOT/digit_end_to_end_s0/recipe.json"  # eval_worlds for the fall rate
echo default > "$ROOT/digit_end_to_end_s0/e2e_setting.txt"
python recipes/fig_sample_efficiency.py --mode plot --robot digit --seeds 0 --runs-root "$ROOT" "$@"
