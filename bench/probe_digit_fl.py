"""Probe for Digit's "FL for training" route (for Digit at training speed): the TSID's cost and
stance equalities solved without its inequality rows (torque and toe-motor limits, friction cone,
CoP) as one KKT solve, torques clipped to the limits, under the 3D ALIP planner for 9 s. The
Python TSID is patched in this process only (nothing of it is library code).

    python bench/probe_digit_fl.py [--w-cop 1e-2]       (~1 min)

--w-cop adds a soft CoP: a weight on the stance wrench's moments about x and y (the sole centre).
Prints, per case, whether it walked 9 s and its speed over the last 5 s. Results: bench/README.md.
"""

import argparse

import numpy as np
import piqp

from envs import make_env
from tsl_rl.control import tsid as T
from tsl_rl.planners import alip3d_planner_for

CASES = ((0.5, 0.0, 0.0), (0.8, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.3, 0.0), (-0.3, 0.0, 0.0), (0.5, 0.0, 5.0),
         (0.5, 0.0, 10.0), (0.0, 0.0, 10.0), (0.5, 0.0, -10.0))


class _KKT:
    """Stands in for piqp.DenseSolver: the equality-constrained minimiser of the QP's cost."""

    def __init__(self, P, c, A, b):
        n, m = P.shape[0], A.shape[0]
        K = np.zeros((n + m, n + m))
        K[:n, :n], K[:n, n:], K[n:, :n] = P, A.T, A
        self.result = type("Result", (), {"x": np.linalg.solve(K, np.concatenate([-c, b]))[:n]})()

    def solve(self):
        return piqp.PIQP_SOLVED


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--w-cop", type=float, default=1e-2)
    p.add_argument("--qp-when-saturated", action="store_true",
                   help="solve the TSID's QP instead on ticks where the KKT torques exceed a limit")
    a = p.parse_args()
    qp_solver = T.TaskSpaceID._solver
    counts = {"ticks": 0, "qp": 0}

    def solver(self, mode, P, c, A, b, Gi, h):
        P2 = P.copy()
        for i in range((P.shape[0] - self.nr) // 6):
            for j in (3, 4):
                P2[self.nr + 6 * i + j, self.nr + 6 * i + j] += a.w_cop
        s = _KKT(P2, c, A, b)
        counts["ticks"] += 1
        if a.qp_when_saturated:  # the torque rows are the first 2 nu of Gi (upper, lower)
            r = Gi[:2 * self.nu] @ s.result.x - h[:2 * self.nu]
            if np.any(r > 1e-9):
                counts["qp"] += 1
                return qp_solver(self, mode, P, c, A, b, Gi, h)
        return s

    T.TaskSpaceID._solver = solver
    for vx, vy, slope in CASES:
        env = make_env("digit", num_worlds=1, speed_profile=((0.0, vx, vy),), slope_range_deg=(slope, slope),
                       low_level="python")
        planner = alip3d_planner_for(env)
        env.set_seed(0)
        td = env.reset()
        base, fell = [], None
        for k in range(300):
            td = env.step(planner(td))["next"]
            base.append(td["info", "base_pos"][0].numpy().astype(float))
            if td["terminated"].any():
                fell = k
                break
        b = np.array(base)
        kk = min(150, len(b) - 1)
        v = (b[-1, :2] - b[-1 - kk, :2]) / (kk * env.dt_hl)
        print(f"v_d ({vx:+.1f}, {vy:+.1f}) m/s, slope {slope:+.0f} deg: "
              + (f"fell at HL step {fell}" if fell is not None else f"walked 9 s, v over the last 5 s ({v[0]:+.2f}, "
                                                                     f"{v[1]:+.2f})")
              + (f"; QP on {counts['qp']} of {counts['ticks']} ticks" if a.qp_when_saturated else ""), flush=True)
        counts.update(ticks=0, qp=0)


if __name__ == "__main__":
    main()
