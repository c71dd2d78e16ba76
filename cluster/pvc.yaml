# The runs volume of the KubeRay RayJob (cluster/kuberay_rayjob.yaml mounts it at /shared): metrics,
# checkpoints and W&B offline runs outlive the job's pods, so a retried job (backoffLimit) resumes
# with --resume auto. ReadWriteMany: the head (learner, checkpoints) and the workers share it.
#   kubectl apply -f cluster/pvc.yaml
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: tsl-rl-runs
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 100Gi
  # storageClassName: <an RWX class of your cluster, e.g. an NFS or CephFS provisioner>
