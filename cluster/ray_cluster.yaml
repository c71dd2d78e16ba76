# Ray cluster launcher (head + CPU workers). Fill in your provider; this one is for a fixed set
# of machines reachable over SSH ("local" provider):
#   ray up cluster/ray_cluster.yaml
#   python -m cluster.submit sweep --address http://<head_ip>:8265 --recipe recipes/rabbit_ppo.py \
#       --presets default --seeds 0 1 2 --name rabbit --output-root /shared/runs
#   ray down cluster/ray_cluster.yaml
cluster_name: tsl-rl
max_workers: 4
provider:
  type: local
  head_ip: 10.0.0.1
  worker_ips: [10.0.0.2, 10.0.0.3, 10.0.0.4, 10.0.0.5]
auth:
  ssh_user: ubuntu
available_node_types:
  head:
    resources: {}
    node_config: {}
    min_workers: 0
  cpu_worker:
    resources: {}
    node_config: {}
    min_workers: 4
    max_workers: 4
head_node_type: head
file_mounts:
  /home/ubuntu/tsl-rl: .
setup_commands:
  - cd /home/ubuntu/tsl-rl && pip install torch==2.13.0 && pip install -e ".[ray]"
head_start_ray_commands:
  - ray stop
  # the dashboard and its Jobs API have no authentication: listen on loopback only and reach them
  # through `ray dashboard cluster/ray_cluster.yaml` (an SSH tunnel to localhost:8265)
  - ray start --head --port=6379 --dashboard-host=127.0.0.1 --autoscaling-config=~/ray_bootstrap_config.yaml
worker_start_ray_commands:
  - ray stop
  - ray start --address=$RAY_HEAD_IP:6379
