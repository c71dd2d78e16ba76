#!/usr/bin/env bash
# Ray on a Slurm allocation: head on the first node, one worker per other node, then one recipe
# run against it (its Ray collector joins the cluster at $RAY_ADDRESS).
#
#   sbatch cluster/slurm_ray.sbatch            # from the repo root on a shared file system
#
#SBATCH --job-name=tsl-rl
#SBATCH --nodes=3
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=32
#SBATCH --time=08:00:00
#SBATCH --output=slurm-%x-%j.out  # in the submit dir, which exists
# preemption and the time limit: SIGTERM to this batch shell 5 min before the end (forwarded to
# the trainer, which checkpoints its iteration and exits 143), then the job requeues itself and
# the requeued job continues the run (--resume auto)
#SBATCH --signal=B:TERM@300
#SBATCH --requeue
set -euo pipefail
export RAY_USAGE_STATS_ENABLED=0 WANDB_MODE=offline OMP_NUM_THREADS=1
nodes=($(scontrol show hostnames "$SLURM_JOB_NODELIST"))
head=${nodes[0]}
head_ip=$(srun --nodes=1 --ntasks=1 -w "$head" hostname --ip-address | awk '{print $1}')
port=6379
srun --nodes=1 --ntasks=1 -w "$head" \
  ray start --head --node-ip-address="$head_ip" --port=$port --num-cpus="$SLURM_CPUS_PER_TASK" --block &
sleep 20
for node in "${nodes[@]:1}"; do
  srun --nodes=1 --ntasks=1 -w "$node" \
    ray start --address="$head_ip:$port" --num-cpus="$SLURM_CPUS_PER_TASK" --block &
done
sleep 20
export RAY_ADDRESS="$head_ip:$port"
mkdir -p /shared/runs
# the main job, Digit's HL policy (recipes/digit_ppo.py); the learner stays on the head, one
# collector worker per worker-node core (each a batched env of the preset's worlds)
python recipes/digit_ppo.py --preset default --train.seed 0 --train.log.run-dir /shared/runs/digit-default-s0 --train.log.no-progress --resume auto \
  --collector ray --ray-address "$RAY_ADDRESS" --workers $(( SLURM_CPUS_PER_TASK * (${#nodes[@]} - 1) )) &
trainer=$!
trap 'kill -TERM "$trainer" 2>/dev/null' TERM
status=0
wait "$trainer" || status=$?
if [ "$status" -gt 128 ] && kill -0 "$trainer" 2>/dev/null; then  # wait returned on the trap: wait again
  status=0
  wait "$trainer" || status=$?
fi
ray stop
if [ "$status" -eq 143 ]; then  # checkpointed on SIGTERM: queue the job again, it resumes the run
  scontrol requeue "$SLURM_JOB_ID"
fi
exit "$status"
