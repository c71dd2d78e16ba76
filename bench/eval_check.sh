#!/usr/bin/env bash
# Do committed checkpoints evaluate the same under other code? Evaluates each committed checkpoint
# below (deterministic SWEEP, seed 900001) under each given commit's code and compares the output
# CSVs and summaries with the first commit's, byte for byte (summaries without their paths, on the
# keys both commits write).
#   bash bench/eval_check.sh REV [REV ...]        e.g. bash bench/eval_check.sh 85820a1 HEAD
# As bench/resume_check.sh: one git worktree per commit, PYTHONPATH pinned to it, this checkout's
# compiled extensions and checkpoints. The task-space checkpoints go through
# recipes/evaluate_policy.py; the end-to-end ones through tsl_rl.experiment.run_policy (every
# logged array compared), since evaluate_policy.py took end-to-end checkpoints only from dbc7374.
set -euo pipefail
cd "$(dirname "$0")/.."  # the repository root
source bench/worktrees.sh  # $work, add_worktree
root=$(pwd); outs=()
TASK_SPACE="rabbit_ppo/checkpoint_iter525.pt:2 walker2d_ppo/checkpoint_iter795.pt:2 rabbit_slope/w1_s1/checkpoint_iter550.pt:2 digit_ppo/actor_iter475.pt:1"
E2E="fig_sample_efficiency/rabbit_end_to_end_s0_iter250.pt:2 digit_e2e/actor_iter495.pt:1"
for rev in "$@"; do
  add_worktree "$rev" || continue
  out=$work/out_$sha
  mkdir -p "$out"
  export PYTHONPATH="$wt" OMP_NUM_THREADS=1 WANDB_MODE=offline
  for spec in $TASK_SPACE; do
    ck=${spec%%:*}; worlds=${spec##*:}; name=$(echo "${ck%.pt}" | tr / _)
    (cd "$wt" && python recipes/evaluate_policy.py --checkpoint "$root/results/$ck" --worlds "$worlds" --seed 900001 \
       --out "$out" --name "$name" > "$out/$name.log" 2>&1) || { echo "$rev: $ck failed, see $out/$name.log"; exit 1; }
  done
  (cd "$wt" && python - "$root" "$out" $E2E <<'PY'
import sys
import numpy as np
import envs
from tsl_rl.experiment import run_policy
# run_policy's env_factory: the base env's (envs.EnvFactory) from 2026-12-22, the training env's before
factory = getattr(envs, "EnvFactory", None) or envs.TrainingEnvFactory
root, out = sys.argv[1], sys.argv[2]
for spec in sys.argv[3:]:
    ck, worlds = spec.rsplit(":", 1)
    logs, _, _ = run_policy(f"{root}/results/{ck}", "", int(worlds), 900_001, env_factory=factory)
    np.savez(f"{out}/{ck[:-3].replace('/', '_')}.npz",
             **{k.replace("/", "_"): np.asarray(v) for k, v in logs.items() if isinstance(v, np.ndarray)})
PY
  ) || { echo "$rev: an end-to-end rollout failed"; exit 1; }
  unset PYTHONPATH
  git worktree remove --force "$wt"
  outs+=("$sha=$out")
done
python - "${outs[@]}" <<'PY'
import json, pathlib, sys
import numpy as np
outs = [a.split("=", 1) for a in sys.argv[1:]]
ref_name, ref = outs[0][0], pathlib.Path(outs[0][1])
bad = 0
for name, d in outs[1:]:
    d = pathlib.Path(d)
    for name_ in sorted({p.name for p in ref.iterdir()} | {p.name for p in d.iterdir()}):
        f, g, note = ref / name_, d / name_, ""
        if f.suffix in (".log", ".png"):
            continue
        if not (f.exists() and g.exists()):
            same = False
        elif f.suffix == ".npz":
            a, b = np.load(f), np.load(g)
            same = set(a.files) == set(b.files) and all(np.array_equal(a[k], b[k], equal_nan=True) for k in a.files)
        elif f.name.endswith("_summary.json"):  # the keys both commits write (a new one is listed, not a difference)
            a, b = json.loads(f.read_text()), json.loads(g.read_text())
            common = (a.keys() & b.keys()) - {"checkpoint"}
            same = all(json.dumps(a[k]) == json.dumps(b[k]) for k in common)  # NaN equal to NaN
            if a.keys() != b.keys():
                note = f" (keys only in one: {sorted(a.keys() ^ b.keys())})"
        else:
            same = f.read_bytes() == g.read_bytes()
        bad += not same
        print(f"{name} vs {ref_name}: {f.name} {'equal' if same else 'DIFFERS'}{note}")
sys.exit(1 if bad else 0)
PY
