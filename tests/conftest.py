"""Test-session environment, set before any test module imports mujoco or wandb."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen rendering tests; they skip if EGL is missing
os.environ.setdefault("WANDB_MODE", "offline")
# Ray on loopback only; read when ray is imported, so set before any test module imports it
# (without the first, Ray 2.60 swaps 127.0.0.1 for the machine's external address)
for _k, _v in {"RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0", "RAY_AUTH_MODE": "disabled",
               "RAY_USAGE_STATS_ENABLED": "0"}.items():
    os.environ.setdefault(_k, _v)
