#!/usr/bin/env bash
# Continue a Digit paper-preset run from its committed snapshot (snapshot.sh's inverse), in the
# background: [PRESET=paper2] bash scripts/digit_ppo/resume.sh [SEED] [RUN_DIR] [SNAPSHOT]
# (defaults PRESET=paper, seed 1, runs/digit_<PRESET>_s<SEED>, results/digit_ppo/<PRESET>_s<SEED>).
# A run dir that already has checkpoints is resumed as it is (its newest checkpoint); an absent
# one is seeded from the snapshot first. It also starts seed SEED's run from scratch when neither
# exists. The log goes to <RUN_DIR>.log (an older log is kept as <RUN_DIR>.log.<n>). Stop it with
# `pkill -TERM -f "digit_ppo.py --preset <PRESET> --train.seed <SEED> "`: it checkpoints and exits 143.
set -euo pipefail
cd "$(dirname "$0")/../.."  # the repository root
preset=${PRESET:-paper}
seed=${1:-1}; run=${2:-runs/digit_${preset}_s$seed}; snap=${3:-results/digit_ppo/${preset}_s$seed}
if pgrep -f "digit_ppo.py --preset $preset --train.seed $seed " > /dev/null; then
  echo "a $preset run with seed $seed is already running"; exit 1
fi
source scripts/snapshot_paths.sh
if compgen -G "$snap/iter_*.pt" > /dev/null || compgen -G "$(checkpoint_dir_of "$snap")/iter_*.pt" > /dev/null; then
  bash scripts/restore_run.sh "$snap" "$run"
fi
if [ -f "$run.log" ]; then n=1; while [ -f "$run.log.$n" ]; do n=$((n + 1)); done; mv "$run.log" "$run.log.$n"; fi
# the compiled TSID's QP solver the run used: its recipe's --compiled-qp as given ("" = the
# default, passed as nothing), or ProxQP for a run that predates the setting (tsid.compiled_qp,
# default eiquadprog since 2026-12-22), so that it resumes exactly; a new run takes the default
qp=""
if [ -f "$run/recipe.json" ]; then
  qp=$(python -c "import json, sys; print(json.load(open(sys.argv[1])).get('recipe', {}).get('compiled_qp', 'proxqp'))" \
    "$run/recipe.json")
fi
OMP_NUM_THREADS=1 nohup nice -n 10 python recipes/digit_ppo.py --preset "$preset" --train.seed "$seed" \
  --train.log.run-dir "$run" --train.log.no-progress ${qp:+--compiled-qp "$qp"} --resume auto > "$run.log" 2>&1 &
echo "running $run (pid $!), log $run.log"
