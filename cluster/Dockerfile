# CPU image of tsl-rl for the KubeRay RayJob (cluster/kuberay_rayjob.yaml names it tsl-rl:latest):
#   docker build -f cluster/Dockerfile -t tsl-rl:latest .
# The project at /app, installed as the README installs it: the CPU build of torch first (from
# PyTorch's CPU wheel index: an unpinned or PyPI torch pulls a multi-GB CUDA build), then the
# project with the Ray extra, which compiles the two low levels (gcc, g++).
FROM python:3.11-slim
RUN apt-get update && apt-get install -y --no-install-recommends gcc g++ && rm -rf /var/lib/apt/lists/*
ENV PIP_NO_CACHE_DIR=1 OMP_NUM_THREADS=1 WANDB_MODE=offline RAY_USAGE_STATS_ENABLED=0 MUJOCO_GL=egl
RUN pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu
WORKDIR /app
COPY pyproject.toml setup.py README.md ./
COPY tsl_rl ./tsl_rl
COPY envs ./envs
RUN pip install -e ".[ray]"
COPY recipes ./recipes
COPY cluster ./cluster
# runs go to the mounted volume (/shared/runs in the templates), not into the image
