#!/usr/bin/env bash
# Snapshot of a running Digit paper-preset run into the repository (scripts/snapshot_run.sh):
# metrics, evaluations, config history, curves, the best periodic evaluation's actor (3.2 MB), and
# the newest full checkpoint (19 MB) to snapshots/digit_ppo/<PRESET>_s1 (resumable elsewhere with
# resume.sh; FULL=0 leaves it out):
# [PRESET=paper3] [FULL=0] bash scripts/digit_ppo/snapshot.sh [RUN_DIR] [DEST]
# (defaults PRESET=paper, runs/digit_<PRESET>_s1 -> results/digit_ppo/<PRESET>_s1).
set -euo pipefail
cd "$(dirname "$0")/../.."  # the repository root
preset=${PRESET:-paper}
bash scripts/snapshot_run.sh "${1:-runs/digit_${preset}_s1}" "${2:-results/digit_ppo/${preset}_s1}"
