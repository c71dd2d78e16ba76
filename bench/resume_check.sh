#!/usr/bin/env bash
# Does a resumed run stay bit-identical across code changes? Resumes the committed Rabbit slope_w1
# checkpoint (iteration 550) for one iteration under each given commit's code and compares the
# iteration-551 checkpoints (actor, critic, optimizer state, torch RNG: 90 tensors) with the first's.
#   bash bench/resume_check.sh REV [REV ...]        e.g. bash bench/resume_check.sh 82152ea HEAD
# Each commit runs from its own git worktree with PYTHONPATH pinned to it: with the editable
# install (pip install -e .) a worktree's recipes otherwise import this checkout's tsl_rl and envs.
# The compiled extensions are copied from this checkout (rebuild them first if _fastll.c or
# _fasttsid.cpp differ between the commits). About a minute per commit on one core.
set -euo pipefail
cd "$(dirname "$0")/.."  # the repository root
source bench/worktrees.sh  # $work, add_worktree
src=results/rabbit_slope/w1_s1; dirs=()
for rev in "$@"; do
  add_worktree "$rev" || continue
  run=$work/run_$sha
  mkdir -p "$run/checkpoints"
  cp $src/checkpoint_iter550.pt "$run/checkpoints/iter_000550_b7d42df8.pt"
  cp $src/checkpoint_iter550.pt.sha256 "$run/checkpoints/iter_000550_b7d42df8.pt.sha256"
  cp $src/{config.json,config_history.jsonl,metrics.csv,eval.csv,recipe.json} "$run/"
  (cd "$wt" && PYTHONPATH="$wt" OMP_NUM_THREADS=1 python recipes/rabbit_ppo.py slope_w1 --train.seed 1 \
     --train.iterations 551 --train.log.run-dir "$run" --train.log.no-progress --train.log.no-wandb --resume auto \
     > "$run.log" 2>&1) || { echo "$rev: the resume failed, see $run.log"; exit 1; }
  git worktree remove --force "$wt"
  dirs+=("$sha=$run")
done
python - "${dirs[@]}" <<'PY'
import glob, sys
import torch
def leaves(o, p=""):
    if isinstance(o, dict):
        for k, v in o.items():
            yield from leaves(v, f"{p}.{k}")
    elif isinstance(o, (list, tuple)):
        for i, v in enumerate(o):
            yield from leaves(v, f"{p}[{i}]")
    elif isinstance(o, torch.Tensor):
        yield p, o
def tensors(run):
    ck = torch.load(glob.glob(f"{run}/checkpoints/iter_000551_*.pt")[0], map_location="cpu", weights_only=True)
    return dict(leaves({k: ck[k] for k in ("actor", "critic", "optim", "torch_rng")}))
runs = [a.split("=", 1) for a in sys.argv[1:]]
ref_name, ref = runs[0][0], tensors(runs[0][1])
bad = 0
for name, run in runs[1:]:
    t = tensors(run)
    diff = sorted(k for k in ref.keys() | t.keys() if k not in t or k not in ref or not torch.equal(ref[k], t[k]))
    bad += bool(diff)
    print(f"{name} vs {ref_name}: {len(ref)} tensors, {len(diff)} differ {diff[:5]}")
sys.exit(1 if bad else 0)
PY
