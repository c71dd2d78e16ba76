"""What the recipes share, as library code instead of script imports.

`run_policy` rolls a checkpoint's actor out, deterministically (or with its exploration noise,
scaled), on the env it was trained on (its recipe's env overrides, then the caller's). tsl_rl
never imports envs (README.md, Layout), so the env comes from an injected factory, as in
`tsl_rl.train.train`: recipes pass `envs.EnvFactory`.
"""

from __future__ import annotations

import contextlib
import math
import numbers

import torch
from torchrl.envs import ExplorationType, set_exploration_type

from tsl_rl import checkpoint as ckpt_io
from tsl_rl.policy import PolicyConfig, parts
from tsl_rl.rollout import rollout
from tsl_rl.train import TrainingEnvFactory, load_actor


def env_kwargs(config: dict) -> dict:
    """An env config or overrides dict as a recipe stores it (JSON: tuples became lists) back as env
    keyword overrides: every list, nested ones too (speed_profile), a tuple again."""
    def tuples(v):
        return tuple(tuples(x) for x in v) if isinstance(v, list) else v
    return {k: tuples(v) for k, v in config.items()}


def training_env_overrides(checkpoint, ck: dict | None = None) -> dict:
    """The env overrides a checkpoint was trained with (e.g. the end-to-end baseline's PD gains),
    from its recipe (tsl_rl.checkpoint.checkpoint_recipe); {} when there is none."""
    return env_kwargs(ckpt_io.checkpoint_recipe(checkpoint, ck).get("env_overrides", {}))


def run_policy(checkpoint, robot: str, worlds: int, seed: int, *, env_factory, on_step=None,
               stop_when_all_fell: bool = False, std_scale: float | None = None, **env_overrides):
    """Deterministic rollout of a checkpoint's actor for one episode (worlds not reset on a fall);
    with std_scale > 0, stochastic instead: actions drawn as in training collection, from the
    actor's std times std_scale (1: the training noise), torch's generator seeded with `seed`.

    env_factory(robot, num_worlds=..., **overrides) -> a callable that builds the base env
    (`envs.EnvFactory`); the training transforms for the checkpoint's policy go on top
    (tsl_rl.train.TrainingEnvFactory). robot "" is the env the checkpoint was trained on; a
    mismatch is an error (tsl_rl.checkpoint.resolve_env). The env gets the overrides the checkpoint
    was trained with (training_env_overrides), then env_overrides (speed_profile, low_level, fl
    gains, slope ...); on_step(env) -> callable, if given, builds rollout's on_step hook from the
    base env. stop_when_all_fell: end the rollout once every world has fallen (logs then shorter
    than the episode). Returns (logs from tsl_rl.rollout.rollout, the base env, the checkpoint dict).
    """
    if std_scale is not None and not (isinstance(std_scale, numbers.Real) and not isinstance(std_scale, bool)
                                      and math.isfinite(std_scale) and std_scale > 0):
        raise ValueError(f"std_scale must be a finite number > 0 (or None: deterministic), got {std_scale!r}")
    ck = ckpt_io.load(checkpoint)
    robot = ckpt_io.resolve_env(checkpoint, robot, ck)
    pcfg = PolicyConfig(**ck["config"]["policy"])
    overrides = merge_overrides(training_env_overrides(checkpoint, ck), env_overrides)
    env = TrainingEnvFactory(env_factory(robot, num_worlds=worlds, **overrides), pcfg)()
    actor, _ = load_actor(str(checkpoint), env.observation_spec["observation"].shape[-1], env.base_env.action_spec)
    exploration = ExplorationType.DETERMINISTIC
    if std_scale is not None:
        log_std = parts(actor).head[2].state_independent_scale  # a buffer, or a Parameter if learned
        with torch.no_grad():
            log_std.add_(math.log(std_scale))  # scale_mapping "exp": std = exp(buffer)
        exploration = ExplorationType.RANDOM
    # a stochastic rollout draws from its own seeded generator; the caller's is left as it was
    with torch.random.fork_rng() if std_scale is not None else contextlib.nullcontext(), \
            set_exploration_type(exploration):
        if std_scale is not None:
            torch.manual_seed(seed)
        logs = rollout(env, actor, env.base_env.cfg.episode.episode_steps, seed=seed, stop_on_done=False,
                       on_step=on_step(env.base_env) if on_step is not None else None,
                       stop_when_all_fell=stop_when_all_fell)
    return logs, env.base_env, ck


def merge_overrides(trained: dict, given: dict) -> dict:
    """A checkpoint's training env overrides updated by a caller's: a sub-config given on both
    sides (e.g. trained {"tsid": {"w_height": 10}}, given {"tsid": {"compiled_qp": "proxqp"}}) is
    merged key by key, so that the caller's entry does not drop the trained ones."""
    out = dict(trained)
    for k, v in given.items():
        out[k] = {**out[k], **v} if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def preset_argv(argv, names) -> list[str]:
    """One preset convention for every training recipe: `--preset NAME` (or `--preset=NAME`) and
    the positional `NAME` mean the same; returns argv with the preset first and positional (tyro's
    subcommand form). An unknown name is an error naming the choices."""
    argv = list(argv)
    for i, a in enumerate(argv):
        if a == "--preset" or a.startswith("--preset="):
            name = a.split("=", 1)[1] if "=" in a else (argv[i + 1] if i + 1 < len(argv) else "")
            del argv[i:i + (1 if "=" in a else 2)]
            if name not in names:
                raise SystemExit(f"unknown preset {name!r}; expected one of {sorted(names)}")
            return [name, *argv]
    return argv
