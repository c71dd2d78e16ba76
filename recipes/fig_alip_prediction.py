"""Paper figure "Prediction of L^y at the end of each step", as a 2x2 design:
geometry {ideal (thin links), real (thick links)} x low level {high-gain FL, ID-QP}.

    python recipes/fig_alip_prediction.py                       # full run (results/fig_alip_prediction)
    python recipes/fig_alip_prediction.py --seconds 2 --worlds 1 --no-wandb   # smoke

RABBIT walks at `speed` under the ALIP planner. In every step, at the first HL step whose phase
reaches `predict_phase`, the ALIP (CoM-based: x = CoM - contact, H = CoM height above the contact
at that instant, L^y about the contact) predicts L^y at the end of the step, t_rem = T (1 - phase)
ahead with the nominal step duration T (L_pred), and again with the time the step actually took
(L_pred_timed), which separates the touchdown-timing error from the model error. The actual
value is L^y about the new contact right after the touchdown that ends the step
(info/L_touchdown). The first `skip_steps` steps (start-up) are left out of the statistics.
Values are shown scaled by 1 / (m H) [m/s], as in the paper.

Extra rows (`--extra`, on by default; labelled "extra", never in place of the paper's cells)
perturb what the ALIP neglects, on the ideal geometry under both low levels:
- "legs xK": every leg link's mass and inertia x `leg_mass_scale` (torso unchanged; the low
  levels know the new model). The ALIP lumps the robot into a point mass at the CoM.
- "delay N ms": joint torques reach the motors `delay_ms` late (envs/randomization.py's torque
  queue, with every other randomized quantity held nominal). FL runs as the Python reference FL
  here, since the compiled one has no torque queue.

Writes <out>/alip_prediction.csv (one row per step), alip_prediction_summary.csv (per cell) and
alip_prediction.png, and logs them to W&B (offline unless --wandb-online).
"""

from dataclasses import asdict, dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import tyro  # noqa: E402

from envs import make_env, per_tick_low_level  # noqa: E402
from envs.randomization import RandomizationConfig  # noqa: E402
from tsl_rl import alip  # noqa: E402
from tsl_rl.io import atomic_write, atomic_write_text  # noqa: E402
from tsl_rl.planners import alip_planner_for  # noqa: E402
from tsl_rl.report import log_figure_run  # noqa: E402
from tsl_rl.rollout import rollout  # noqa: E402
from tsl_rl.tables import write_table  # noqa: E402

# the paper's 2x2 design: (geometry, controller, perturbation)
CELLS = (("ideal", "FL", "none"), ("ideal", "ID-QP", "none"), ("real", "FL", "none"), ("real", "ID-QP", "none"))
ENV = {"ideal": "rabbit", "real": "rabbit_real"}
LOW_LEVEL = {"FL": "fast", "ID-QP": "idqp"}


def extra_cells(cfg) -> tuple:
    """The labelled extra rows: heavier legs and actuation delay, ideal geometry, both controllers."""
    return tuple(("ideal", c, p) for p in (f"legs x{cfg.leg_mass_scale:g}", f"delay {cfg.delay_ms} ms")
                 for c in ("FL", "ID-QP"))


def scale_leg_masses(env, scale: float) -> None:
    """Every robot body but the torso (the legs) gets `scale` x its mass and inertia, in the model
    the worlds and the low level share; subtree masses are recomputed."""
    m, torso = env.model, env.task.torso_body
    legs = [b for b in range(1, m.nbody) if b != torso and m.body_mocapid[b] < 0 and m.body_mass[b] > 0]
    m.body_mass[legs] *= scale
    m.body_inertia[legs] *= scale
    for w in env.worlds:
        if w.m is not m:
            raise RuntimeError("scale_leg_masses needs worlds that share the env's model")
        mujoco.mj_setConst(m, w.d)


def make_cell_env(cfg, geometry: str, ctrl: str, perturbation: str):
    """The env of one cell, with its perturbation applied; returns (env, low level name)."""
    kw = dict(num_worlds=cfg.worlds, speed_range=(cfg.speed, cfg.speed), speed_resample_prob=0.0)
    if perturbation.startswith("delay"):
        ll = per_tick_low_level(LOW_LEVEL[ctrl])  # the compiled FL has no torque queue
        hold = dict(mass_scale=(1.0, 1.0), com_offset=0.0, damping_scale=(1.0, 1.0), friction_scale=(1.0, 1.0),
                    torque_scale=(1.0, 1.0))
        kw["randomization"] = RandomizationConfig(enabled=True, delay_ticks=(cfg.delay_ticks,) * 2, **hold)
    else:
        ll = LOW_LEVEL[ctrl]
    env = make_env(ENV[geometry], low_level=ll, **kw)
    if perturbation.startswith("legs"):
        scale_leg_masses(env, cfg.leg_mass_scale)
    return env, ll


@dataclass
class Config:
    """ALIP L^y prediction figure."""

    speed: float = 0.5  # commanded speed [m/s], constant
    seconds: float = 9.0  # simulated time per world
    worlds: int = 3  # initial states per cell
    predict_phase: float = 0.5  # prediction made at this fraction of the step
    skip_steps: int = 3  # start-up steps left out of the statistics
    seed: int = 0
    extra: bool = True  # the labelled extra rows (heavier legs, actuation delay) after the paper's 2x2
    leg_mass_scale: float = 1.5  # extra row: leg links' mass and inertia x this
    delay_ms: int = 20  # extra row: actuation delay [ms]
    out: Path = Path("results/fig_alip_prediction")
    wandb: bool = True
    wandb_online: bool = False

    def __post_init__(self):
        if not 0 <= self.predict_phase < 1:
            raise ValueError(f"predict_phase must be in [0, 1), got {self.predict_phase}")
        if self.seconds <= 0 or self.worlds < 1 or self.skip_steps < 0:
            raise ValueError(f"need seconds > 0, worlds >= 1, skip_steps >= 0; got {self.seconds}, "
                             f"{self.worlds}, {self.skip_steps}")
        if self.leg_mass_scale <= 0 or self.delay_ms < 1:
            raise ValueError(f"leg_mass_scale must be > 0 and delay_ms >= 1 (a whole number of 1 ms ticks); got "
                             f"{self.leg_mass_scale}, {self.delay_ms}")

    @property
    def delay_ticks(self) -> int:
        return int(self.delay_ms)  # 1 kHz low level: one tick per ms


def predictions(logs: dict, mass: float, T: float, dt: float, predict_phase: float) -> list[dict]:
    """Per world and step: prediction (at predict_phase) and actual L^y at the step's end."""
    rows = []
    steps, phase = logs["info/step_count"][..., 0], logs["info/phase"][..., 0]
    alive = np.cumsum(logs["terminated"][..., 0], axis=0) == 0
    for w in range(steps.shape[1]):
        pending, t_td = None, None
        for k in range(steps.shape[0]):
            if not alive[k, w]:
                break
            if k > 0 and steps[k, w] > steps[k - 1, w]:  # a touchdown in this HL step
                t_new = (k + 1) * dt - phase[k, w] * T
                if pending is not None:
                    t_rem = t_new - pending["t_s"]  # the remaining time the step actually took
                    pending.update(L_actual=float(logs["info/L_touchdown"][k, w, 0]), t_end=t_new,
                                   step_duration=t_new - t_td if t_td is not None else np.nan,
                                   L_pred_timed=float(alip.predict_end_of_step_L(
                                       pending["x"], pending["L_now"], t_rem, mass, pending["H"])))
                    rows.append(pending)
                pending, t_td = None, t_new
            if pending is None and steps[k, w] > 0 and phase[k, w] >= predict_phase:
                x, H = logs["info/com_x"][k, w, 0], logs["info/com_z"][k, w, 0]
                L = logs["observation"][k, w, 3]
                t_rem = max(T * (1 - phase[k, w]), 0.0)
                pending = {"world": w, "step": int(steps[k, w]), "t_s": (k + 1) * dt, "phase": float(phase[k, w]),
                           "x": float(x), "H": float(H), "L_now": float(L),
                           "L_pred": float(alip.predict_end_of_step_L(x, L, t_rem, mass, H))}
    return rows


def main(cfg: Config) -> dict:
    cfg.out.mkdir(parents=True, exist_ok=True)
    all_rows, summary, traces = [], [], {}
    cells = CELLS + (extra_cells(cfg) if cfg.extra else ())
    for geometry, ctrl, pert in cells:
        env, ll = make_cell_env(cfg, geometry, ctrl, pert)
        if pert.startswith("delay") and abs(float(env.model.opt.timestep) - 1e-3) > 1e-9:
            raise ValueError(f"delay_ms assumes 1 ms LL ticks, the model's timestep is {env.model.opt.timestep}")
        n_steps = int(round(cfg.seconds / env.dt_hl))
        logs = rollout(env, alip_planner_for(env), n_steps, seed=cfg.seed)
        mass = float(env.model.body_subtreemass[env.task.torso_body])
        T = env.cfg.gait.step_duration
        rows = predictions(logs, mass, T, env.dt_hl, cfg.predict_phase)
        for r in rows:
            r.update(geometry=geometry, controller=ctrl, perturbation=pert, mH=mass * r["H"])
        used = [r for r in rows if r["step"] > cfg.skip_steps]
        e = np.array([(r["L_pred"] - r["L_actual"]) / r["mH"] for r in used])
        e_timed = np.array([(r["L_pred_timed"] - r["L_actual"]) / r["mH"] for r in used])
        rel = np.array([abs(r["L_pred"] - r["L_actual"]) / max(abs(r["L_actual"]), 1e-9) for r in used])
        dur = np.array([r["step_duration"] for r in used])
        summary.append({"geometry": geometry, "controller": ctrl, "perturbation": pert, "low_level": ll,
                        "row": "paper" if pert == "none" else "extra", "steps": len(used),
                        "falls": int(logs["terminated"][..., 0].any(0).sum()),
                        "rmse_mps": float(np.sqrt(np.mean(e**2))) if len(e) else np.nan,
                        "bias_mps": float(np.mean(e)) if len(e) else np.nan,
                        "rmse_timed_mps": float(np.sqrt(np.mean(e_timed**2))) if len(e) else np.nan,
                        "mean_rel_err": float(np.mean(rel)) if len(rel) else np.nan,
                        "step_duration_mean_s": float(np.nanmean(dur)) if len(dur) else np.nan,
                        "step_duration_std_s": float(np.nanstd(dur)) if len(dur) else np.nan,
                        "ll_fallback_ticks": int(logs["info/ll_fallback"].sum())})
        t = np.arange(1, len(logs["done"]) + 1) * env.dt_hl
        traces[(geometry, ctrl, pert)] = (t, logs["observation"][:, 0, 3] / (mass * logs["info/com_z"][:, 0, 0]),
                                    [r for r in rows if r["world"] == 0])
        all_rows += rows

    cols = ["geometry", "controller", "perturbation", "world", "step", "t_s", "t_end", "phase", "x", "H", "mH",
            "L_now", "L_pred", "L_pred_timed", "L_actual", "step_duration"]
    atomic_write_text(cfg.out / "alip_prediction.csv", ",".join(cols) + "\n" + "".join(
        ",".join(f"{r[c]:.6g}" if isinstance(r[c], float) else str(r[c]) for c in cols) + "\n" for r in all_rows))
    write_table(cfg.out / "alip_prediction_summary.csv", summary)

    nrows = len(cells) // 2
    fig, axes = plt.subplots(nrows, 2, figsize=(11, 3.2 * nrows), sharex=True, sharey=True, squeeze=False)
    for ax, s in zip(axes.ravel(), summary, strict=True):
        t, L, rows = traces[(s["geometry"], s["controller"], s["perturbation"])]
        ax.plot(t, L, color="0.6", lw=0.8, label=r"$L^y / (mH)$ (world 0)")
        t_end = [r["t_end"] for r in rows]
        ax.plot(t_end, [r["L_pred"] / r["mH"] for r in rows], "x", color="C3",
                label=f"ALIP prediction (made at phase {cfg.predict_phase})")
        ax.plot(t_end, [r["L_actual"] / r["mH"] for r in rows], "o", mfc="none", color="C0",
                label="actual, after touchdown")
        ax.plot(t_end, [r["L_pred_timed"] / r["mH"] for r in rows], "+", color="C2",
                label="prediction with the actual step time")
        what = (f"{s['geometry']} geometry, {s['controller']}" if s["row"] == "paper" else
                f"EXTRA (not the paper's): {s['perturbation']}, {s['controller']}")
        fell = f", {s['falls']} of {cfg.worlds} fell" if s["falls"] else ""
        ax.set_title(f"{what}\nRMSE {s['rmse_mps']:.3f} m/s (bias {s['bias_mps']:+.3f}); "
                     f"with the actual step time {s['rmse_timed_mps']:.3f}{fell}", fontsize=9)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s] (markers at the touchdown ending the step)")
    for ax in axes[:, 0]:
        ax.set_ylabel(r"$L^y / (m H)$ [m/s]")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"RABBIT, ALIP planner at {cfg.speed} m/s: predicted vs actual $L^y$ at the end of each step")
    fig.tight_layout()
    atomic_write(cfg.out / "alip_prediction.png", lambda tmp: fig.savefig(tmp, dpi=120, format="png"))
    plt.close(fig)
    for s in summary:
        print(", ".join(f"{k}={v:.4f}" if isinstance(v, float) else f"{k}={v}" for k, v in s.items()))
    if cfg.wandb:
        log_figure_run("fig_alip_prediction", {k: str(v) for k, v in asdict(cfg).items()},
                       {f"{s['geometry']}_{s['controller']}_{s['perturbation'].replace(' ', '_')}/rmse_mps":
                        s["rmse_mps"] for s in summary},
                       {"alip_prediction": cfg.out / "alip_prediction.png"},
                       {"summary": cfg.out / "alip_prediction_summary.csv"}, online=cfg.wandb_online)
    return {"summary": summary, "rows": all_rows}


if __name__ == "__main__":
    main(tyro.cli(Config, description=__doc__))
