#!/bin/bash
# After the Digit end-to-end run: curves, slim actor, RL comparison, sample-efficiency figure, results doc.
set -euo pipefail
cd "$(dirname "$0")/../.."  # the repository root
export OMP_NUM_THREADS=1 MUJOCO_GL=egl WANDB_MODE=offline
LAST=$(ls runs/digit_e2e/checkpoints/iter_*.pt | sed 's/.*iter_0*//; s/\.pt//' | sort -n | tail -1)
echo "last checkpoint: $LAST"
# rows up to the last checkpoint only (a resume drops later rows)
rm -rf runs/digit_e2e_csv && mkdir -p runs/digit_e2e_csv/digit_e2e
python - "$LAST" <<'PY'
import csv, sys, shutil
last = int(sys.argv[1]); src = "runs/digit_e2e"; dst = "runs/digit_e2e_csv/digit_e2e"
for name in ("metrics.csv", "eval.csv"):
    rows = list(csv.reader(open(f"{src}/{name}")))
    i = rows[0].index("iteration")
    with open(f"{dst}/{name}", "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n"); w.writerow(rows[0])
        w.writerows(r for r in rows[1:] if int(float(r[i])) <= last)
for name in ("config.json", "recipe.json"):
    shutil.copy(f"{src}/{name}", f"{dst}/{name}")
PY
python recipes/plot_training.py --run-dir runs/digit_e2e_csv/digit_e2e --out results/digit_e2e
# the run's launch script is committed as scripts/digit_e2e/digit_e2e_train.sh
python -m tsl_rl.checkpoint "runs/digit_e2e/checkpoints/iter_$(printf %06d "$LAST").pt" --out "results/digit_e2e/actor_iter$LAST.pt"
sha256sum runs/digit_e2e/checkpoints/iter_$(printf %06d $LAST).pt
python recipes/fig_rl_comparison.py --robot digit --hl-checkpoints results/digit_ppo/actor_iter495.pt \
  --e2e-checkpoints results/digit_e2e/actor_iter$LAST.pt
bash scripts/fig_sample_efficiency/digit_plot.sh
python recipes/make_results_doc.py
