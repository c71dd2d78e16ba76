"""Checkpoint files: atomic, checksummed, and a resume that skips a damaged newest file.

`save(path, obj)` writes `<path>.sha256` (hex digest of the bytes) and then `path`, each
atomically and fsynced: a process killed at any instant leaves either no new checkpoint or a
complete one whose digest is already on disk. `load(path)` raises CheckpointError naming the file
when the bytes do not match their digest or do not unpickle. Files without a digest (e.g. older or
hand-copied checkpoints) are loaded unverified.
"""

import hashlib
import io
import json
import os
import pickle
import warnings
from pathlib import Path

import torch

from tsl_rl.io import atomic_write_bytes, atomic_write_text


class CheckpointError(RuntimeError):
    """A checkpoint file is missing, corrupt or truncated (the message names the file)."""


def digest_path(path) -> Path:
    """The digest file beside checkpoint `path`."""
    path = Path(path)
    return path.with_name(path.name + ".sha256")


def save(path, obj) -> str:
    """Atomically write `obj` (torch.save) and its sha256; returns the hex digest."""
    buf = io.BytesIO()
    torch.save(obj, buf)
    data = buf.getvalue()
    digest = hashlib.sha256(data).hexdigest()
    atomic_write_text(digest_path(path), digest + "\n")
    atomic_write_bytes(path, data)
    return digest


def load(path) -> dict:
    """Load a checkpoint, verifying its digest when one exists."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} does not exist")
    data = path.read_bytes()
    dp = digest_path(path)
    if dp.is_file():
        expected = dp.read_text().strip()
        actual = hashlib.sha256(data).hexdigest()
        if actual != expected:
            raise CheckpointError(f"checkpoint {path} is corrupt or truncated: sha256 {actual[:12]}... "
                                  f"!= {expected[:12]}... in {dp.name} ({len(data)} bytes)")
    # weights_only: only tensors, containers and plain types are unpickled, so a checkpoint cannot
    # run code when it is loaded (its .sha256 is written by whoever wrote the file: no protection)
    try:
        return torch.load(io.BytesIO(data), weights_only=True, map_location="cpu")  # a GPU learner's too
    except pickle.UnpicklingError as e:
        raise CheckpointError(f"checkpoint {path} holds objects other than tensors, containers and plain types; "
                              f"it is refused unloaded, since unpickling it could run code ({e})") from e
    except (RuntimeError, EOFError, OSError, ValueError, TypeError, KeyError) as e:
        raise CheckpointError(f"checkpoint {path} cannot be read ({type(e).__name__}: {e})") from e


def checkpoint_recipe(path, ck: dict | None = None) -> dict:
    """The recipe a checkpoint was trained with (robot, env, env overrides, env configs): the
    checkpoint's own "recipe" entry (runs since run ids), else the recipe.json of its run:
    <stem>.recipe.json beside a committed checkpoint, recipe.json in its folder, or
    <run>/recipe.json for <run>/checkpoints/iter_*.pt. {} when there is none. ck: the loaded
    checkpoint (read from path when None)."""
    if ck is None and Path(path).is_file():
        ck = load(path)
    if ck is not None and isinstance(ck.get("recipe"), dict):
        return ck["recipe"]
    found = recipe_beside(path)
    return json.loads(found.read_text()) if found is not None else {}


def trained_env(path, ck: dict | None = None) -> str | None:
    """The registered env name a checkpoint was trained on ("rabbit", "digit", "digit_e2e" ...),
    or None when its recipe does not say (older Gym runs)."""
    r = checkpoint_recipe(path, ck)
    return r.get("env") or r.get("robot")


def resolve_env(path, requested: str = "", ck: dict | None = None) -> str:
    """The env to run checkpoint `path` in: `requested` if given and consistent with the
    checkpoint's recipe, else the checkpoint's own. A mismatch (e.g. a Digit actor asked to run in
    Rabbit: both have 9-d observations and 4-d actions, so it would load and give plausible
    numbers) is a ValueError naming both."""
    own = trained_env(path, ck)
    if requested and own and requested != own:
        raise ValueError(f"checkpoint {path} was trained on env {own!r}, not {requested!r}: pass --robot {own} "
                         f"(or omit --robot to use the checkpoint's)")
    if not requested and not own:
        raise ValueError(f"checkpoint {path} does not record its env (no recipe in it or beside it): pass --robot")
    return requested or own


def recipe_beside(path) -> Path | None:
    """The recipe.json file of checkpoint `path`: its <stem>.recipe.json sidecar, recipe.json in its
    folder (a results folder) or in its run folder (<run>/checkpoints/<file>); None if none."""
    path = Path(path)
    for p in (path.with_suffix(".recipe.json"), path.parent / "recipe.json", path.parent.parent / "recipe.json"):
        if p.is_file():
            return p
    return None


ACTOR_ONLY_KEYS = ("iteration", "frames", "wall_s", "actor", "config", "recipe", "run_id", "tsl_rl_version")


def actor_only(ck: dict, note: str) -> dict:
    """The evaluable part of training checkpoint dict `ck` (ACTOR_ONLY_KEYS it has: no critic,
    optimizer or RNG, so not resumable) with `note` saying where it comes from."""
    return {**{k: ck[k] for k in ACTOR_ONLY_KEYS if k in ck}, "note": f"actor only (no critic / optimizer: not "
                                                                       f"resumable); {note}"}


def save_actor_only(src, dst) -> str:
    """A small, evaluable copy of training checkpoint `src` at `dst`: iteration, frames, wall time,
    actor weights, config, recipe (robot, env and its overrides), run id and project version (no
    critic, optimizer or RNG: it cannot resume training), with a note naming the full
    checkpoint's sha256; the run's recipe.json (recipe_beside) is copied to <dst stem>.recipe.json
    unless dst's folder already has one (tools that read the file rather than the checkpoint). dst
    may be src: the file is then slimmed in place (written atomically). Returns dst's digest."""
    src, dst = Path(src), Path(dst)
    ck = load(src)
    missing = [k for k in ("iteration", "frames", "actor", "config") if k not in ck]
    if missing:
        raise CheckpointError(f"checkpoint {src} lacks {missing}: not a training checkpoint")
    recipe = recipe_beside(src)
    if recipe is None:
        raise CheckpointError(f"no recipe.json in the run folder {src.parent.parent}, in {src.parent} or as "
                              f"{src.with_suffix('.recipe.json').name} for {src}")
    if "critic" not in ck and "note" in ck:
        raise CheckpointError(f"checkpoint {src} is already actor-only ({ck['note']})")
    full = hashlib.sha256(src.read_bytes()).hexdigest()
    slim = actor_only(ck, f"full checkpoint sha256 {full}")
    slim.setdefault("recipe", json.loads(recipe.read_text()))  # self-describing without the sidecar too
    if recipe_beside(dst) is None:
        atomic_write_text(dst.with_suffix(".recipe.json"), recipe.read_text())
    return save(dst, slim)


DAMAGED_SUFFIX = ".damaged"


def load_latest_good(folder, pattern: str = "iter_*.pt", set_aside: bool = False) -> tuple[Path, dict]:
    """Newest checkpoint in `folder` that loads; damaged newer ones are reported (warning) and
    skipped. Raises CheckpointError when none loads.

    set_aside: once a good checkpoint is found, rename each damaged newer one (and its digest) to
    `<name>.damaged`, out of `pattern`: a resumed run would otherwise write its next checkpoint of
    that iteration over it, and pruning would delete it. The trainer's resume sets it."""
    folder = Path(folder)
    found = sorted(folder.glob(pattern), reverse=True)
    if not found:
        raise CheckpointError(f"no checkpoint ({pattern}) in {folder} to resume from")
    errors, damaged = [], []
    for p in found:
        try:
            ck = load(p)
        except CheckpointError as e:
            errors.append(str(e))
            damaged.append(p)
            warnings.warn(f"{e}; trying the previous checkpoint" + (f" (kept as {p.name}{DAMAGED_SUFFIX})"
                                                                    if set_aside else ""), RuntimeWarning,
                          stacklevel=2)
            continue
        if set_aside:
            for d in damaged:
                for f in (d, digest_path(d)):
                    if f.exists():
                        os.replace(f, f.with_name(f.name + DAMAGED_SUFFIX))
        return p, ck
    raise CheckpointError(f"no readable checkpoint in {folder}: " + "; ".join(errors))


def prune(folder, keep: int, pattern: str = "iter_*.pt") -> None:
    """Delete all but the newest `keep` checkpoints (and their digests)."""
    if keep < 1:  # [:-0] would keep every checkpoint
        raise ValueError(f"keep must be >= 1 checkpoint, got {keep}")
    for p in sorted(Path(folder).glob(pattern))[:-keep]:
        p.unlink()
        digest_path(p).unlink(missing_ok=True)


if __name__ == "__main__":
    import argparse  # noqa: PLC0415

    ap = argparse.ArgumentParser(prog="python -m tsl_rl.checkpoint",
                                 description="Write the actor-only copy of training checkpoints (save_actor_only).")
    ap.add_argument("src", nargs="+", type=Path, help="full training checkpoints")
    ap.add_argument("--out", type=Path, default=None,
                    help="the copy's path (one src only); default: each src slimmed in place")
    a = ap.parse_args()
    if a.out is not None and len(a.src) != 1:
        ap.error(f"--out takes one src, got {len(a.src)}")
    for path in a.src:
        dst = a.out or path
        print(f"{dst}: sha256 {save_actor_only(path, dst)}")
