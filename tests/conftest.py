"""Test-session environment, set before any test module imports mujoco or wandb."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen rendering tests; they skip if EGL is missing
os.environ.setdefault("WANDB_MODE", "offline")
