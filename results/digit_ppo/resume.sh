#!/usr/bin/env bash
# Continue the Digit paper-preset run from its committed snapshot (snapshot.sh's inverse), in the
# background: bash results/digit_ppo/resume.sh [SEED] [RUN_DIR] [SNAPSHOT]
# (defaults 1, runs/digit_paper_s<SEED>, results/digit_ppo/paper_s<SEED>). A run dir that already
# has checkpoints is resumed as it is (its newest checkpoint); an absent one is seeded from the
# snapshot first. The log goes to <RUN_DIR>.log (an older log is kept as <RUN_DIR>.log.<n>). Stop
# it with `pkill -TERM -f "digit_ppo.py --preset paper"`: it checkpoints and exits 143.
set -euo pipefail
cd "$(dirname "$0")/../.."  # the repository root
seed=${1:-1}; run=${2:-runs/digit_paper_s$seed}; snap=${3:-results/digit_ppo/paper_s$seed}
if pgrep -f "digit_ppo.py --preset paper --train.seed $seed " > /dev/null; then
  echo "a paper run with seed $seed is already running"; exit 1
fi
if ! ls "$run"/checkpoints/iter_*.pt > /dev/null 2>&1; then
  ck=$(ls "$snap"/iter_*.pt | sort | tail -n 1)
  mkdir -p "$run/checkpoints"
  for f in metrics.csv eval.csv config.json recipe.json config_history.jsonl; do cp "$snap/$f" "$run/"; done
  cp "$ck" "$ck.sha256" "$run/checkpoints/"
  echo "seeded $run from $ck"
fi
if [ -f "$run.log" ]; then n=1; while [ -f "$run.log.$n" ]; do n=$((n + 1)); done; mv "$run.log" "$run.log.$n"; fi
# the compiled TSID's QP solver the run used: its recipe's, or ProxQP for a run that predates the
# setting (tsid.compiled_qp, default eiquadprog since 2026-12-22), so that it resumes exactly
qp=$(python -c "import json, sys; print(json.load(open(sys.argv[1]))['train_env']['tsid'].get('compiled_qp', 'proxqp'))" \
  "$run/recipe.json")
OMP_NUM_THREADS=1 nohup nice -n 10 python recipes/digit_ppo.py --preset paper --train.seed "$seed" \
  --train.log.run-dir "$run" --train.log.no-progress --compiled-qp "$qp" --resume auto > "$run.log" 2>&1 &
echo "resuming $run (pid $!), log $run.log"
