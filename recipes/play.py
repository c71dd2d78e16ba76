"""Play a trained HL policy: live in the MuJoCo viewer (where a display exists; Up/Down arrows
change the speed command by 0.1 m/s), or rendered offscreen to a GIF or MP4 (anywhere with a GL
backend: MUJOCO_GL=egl for GPUs/headless EGL, osmesa for software). Every registered env plays;
`--speed-y` sets the lateral command of the 3D envs (digit, digit_e2e).

    python recipes/play.py --checkpoint results/rabbit_ppo/checkpoint_iter525.pt --robot rabbit --viewer
    MUJOCO_GL=egl python recipes/play.py --checkpoint ... --out runs/play/rabbit.gif --seconds 6
    MUJOCO_GL=egl python recipes/play.py --checkpoint results/digit_ppo/actor_iter475.pt --speed-y 0.2 --out digit.mp4

Offscreen: one frame per HL step (33 fps), camera tracking the torso, world 0 of `seed`.
"""

import os
import time
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import torch
import tyro
from torchrl.envs import ExplorationType, set_exploration_type

import envs
from envs import EnvFactory, episode_steps_for
from tsl_rl import checkpoint as ckpt_io
from tsl_rl.io import atomic_write
from tsl_rl.policy import PolicyConfig
from tsl_rl.train import TrainingEnvFactory, load_actor

SPEED_STEP = 0.1  # m/s per key press


@dataclass
class Config:
    """Policy playback."""

    checkpoint: Path
    robot: str = ""  # registered env; "" = the one the checkpoint was trained on (a mismatch is an error)
    speed: float = 0.5  # initial speed command [m/s]
    speed_y: float = 0.0  # lateral speed command [m/s] (the 3D envs, digit and digit_e2e)
    seconds: float = 9.0
    seed: int = 900_001
    viewer: bool = False  # live viewer (needs a display) instead of the offscreen video
    out: Path = Path("runs/play/play.gif")  # .gif, or .mp4 (H.264 through imageio-ffmpeg: the video extra)
    width: int = 480
    height: int = 320
    wandb: bool = False  # log the GIF as a W&B video (offline unless wandb_online)
    wandb_online: bool = False


class RenderingUnavailable(RuntimeError):
    """No OpenGL backend for offscreen rendering (set MUJOCO_GL=egl or osmesa)."""


def make_renderer(model, height: int, width: int):
    """mujoco.Renderer, or RenderingUnavailable naming the backend that failed."""
    try:
        return mujoco.Renderer(model, height, width)
    except (mujoco.FatalError, RuntimeError, AttributeError, ImportError) as e:
        raise RenderingUnavailable(f"offscreen rendering failed with MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r} "
                                   f"({type(e).__name__}: {e}); try MUJOCO_GL=egl or MUJOCO_GL=osmesa") from e


def tracking_camera(env) -> mujoco.MjvCamera:
    """A side view that follows the torso."""
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    w0 = env.worlds[0]  # Digit's worlds know their torso; the planar envs' task does
    cam.trackbodyid = w0.base_body
    cam.distance, cam.azimuth, cam.elevation = 3.0, 90.0, -10.0
    return cam


def load(cfg: Config):
    """(TransformedEnv with one world, actor) for the checkpoint."""
    ck = ckpt_io.load(cfg.checkpoint)
    robot = ckpt_io.resolve_env(cfg.checkpoint, cfg.robot, ck)
    pcfg = PolicyConfig(**ck["config"]["policy"])
    steps = episode_steps_for(cfg.seconds, robot)
    lateral = {}
    if cfg.speed_y:
        if not hasattr(envs.make_config(robot), "speed_range_y"):
            raise ValueError(f"speed_y is a lateral command of the 3D envs; {robot!r} is planar (got {cfg.speed_y})")
        lateral["speed_range_y"] = (cfg.speed_y, cfg.speed_y)
    base = EnvFactory(robot, num_worlds=1, speed_range=(cfg.speed, cfg.speed), speed_resample_prob=0.0,
                      episode_steps=steps, **lateral)
    env = TrainingEnvFactory(base, pcfg)()
    actor, _ = load_actor(str(cfg.checkpoint), env.observation_spec["observation"].shape[-1], env.base_env.action_spec)
    return env, actor


VIDEO_SUFFIXES = (".gif", ".mp4")


def render_video(cfg: Config) -> dict:
    """Offscreen rollout -> GIF or MP4 (by cfg.out's suffix), one frame per HL step from the
    tracking camera; returns the frame count, whether the robot fell, and the path."""
    from PIL import Image  # noqa: PLC0415  (matplotlib's dependency)

    suffix = cfg.out.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise ValueError(f"--out {cfg.out}: the video's suffix must be one of {VIDEO_SUFFIXES}")
    if suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: PLC0415
        except ImportError as e:
            raise ImportError("MP4 output needs imageio-ffmpeg: pip install -e '.[video]' (or write a .gif)") from e
    env, actor = load(cfg)
    base = env.base_env
    renderer = make_renderer(base.model, cfg.height, cfg.width)
    cam = tracking_camera(base)
    frames, fell = [], False
    env.set_seed(cfg.seed)
    td = env.reset()
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        for _ in range(base.cfg.episode.episode_steps):
            renderer.update_scene(base.worlds[0].d, camera=cam)
            frames.append(Image.fromarray(renderer.render()))
            out, td = env.step_and_maybe_reset(actor(td))
            if bool(out["next", "terminated"].any()):
                fell = True
                break
    renderer.close()
    if suffix == ".gif":
        dt_ms = int(round(1000 * base.dt_hl))
        atomic_write(cfg.out, lambda tmp: frames[0].save(tmp, format="GIF", save_all=True, append_images=frames[1:],
                                                        duration=dt_ms, loop=0))
    else:
        def write_mp4(tmp):
            # "-f mp4": the temporary name has no .mp4 suffix for ffmpeg to go by; H.264 wants even
            # frame sizes, so macro_block_size 2 (odd sizes padded, not resized to 16s)
            w = imageio_ffmpeg.write_frames(tmp, (cfg.width, cfg.height), fps=1.0 / base.dt_hl, codec="libx264",
                                            quality=7, macro_block_size=2, output_params=["-f", "mp4"])
            w.send(None)
            for f in frames:
                w.send(np.ascontiguousarray(np.asarray(f)))
            w.close()

        atomic_write(cfg.out, write_mp4)
    return {"frames": len(frames), "fell": fell, "path": cfg.out}


render_gif = render_video  # the earlier name


def run_viewer(cfg: Config) -> None:
    """Real-time playback in the interactive viewer; Up/Down change the speed command."""
    import mujoco.viewer  # noqa: PLC0415  (needs a display)

    env, actor = load(cfg)
    base = env.base_env
    glfw_up, glfw_down = 265, 264

    def on_key(key):
        if key in (glfw_up, glfw_down):
            base.v_des[:, 0] = np.clip(base.v_des[:, 0] + (SPEED_STEP if key == glfw_up else -SPEED_STEP), -1, 1)
            print(f"speed command {base.v_des[0, 0]:+.2f} m/s")

    env.set_seed(cfg.seed)
    td = env.reset()
    with mujoco.viewer.launch_passive(base.model, base.worlds[0].d, key_callback=on_key) as viewer:
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            while viewer.is_running():
                t0 = time.perf_counter()
                _, td = env.step_and_maybe_reset(actor(td))
                viewer.sync()
                time.sleep(max(0.0, base.dt_hl - (time.perf_counter() - t0)))


if __name__ == "__main__":
    c = tyro.cli(Config, description=__doc__)
    if c.viewer:
        run_viewer(c)
    else:
        result = render_video(c)
        print(result)
        if c.wandb:
            from tsl_rl.report import log_figure_run

            log_figure_run(f"play_{c.robot}", {k: str(v) for k, v in vars(c).items()},
                           {"fell": float(result["fell"])}, {}, {}, online=c.wandb_online,
                           videos={"rollout": c.out})
