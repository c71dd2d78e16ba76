#!/usr/bin/env bash
# Snapshot a training run into the repository every few minutes while it runs, and once more when
# it stops, so that a machine lost mid-session costs at most one interval of training (a lost
# machine's working tree is recovered, its runs/ is not). Start it beside the run, in the background:
#   nohup bash scripts/snapshot_while_running.sh RUN_DIR results/<x> [MINUTES] > /dev/null 2>&1 &
# The run is the python process that names RUN_DIR (its --train.log.run-dir) or a folder above it (--runs-root);
# each snapshot is scripts/snapshot_run.sh's (FULL=0 leaves the full checkpoint out), every MINUTES
# (default 30). It exits once no such process is left, after the last snapshot.
set -euo pipefail
cd "$(dirname "$0")/.."  # the repository root
if [ $# -lt 2 ] || [ $# -gt 3 ]; then
  echo "usage: bash scripts/snapshot_while_running.sh RUN_DIR DEST [MINUTES] (got $# arguments)" >&2; exit 2
fi
run=$1; dest=$2; minutes=${3:-30}
if ! [[ $minutes =~ ^[1-9][0-9]*$ ]]; then echo "MINUTES must be a whole number of minutes >= 1, got '$minutes'" >&2; exit 2; fi
run=${run%/}
# a python process with RUN_DIR, or a folder above it (--runs-root), as a whole argument (or after
# "--flag="); a path inside RUN_DIR, such as an evaluation's checkpoint, does not count, nor does a shell
alive() {
  local words a
  while read -r -a words; do  # the pid, then the command's words (never glob-expanded)
    for a in "${words[@]:1}"; do
      a=${a#--*=}; a=${a%/}
      if [ -n "$a" ] && { [ "$a" = "$run" ] || [[ $run == "$a"/* ]]; }; then return 0; fi
    done
  done < <(pgrep -af '^[^ ]*python')
  return 1
}
if ! alive; then echo "no running process names $run: nothing to snapshot while it runs" >&2; exit 2; fi
while alive; do
  for _ in $(seq $((minutes * 6))); do alive || break; sleep 10; done
  if ls "$run"/checkpoints/iter_*.pt > /dev/null 2>&1; then
    bash scripts/snapshot_run.sh "$run" "$dest" || echo "snapshot of $run failed at $(date -u +%FT%TZ)" >&2
  fi
done
