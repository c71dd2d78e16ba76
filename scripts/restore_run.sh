#!/usr/bin/env bash
# Seed a run dir from a committed snapshot (snapshot_run.sh's inverse) when it holds no checkpoint;
# the run's own recipe command with --resume auto then continues it exactly from the snapshot's
# checkpoint (under snapshots/, the SNAPSHOT path's twin there, or in SNAPSHOT itself for a
# snapshot written before 34275ad). A run dir that has checkpoints is left as it is.
#   bash scripts/restore_run.sh SNAPSHOT RUN_DIR
set -euo pipefail
cd "$(dirname "$0")/.."  # the repository root
if [ $# -ne 2 ]; then echo "usage: bash scripts/restore_run.sh SNAPSHOT RUN_DIR (got $# arguments)" >&2; exit 2; fi
snap=$1; run=$2
if ls "$run"/checkpoints/iter_*.pt > /dev/null 2>&1; then echo "$run already holds checkpoints: left as it is"; exit 0; fi
source scripts/snapshot_paths.sh
ckdir=$(checkpoint_dir_of "$snap")
if ! ls "$ckdir"/iter_*.pt > /dev/null 2>&1; then ckdir=$snap; fi  # a snapshot from before 34275ad
if ! ls "$ckdir"/iter_*.pt > /dev/null 2>&1; then
  echo "neither $(checkpoint_dir_of "$snap") nor $snap holds an iter_*.pt checkpoint to restore" >&2; exit 2
fi
ck=$(ls "$ckdir"/iter_*.pt | sort | tail -n 1)
mkdir -p "$run/checkpoints"
for f in metrics.csv eval.csv config.json recipe.json config_history.jsonl best_actor.pt best_actor.pt.sha256 best_actor.json e2e_setting.txt; do
  if [ -f "$snap/$f" ]; then cp "$snap/$f" "$run/"; fi
done
cp "$ck" "$ck.sha256" "$run/checkpoints/"
echo "seeded $run from $ck"
