#!/usr/bin/env bash
# Snapshot of a running Digit paper-preset run into the repository (small files and the newest
# full checkpoint, resumable): bash results/digit_ppo/snapshot.sh [RUN_DIR] [DEST]
# (defaults runs/digit_paper_s1 -> results/digit_ppo/paper_s1). The older snapshot's checkpoint
# is replaced. Metrics rows after the checkpoint are kept; a resume drops them.
set -euo pipefail
cd "$(dirname "$0")/../.."  # the repository root
run=${1:-runs/digit_paper_s1}; dest=${2:-results/digit_ppo/paper_s1}
ck=$(ls "$run"/checkpoints/iter_*.pt | sort | tail -n 1)
mkdir -p "$dest"
rm -f "$dest"/iter_*.pt "$dest"/iter_*.pt.sha256
cp "$ck" "$ck.sha256" "$dest/"
for f in metrics.csv eval.csv config.json recipe.json config_history.jsonl; do cp "$run/$f" "$dest/"; done
python recipes/plot_training.py --run-dir "$run" --out "$dest/curves.png"
echo "snapshot of $run at $(basename "$ck") -> $dest"
