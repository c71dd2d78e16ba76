#!/usr/bin/env bash
# Does a resumed run stay bit-identical across code changes? Under the first commit's code, trains
# a recipe for FIXTURE_ITER iterations (a checkpoint every iteration); then, under each given
# commit's code, resumes that checkpoint for one iteration and compares the resulting checkpoints
# (actor, critic, optimizer state, torch RNG: every tensor) and metrics rows with the first's.
#   bash bench/resume_check.sh REV [REV ...]        e.g. bash bench/resume_check.sh 82152ea HEAD
#   RECIPE="digit_ppo.py --preset paper --train.seed 1" bash bench/resume_check.sh 85820a1 HEAD
# RECIPE (default "rabbit_ppo.py slope_w1 --train.seed 1": the Rabbit slope preset) is a recipe
# and its flags; FIXTURE_ITER (default 2) the iteration resumed from. Each commit runs from its own
# git worktree with PYTHONPATH pinned to it: with the editable install (pip install -e .) a
# worktree's recipes otherwise import this checkout's tsl_rl and envs. The compiled extensions are
# copied from this checkout, except that a commit whose _fastll.c differs gets its own build
# (bench/worktrees.sh); a differing _fasttsid.cpp is reported, and runs this checkout's build.
# Rabbit: about a minute per commit on one core; Digit's paper preset: about 3 minutes.
set -euo pipefail
cd "$(dirname "$0")/.."  # the repository root
source bench/worktrees.sh  # $work, add_worktree
recipe=${RECIPE:-"rabbit_ppo.py slope_w1 --train.seed 1"}; k=${FIXTURE_ITER:-2}; next=$((k + 1))
read -r -a args <<< "$recipe"
common=(--train.log.no-progress --train.log.no-wandb --train.log.checkpoint-every 1)
fixture=$work/fixture; dirs=()
for rev in "$@"; do
  add_worktree "$rev" || continue
  if [ ! -d "$fixture" ]; then  # the first commit trains the fixture
    (cd "$wt" && PYTHONPATH="$wt" OMP_NUM_THREADS=1 python "recipes/${args[0]}" "${args[@]:1}" --train.iterations "$k" \
       --train.log.run-dir "$fixture" "${common[@]}" > "$fixture.log" 2>&1) \
      || { echo "$rev: the fixture run failed, see $fixture.log"; exit 1; }
  fi
  run=$work/run_$sha
  mkdir -p "$run/checkpoints"
  cp "$fixture"/checkpoints/iter_$(printf %06d "$k")_* "$run/checkpoints/"
  for f in config.json config_history.jsonl metrics.csv eval.csv recipe.json; do
    [ -f "$fixture/$f" ] && cp "$fixture/$f" "$run/"
  done
  (cd "$wt" && PYTHONPATH="$wt" OMP_NUM_THREADS=1 python "recipes/${args[0]}" "${args[@]:1}" --train.iterations "$next" \
     --train.log.run-dir "$run" "${common[@]}" --resume auto > "$run.log" 2>&1) \
    || { echo "$rev: the resume failed, see $run.log"; exit 1; }
  git worktree remove --force "$wt"
  dirs+=("$sha=$run")
done
python - "$next" "${dirs[@]}" <<'PY'
import csv, glob, sys
import torch
TIMING = {"time_collect_s", "time_learn_s", "samples_per_s", "wall_s", "learner_share"}
def leaves(o, p=""):
    if isinstance(o, dict):
        for k, v in o.items():
            yield from leaves(v, f"{p}.{k}")
    elif isinstance(o, (list, tuple)):
        for i, v in enumerate(o):
            yield from leaves(v, f"{p}[{i}]")
    elif isinstance(o, torch.Tensor):
        yield p, o
def tensors(run, it):
    ck = torch.load(glob.glob(f"{run}/checkpoints/iter_{it:06d}_*.pt")[0], map_location="cpu", weights_only=True)
    return dict(leaves({k: ck[k] for k in ("actor", "critic", "optim", "torch_rng")}))
def row(run, it):
    r = [r for r in csv.DictReader(open(f"{run}/metrics.csv")) if int(r["iteration"]) == it][-1]
    return {k: v for k, v in r.items() if k not in TIMING}
it = int(sys.argv[1])
runs = [a.split("=", 1) for a in sys.argv[2:]]
ref_name, ref, ref_row = runs[0][0], tensors(runs[0][1], it), row(runs[0][1], it)
bad = 0
for name, run in runs[1:]:
    t, r = tensors(run, it), row(run, it)
    diff = sorted(k for k in ref.keys() | t.keys() if k not in t or k not in ref or not torch.equal(ref[k], t[k]))
    cols = sorted(k for k in ref_row.keys() | r.keys() if ref_row.get(k) != r.get(k))
    bad += bool(diff or cols)
    print(f"{name} vs {ref_name}, iteration {it}: {len(ref)} tensors, {len(diff)} differ {diff[:5]}; "
          f"{len(ref_row)} metrics columns, {len(cols)} differ {cols[:5]}")
sys.exit(1 if bad else 0)
PY
