# KubeRay RayJob: a Ray cluster (head + CPU workers) that runs one recipe and is torn down after.
#   kubectl apply -f cluster/kuberay_rayjob.yaml
# The image: cluster/Dockerfile (`docker build -f cluster/Dockerfile -t tsl-rl:latest .`, pushed where
# the cluster pulls from); the runs volume: cluster/pvc.yaml (`kubectl apply -f cluster/pvc.yaml` first).
apiVersion: ray.io/v1
kind: RayJob
metadata:
  name: tsl-rl-digit-default-s0
spec:
  # the main job, Digit's HL policy: 4 worker pods x 16 cores = 64 collector workers
  entrypoint: >-
    python recipes/digit_ppo.py --preset default --train.seed 0 --train.log.run-dir /shared/runs/digit-default-s0 --train.log.no-progress --resume auto
    --collector ray --ray-address auto --workers 64
  shutdownAfterJobFinishes: true
  # a failed or preempted job is retried up to 3 times (KubeRay >= 1.2); with --resume auto each
  # retry continues the run from its last checkpoint when /shared/runs is a persistent volume
  backoffLimit: 3
  ttlSecondsAfterFinished: 600
  runtimeEnvYAML: |
    working_dir: /app
    env_vars:
      WANDB_MODE: offline
      OMP_NUM_THREADS: "1"
      RAY_USAGE_STATS_ENABLED: "0"
  rayClusterSpec:
    rayVersion: "2.60.0"
    headGroupSpec:
      rayStartParams:
        # 0.0.0.0 inside the pod so that the head's Kubernetes service reaches it; the Jobs API has no
        # authentication: keep that service ClusterIP (no LoadBalancer / Ingress) and use
        # `kubectl port-forward svc/<cluster>-head-svc 8265` to submit and watch
        dashboard-host: "0.0.0.0"
      template:
        spec:
          containers:
            - name: ray-head
              image: tsl-rl:latest
              resources:
                limits: {cpu: "4", memory: 16Gi}
              volumeMounts:
                - {name: shared, mountPath: /shared}
          volumes:
            - name: shared
              persistentVolumeClaim: {claimName: tsl-rl-runs}
    workerGroupSpecs:
      - groupName: cpu-workers
        replicas: 4
        minReplicas: 1
        maxReplicas: 8
        rayStartParams: {}
        template:
          spec:
            containers:
              - name: ray-worker
                image: tsl-rl:latest
                resources:
                  limits: {cpu: "16", memory: 32Gi}
