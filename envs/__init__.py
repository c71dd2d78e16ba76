"""Simulated worlds and their TorchRL EnvBase wrappers.

REGISTRY maps an env name to (env class, default config); `make_env(name, **overrides)` builds it.
"""

from envs.task_space import TaskSpaceConfig, TaskSpaceEnv

REGISTRY = {
    "rabbit": (TaskSpaceEnv, lambda **kw: TaskSpaceConfig.for_robot("rabbit", **kw)),
    "rabbit_real": (TaskSpaceEnv, lambda **kw: TaskSpaceConfig.for_robot("rabbit", variant="real", **kw)),
    "walker2d": (TaskSpaceEnv, lambda **kw: TaskSpaceConfig.for_robot("walker2d", **kw)),
}
ALL_ENVS = tuple(REGISTRY)


def make_config(name: str, **overrides):
    """Default config of registered env `name` with overrides (unknown keys raise)."""
    if name not in REGISTRY:
        raise ValueError(f"unknown env {name!r}; expected one of {list(REGISTRY)}")
    return REGISTRY[name][1](**overrides)


def make_env(name: str, device: str = "cpu", **overrides):
    """Build registered env `name`; overrides go to its config."""
    cls, _ = REGISTRY[name] if name in REGISTRY else (None, None)
    return (cls or TaskSpaceEnv)(make_config(name, **overrides), device=device)
