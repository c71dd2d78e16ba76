#!/usr/bin/env bash
# Snapshot of a running Digit paper-preset run into the repository: metrics, evaluations, config
# history, curves and the best periodic evaluation's actor (actor only, 3.2 MB) when the run keeps
# one; with FULL=1 also the newest full checkpoint (19 MB, resumable elsewhere with resume.sh):
# [PRESET=paper2] [FULL=1] bash results/digit_ppo/snapshot.sh [RUN_DIR] [DEST]
# (defaults PRESET=paper, runs/digit_<PRESET>_s1 -> results/digit_ppo/<PRESET>_s1). The older
# snapshot's checkpoint is replaced. Metrics rows after the checkpoint are kept; a resume drops them.
set -euo pipefail
cd "$(dirname "$0")/../.."  # the repository root
preset=${PRESET:-paper}
run=${1:-runs/digit_${preset}_s1}; dest=${2:-results/digit_ppo/${preset}_s1}
ck=$(ls "$run"/checkpoints/iter_*.pt | sort | tail -n 1)
mkdir -p "$dest"
if [ "${FULL:-0}" = 1 ]; then
  rm -f "$dest"/iter_*.pt "$dest"/iter_*.pt.sha256
  cp "$ck" "$ck.sha256" "$dest/"
fi
for f in metrics.csv eval.csv config.json recipe.json config_history.jsonl; do cp "$run/$f" "$dest/"; done
for f in best_actor.pt best_actor.pt.sha256 best_actor.json; do if [ -f "$run/$f" ]; then cp "$run/$f" "$dest/"; fi; done
python recipes/plot_training.py --run-dir "$run" --out "$dest/curves.png"
echo "snapshot of $run at $(basename "$ck") -> $dest"
