#!/usr/bin/env bash
# Snapshot of a training run into the repository, so that it outlives the machine (its
# successor may start from a fresh checkout without runs/): metrics, evaluations, config and its history,
# curves and the best periodic evaluation's actor when the run keeps one go to DEST (under
# results/); the newest full checkpoint (Adam state included: resumable with restore_run.sh, then
# the run's recipe with --resume auto; FULL=0 leaves it out) goes to the same path under
# snapshots/ instead (results/<x> -> snapshots/<x>), which holds the resume state of unfinished
# runs only. The older snapshot's checkpoint is replaced.
#   [FULL=0] bash scripts/snapshot_run.sh RUN_DIR DEST
# Metrics rows after the checkpoint are kept; a resume from it drops and redoes them exactly.
set -euo pipefail
cd "$(dirname "$0")/.."  # the repository root
if [ $# -ne 2 ]; then echo "usage: [FULL=0] bash scripts/snapshot_run.sh RUN_DIR DEST (got $# arguments)" >&2; exit 2; fi
run=$1; dest=$2
if ! ls "$run"/checkpoints/iter_*.pt > /dev/null 2>&1; then echo "$run holds no checkpoints/iter_*.pt" >&2; exit 2; fi
ck=$(ls "$run"/checkpoints/iter_*.pt | sort | tail -n 1)
source scripts/snapshot_paths.sh
ckdir=$(checkpoint_dir_of "$dest")  # results/a/b -> snapshots/a/b (a DEST outside results/ keeps its own)
mkdir -p "$dest"
if [ "${FULL:-1}" = 1 ]; then
  mkdir -p "$ckdir"
  rm -f "$dest"/iter_*.pt "$dest"/iter_*.pt.sha256 "$ckdir"/iter_*.pt "$ckdir"/iter_*.pt.sha256
  cp "$ck" "$ck.sha256" "$ckdir/"
fi
for f in metrics.csv eval.csv config.json recipe.json config_history.jsonl e2e_setting.txt; do
  if [ -f "$run/$f" ]; then cp "$run/$f" "$dest/"; fi
done
for f in best_actor.pt best_actor.pt.sha256 best_actor.json; do if [ -f "$run/$f" ]; then cp "$run/$f" "$dest/"; fi; done
python recipes/plot_training.py --run-dir "$run" --out "$dest/curves.png"
echo "snapshot of $run at $(basename "$ck") -> $dest (checkpoint: $ckdir)"
