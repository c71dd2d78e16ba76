"""Acceptance of trained HL policies, read from their evaluation outputs (no simulation here): each
criterion with its measured value, its bound, pass / fail and the margin; over several folders
(one per training seed), each criterion's mean over the seeds with the per-seed values.

    bash scripts/digit_ppo/acceptance.sh <checkpoint> <seed> <out>            # Digit's evaluations
    bash scripts/planar_acceptance.sh <robot> <checkpoint> <seed> <out>       # Rabbit's, Walker2D's
    python recipes/acceptance.py --robot digit --folders <out>                # this: <out>/acceptance.csv
    python recipes/acceptance.py --robot rabbit --folders <s1> <s2> <s3> --out <mean.csv>

A missing input is reported as such ("missing"), never as a pass; a mean over seeds is missing
when any seed's value is. Each grid is checked against the grid its criterion is defined on (the
commands, slopes and episodes per cell below; the push grid's 8 forces x 5 durations x 3 phases x 2
initial states): the criteria of a grid that differs cannot pass ("missing", the difference in the
detail; a fail stays a fail). The tracking RMSEs are those of the recipes: e_vx = v_avg - v_d with
the env's base-position velocity window, without the settle time after each command change, up to
each episode's fall.

Digit (`--robot digit`), what scripts/digit_ppo/acceptance.sh writes:
- `command_grid/slope_grid_digit_cells.csv`: v_x in {-1, -0.5, 0, 0.5, 1, 1.5} x v_y in
  {-0.5, 0, 0.5} m/s, 9 s, flat. Criteria: no fall, and settled v_x and v_y RMSE <= 0.15 m/s in
  every cell (a cell whose every episode fell before the settle time: inf).
- `sweep/sweep_summary.json` and `stairs/stairs_summary.json` + `stairs/stairs.csv`
  (recipes/evaluate_policy.py, settle 1.5 s). Criteria: no fall, settled RMSE <= 0.2 m/s; on
  STAIRS, each stair's settled mean v_avg within 0.15 m/s of its command (over the worlds).
  SWEEP's settled RMSE is "undefined": each SWEEP command lasts 1.5 s, the settle time, so at
  most the episode's last step is settled; its RMSE over every step stands beside it as "info"
  (not a criterion). The per-stair means leave the worlds that fell out (every world fell: inf).
- `slope_grid/slope_grid_digit_cells.csv`: 9 v_x in [-1, 1] x 5 v_y x 5 slopes in -10..10 deg.
  Criteria: falls <= 5 % overall; on 0..10 deg, v_x RMSE <= 0.25 m/s in every cell with
  v_x^d >= 0.
- `force_push/force_push_digit.csv`: the push grid at v_d = 0.5 m/s. Criterion: >= 95 % of the
  pushed episodes survive (the 0 N column left out); after pushes of <= 0.5 s the windowed v_avg
  stays within 0.15 m/s of v_d from 3 s after the push ends (column v_err_recovered, over 2 s; a
  fall counts as not recovered; grids from before that column report it missing). A push
  survivor whose recovery window did not fit in its episode is unmeasured: a pass needs every one
  measured.

Rabbit and Walker2D (`--robot rabbit|walker2d`), what scripts/planar_acceptance.sh writes:
- `slope_grid/slope_grid_<robot>_cells.csv`: 9 v_x in [-1, 1] x 9 slopes in -20..20 deg x 3
  episodes. Criteria: no fall within +/-10 deg; <= 10 % of the episodes fall at +/-15..20 deg;
  v_x RMSE <= 0.2 m/s within +/-10 deg (over the surviving episodes of those cells, pooled: the
  root of the cells' mean squared RMSE; the worst cell beside it as "info", with how many cells
  exceed 0.2, since unlike Digit's this criterion is not stated per cell).
- `force_push/force_push_<robot>.csv`: the committed push grid (8 forces x 5 durations x 3 phases
  x 2 states). Criterion: >= 95 % of the pushed episodes survive (the 0 N column left out).
- `speed_tracking/speed_tracking_rmse.csv` (recipes/fig_speed_tracking.py: SWEEP and AGGRESSIVE
  under FL and ID-QP, each with the high and the low gain set). Criteria per profile and gain
  set: no fall under FL or ID-QP, and ID-QP's settled RMSE <= 1.5 x FL's (settled: fig_speed_tracking's
  own settle time, 25 HL steps = 0.75 s, as scripts/planar_acceptance.sh runs it).
"""

import csv
import functools
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import tyro

from envs import ROBOT_TRAITS, hl_period, robot_traits
from envs.scenarios import STAIRS, SWEEP
from tsl_rl.tables import write_table

SETTLE_S = 1.5
PROFILES = {"sweep": SWEEP, "stairs": STAIRS}  # (t s, v_x m/s) entries; the last lasts to the episode end (9 s)


PLANAR = ("rabbit", "walker2d")  # the robots whose acceptance is the planar table (planar_table)


@dataclass
class Config:
    """Acceptance tables from evaluation outputs."""

    folders: tuple[Path, ...]  # one per training seed: what the robot's acceptance script wrote
    robot: str = "digit"  # a robot of TABLES: "digit", or a planar robot (PLANAR)
    # the table over the folders' seeds (default: <folder>/acceptance.csv for one folder,
    # acceptance_mean.csv beside the first folder for several); each folder also gets its own
    out: Path | None = None

    def __post_init__(self):
        table_for(self.robot)  # raises for a robot without an acceptance table
        if not self.folders:
            raise ValueError("give at least one folder (--folders OUT [OUT ...])")
        if absent := [str(f) for f in self.folders if not Path(f).is_dir()]:
            raise FileNotFoundError(f"folder(s) {absent} do not exist")


def _rows(path: Path) -> list[dict]:
    with path.open() as f:
        return list(csv.DictReader(f))


def _f(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def criterion(name: str, measured: float, bound: float, kind: str, detail: str = "") -> dict:
    """One row: measured against bound (kind "<=" or ">="), the result and the margin (positive =
    inside the bound by that much)."""
    if math.isnan(measured):  # inf (e.g. a fallen episode's recovery) is measured, and fails a "<=" bound
        return {"criterion": name, "measured": measured, "bound": bound, "kind": kind, "result": "missing",
                "margin": math.nan, "detail": detail}
    margin = bound - measured if kind == "<=" else measured - bound
    return {"criterion": name, "measured": measured, "bound": bound, "kind": kind,
            "result": "pass" if margin >= 0 else "fail", "margin": margin, "detail": detail}


def missing(name: str, why: str) -> dict:
    return {"criterion": name, "measured": math.nan, "bound": math.nan, "kind": "", "result": "missing",
            "margin": math.nan, "detail": why}


# the grids the criteria are defined on (the issues' text): the cells CSVs' command and slope values,
# and the episodes per cell (None: any)
COMMAND_GRID = {"v_x_d": (-1.0, -0.5, 0.0, 0.5, 1.0, 1.5), "v_y_d": (-0.5, 0.0, 0.5), "slope_deg": (0.0,)}
DIGIT_SLOPE_GRID = {"v_x_d": tuple(np.linspace(-1.0, 1.0, 9)), "v_y_d": tuple(np.linspace(-0.5, 0.5, 5)),
                    "slope_deg": (-10.0, -5.0, 0.0, 5.0, 10.0)}
PLANAR_SLOPE_GRID = {"v_x_d": tuple(np.linspace(-1.0, 1.0, 9)), "slope_deg": tuple(np.linspace(-20.0, 20.0, 9))}
SLOPE_GRID_EPISODES = 3


# the committed push grid (fig_force_push's defaults), one row per episode: 8 forces with the 0 N
# column x 5 durations x 3 gait phases x 2 initial states
PUSH_GRID = {"force_n": (-80.0, -60.0, -40.0, -20.0, 0.0, 20.0, 40.0, 60.0), "duration_s": (0.15, 0.5, 1.0, 2.0, 3.0),
             "phase": (0.0, 0.33, 0.66), "repeat": (0.0, 1.0)}


def grid_difference(cells: list[dict], spec: dict[str, tuple[float, ...]], episodes: int | None = None,
                    what: str = "grid") -> str:
    """How `cells` (a CSV's rows: one per cell, or per episode for the push grid) differ from the grid
    `spec` defines, every combination of its values once (with `episodes` episodes each); "" when
    they do not."""
    key = lambda values: tuple(round(_f(v), 6) for v in values)  # noqa: E731
    problems = []
    for col, values in spec.items():
        have_values, want_values = sorted({key([c.get(col)])[0] for c in cells}), sorted(key(values))
        if have_values != want_values:
            problems.append(f"{col} {have_values}, expected {len(want_values)} values {want_values}")
    want = {key(combo) for combo in itertools.product(*spec.values())}
    have = [key([c.get(k) for k in spec]) for c in cells]
    if len(have) != len(set(have)):
        problems.append(f"{len(have) - len(set(have))} repeated cells")
    if lacking := want - set(have):
        example = dict(zip(spec, sorted(lacking)[0], strict=True))
        problems.append(f"{len(lacking)} of {len(want)} cells absent, e.g. {example}")
    if extra := set(have) - want:
        problems.append(f"{len(extra)} cells outside it, e.g. {dict(zip(spec, sorted(extra)[0], strict=True))}")
    if episodes is not None and (counts := sorted({_f(c.get("episodes")) for c in cells} - {float(episodes)})):
        problems.append(f"episodes per cell {counts}, expected {episodes}")
    return f"the {what} differs from the criterion's: " + "; ".join(problems) if problems else ""


def cannot_pass(rows: list[dict], why: str) -> list[dict]:
    """The criteria of a grid that differs from its definition (or of a folder whose evaluations
    are of several checkpoints) cannot pass: a pass becomes 'missing' (a fail stays a fail), and
    `why` goes into each row's detail ("" = judge them as they are)."""
    if not why:
        return rows
    return [{**r, "result": "missing" if r["result"] == "pass" else r["result"],
             "detail": (r["detail"] + "; " if r["detail"] else "") + why}
            for r in rows]


def _worst(cells: list[dict], key: str) -> tuple[dict, float]:
    """The cell with the largest `key`; a cell without a value (every episode fell before the
    settle time) is the worst, at inf."""
    value = lambda c: _f(c[key]) if math.isfinite(_f(c[key])) else math.inf  # noqa: E731
    worst = max(cells, key=value)
    return worst, value(worst)


def command_grid(folder: Path) -> list[dict]:
    path = folder / "command_grid" / "slope_grid_digit_cells.csv"
    if not path.is_file():
        return [missing("command grid", f"{path} not found")]
    cells = _rows(path)
    falls = max(_f(c["fall_fraction"]) for c in cells)
    (worst_x, rx), (worst_y, ry) = _worst(cells, "rmse_vx_mean"), _worst(cells, "rmse_vy_mean")
    where = lambda c, v: f"v_x {c['v_x_d']}, v_y {c['v_y_d']}" + ("" if math.isfinite(v) else  # noqa: E731
                                                                  " (no episode lived past the settle time)")
    return cannot_pass([criterion("command grid: fall fraction, worst cell", falls, 0.0, "<=", f"{len(cells)} cells"),
                        criterion("command grid: settled v_x RMSE, worst cell", rx, 0.15, "<=", where(worst_x, rx)),
                        criterion("command grid: settled v_y RMSE, worst cell", ry, 0.15, "<=", where(worst_y, ry))],
                       grid_difference(cells, COMMAND_GRID))


def stair_means(path: Path, settle_s: float = SETTLE_S, fell: list[int] | None = None) -> list[tuple[float, float]]:
    """(command, settled mean v_avg over the worlds) per STAIRS stair, from evaluate_policy's CSV;
    the worlds that fell (`fell`, the summary's fell_per_world) are left out (the CSV goes on after
    a fall; the falls are a criterion of their own)."""
    rows = _rows(path)
    t = np.array([_f(r["t_s"]) for r in rows])
    v = np.array([[_f(r[k]) for k in rows[0] if k.startswith("v_avg_")] for r in rows])
    if fell is not None:
        if len(fell) != v.shape[1]:
            raise ValueError(f"{path}: {v.shape[1]} worlds, but fell_per_world has {len(fell)}")
        v = v[:, [not f for f in fell]]
    starts = [s for s, _ in STAIRS] + [math.inf]
    out = []
    for (t0, cmd), t1 in zip(STAIRS, starts[1:], strict=True):
        use = (t > t0 + settle_s) & (t <= t1)
        out.append((cmd, float(v[use].mean()) if use.any() else math.nan))
    return out


def profiles(folder: Path) -> list[dict]:
    out, summaries = [], {}
    for name in ("sweep", "stairs"):
        path = folder / name / f"{name}_summary.json"
        if not path.is_file():
            out.append(missing(f"{name.upper()}", f"{path} not found"))
            continue
        s = summaries[name] = json.loads(path.read_text())
        out.append(criterion(f"{name.upper()}: falls", float(s["falls"]), 0.0, "<=", f"{len(s['fell_per_world'])} "
                                                                                    "worlds"))
        settle_steps = round(SETTLE_S / hl_period("digit"))
        if s.get("settle_steps") != settle_steps:
            out.append(missing(f"{name.upper()}: settled RMSE", f"settle_steps {s.get('settle_steps')}, expected "
                                                                 f"{settle_steps} (1.5 s)"))
            continue
        longest = max(b[0] - a[0] for a, b in zip(PROFILES[name], PROFILES[name][1:], strict=False))
        if longest <= SETTLE_S + 1e-9:  # SWEEP: every command lasts 1.5 s, so (about) no step is settled
            out.append({"criterion": f"{name.upper()}: settled RMSE, worst world", "measured": math.nan,
                        "bound": 0.2, "kind": "<=", "result": "undefined", "margin": math.nan,
                        "detail": f"each {name.upper()} command lasts {longest:g} s, the {SETTLE_S:g} s settle time: "
                                  f"at most the episode's last step is past it"})
            out.append(criterion(f"{name.upper()}: RMSE over every step, worst world (for reference; not a "
                                 f"criterion)", float(s["speed_rmse_max"]), 0.2, "<="))
            out[-1]["result"] = "info"
            continue
        out.append(criterion(f"{name.upper()}: settled RMSE, worst world", float(s["speed_rmse_settled_max"]), 0.2,
                             "<="))
    csv_path = folder / "stairs" / "stairs.csv"
    if csv_path.is_file() and "stairs" in summaries:
        fell = summaries["stairs"]["fell_per_world"]
        name = "STAIRS: |settled mean v_avg - command|, worst stair"
        if all(fell):  # no world held any stair: not within the bound
            out.append(criterion(name, math.inf, 0.15, "<=", f"every one of {len(fell)} worlds fell"))
        else:
            means = stair_means(csv_path, fell=fell)
            worst = max(means, key=lambda cv: abs(cv[1] - cv[0]) if math.isfinite(cv[1]) else math.inf)
            out.append(criterion(name, abs(worst[1] - worst[0]), 0.15, "<=", f"stair {worst[0]} m/s: {worst[1]:.3f}"
                                 + (f"; {sum(fell)} fallen worlds left out" if any(fell) else "")))
    else:
        out.append(missing("STAIRS: per-stair mean", f"{csv_path} or stairs_summary.json not found"))
    return out


def slope_grid(folder: Path) -> list[dict]:
    path = folder / "slope_grid" / "slope_grid_digit_cells.csv"
    if not path.is_file():
        return [missing("slope grid", f"{path} not found")]
    cells = _rows(path)
    falls = float(np.mean([_f(c["fall_fraction"]) for c in cells]))
    home = [c for c in cells if 0.0 <= _f(c["slope_deg"]) <= 10.0 and _f(c["v_x_d"]) >= 0.0]
    worst, rm = _worst(home, "rmse_vx_mean")
    return cannot_pass([criterion("slope grid: fall fraction, all cells", falls, 0.05, "<=", f"{len(cells)} cells"),
                        criterion("slope grid: v_x RMSE on 0..10 deg with v_x^d >= 0, worst cell", rm, 0.25, "<=",
                                  f"v_x {worst['v_x_d']}, v_y {worst['v_y_d']}, slope {worst['slope_deg']}"
                                  + ("" if math.isfinite(rm) else " (every episode fell)"))],
                       grid_difference(cells, DIGIT_SLOPE_GRID, SLOPE_GRID_EPISODES))


def push_grid(folder: Path, robot: str = "digit", recovery: bool | None = None) -> list[dict]:
    """Survival of the pushed episodes; with `recovery` (Digit's criterion; default: for a robot
    with lateral commands, i.e. a 3D one), also the windowed speed's return to v_d after the short
    pushes."""
    if recovery is None:
        recovery = robot_traits(robot).lateral
    path = folder / "force_push" / f"force_push_{robot}.csv"
    if not path.is_file():
        return [missing("push grid", f"{path} not found")]
    rows = _rows(path)
    difference = grid_difference(rows, PUSH_GRID, what="push grid")
    pushed = [r for r in rows if _f(r["force_n"]) != 0.0]
    ok = float(np.mean([_f(r["survived"]) for r in pushed]))  # an episode without a value makes it nan: missing
    out = [criterion("push grid: survived fraction (0 N left out)", ok, 0.95, ">=", f"{len(pushed)} pushed episodes")]
    if not recovery:
        return cannot_pass(out, difference)
    name = "push grid: |v_avg - v_d| from 3 s after pushes <= 0.5 s, worst episode"
    short = [r for r in pushed if _f(r["duration_s"]) <= 0.5]
    if not short or "v_err_recovered" not in short[0]:
        return cannot_pass(out + [missing(name, "no v_err_recovered column (a push grid from before 2026-12-20)")],
                           difference)
    # a fallen episode has not recovered: it counts as infinitely far from v_d. A survivor without a
    # value (its recovery window did not fit in the episode) is unmeasured: the worst measured one
    # decides a fail; a pass needs every episode measured
    def recovered(r):  # a fall after the survival window is not a recovery either; no survival value: unmeasured
        alive = _f(r["survived"])
        if math.isnan(alive):
            return math.nan
        return math.inf if not alive or math.isfinite(_f(r["t_fall_s"])) else _f(r["v_err_recovered"])
    errs = [recovered(r) for r in short]
    measured = [e for e in errs if not math.isnan(e)]
    unmeasured = len(errs) - len(measured)
    detail = f"{len(short)} pushed episodes of <= 0.5 s"
    if unmeasured:
        detail += f", {unmeasured} survivors unmeasured"
    if not measured:
        return cannot_pass(out + [missing(name, detail)], difference)
    row = criterion(name, max(measured), 0.15, "<=", detail)
    if unmeasured and row["result"] == "pass":
        row["result"] = "missing"
    return cannot_pass(out + [row], difference)


def planar_slope_grid(folder: Path, robot: str) -> list[dict]:
    path = folder / "slope_grid" / f"slope_grid_{robot}_cells.csv"
    if not path.is_file():
        return [missing("slope grid", f"{path} not found")]
    cells = _rows(path)
    near = [c for c in cells if abs(_f(c["slope_deg"])) <= 10.0]
    steep = [c for c in cells if abs(_f(c["slope_deg"])) >= 15.0]

    def fall_fraction(sel):  # over the episodes of the cells (each cell has `episodes` of them)
        n = sum(_f(c["episodes"]) for c in sel)
        return sum(_f(c["fall_fraction"]) * _f(c["episodes"]) for c in sel) / n if n else math.nan

    out = [criterion("slope grid: fall fraction within +/-10 deg", fall_fraction(near), 0.0, "<=",
                     f"{len(near)} cells"),
           criterion("slope grid: fall fraction at +/-15..20 deg", fall_fraction(steep), 0.10, "<=",
                     f"{len(steep)} cells")]
    alive = [c for c in near if math.isfinite(_f(c["rmse_vx_survivors"]))]
    if not alive:
        return out + [missing("slope grid: v_x RMSE within +/-10 deg (surviving episodes)",
                              "every episode within +/-10 deg fell" if near else "no cell within +/-10 deg")]
    pooled = float(np.sqrt(np.mean([_f(c["rmse_vx_survivors"]) ** 2 for c in alive])))
    worst = max(alive, key=lambda c: _f(c["rmse_vx_survivors"]))
    detail = (f"{len(alive)} of {len(near)} cells with a survivor; worst cell {_f(worst['rmse_vx_survivors']):.3f} "
              f"at v_x {worst['v_x_d']}, slope {worst['slope_deg']}")
    out.append(criterion("slope grid: v_x RMSE within +/-10 deg (surviving episodes)", pooled, 0.2, "<=", detail))
    # the criterion is one RMSE over the +/-10 deg cells (unlike Digit's, which is per cell); the worst cell
    # stands beside it, read against the same bound, as information
    above = sum(_f(c["rmse_vx_survivors"]) > 0.2 for c in alive)
    out.append({**criterion("slope grid: v_x RMSE within +/-10 deg, worst cell (for reference; not a criterion)",
                            _f(worst["rmse_vx_survivors"]), 0.2, "<="), "result": "info",
                "detail": f"{above} of {len(alive)} cells above 0.2 m/s"})
    return cannot_pass(out, grid_difference(cells, PLANAR_SLOPE_GRID, SLOPE_GRID_EPISODES))


def speed_tracking(folder: Path) -> list[dict]:
    path = folder / "speed_tracking" / "speed_tracking_rmse.csv"
    if not path.is_file():
        return [missing("SWEEP and AGGRESSIVE under FL and ID-QP", f"{path} not found")]
    rows = _rows(path)
    out = []
    for profile in ("SWEEP", "AGGRESSIVE"):
        for gains in ("high", "low"):
            by = {r["controller"]: r for r in rows if r["profile"] == profile and r["gains"] == gains}
            name = f"{profile}, {gains} gains"
            if set(by) != {"FL", "IDQP"}:
                out.append(missing(name, f"conditions {sorted(by)} in {path.name}, expected FL and IDQP"))
                continue
            fl, qp = by["FL"], by["IDQP"]
            out.append(criterion(f"{name}: falls under FL and ID-QP", _f(fl["falls"]) + _f(qp["falls"]), 0.0, "<=",
                                 f"FL {fl['falls']} / ID-QP {qp['falls']} of {fl['worlds']} worlds"))
            ratio = _f(qp["rmse_settled_mps"]) / _f(fl["rmse_settled_mps"])
            out.append(criterion(f"{name}: ID-QP / FL settled RMSE, worst world", ratio, 1.5, "<=",
                                 f"ID-QP {_f(qp['rmse_settled_mps']):.3f} / FL {_f(fl['rmse_settled_mps']):.3f} m/s"))
    return out


def digit_table(folder: Path) -> list[dict]:
    """Digit's criteria (the module docstring's): command grid, SWEEP / STAIRS, slope grid, pushes."""
    return command_grid(folder) + profiles(folder) + slope_grid(folder) + push_grid(folder, "digit")


def planar_table(folder: Path, robot: str) -> list[dict]:
    """A planar robot's criteria: slope grid to +/-20 deg, pushes (survival only), FL vs ID-QP."""
    return planar_slope_grid(folder, robot) + push_grid(folder, robot, recovery=False) + speed_tracking(folder)


# robot -> its acceptance table (folder -> rows); another registered planar robot (one registered
# at run time) takes planar_table too (table_for)
TABLES = {"digit": digit_table, **{r: functools.partial(planar_table, robot=r) for r in PLANAR}}


def table_for(robot: str):
    """The acceptance table (folder -> rows) of `robot`: TABLES' entry, else planar_table for a
    registered planar robot; ValueError otherwise."""
    if robot in TABLES:
        return TABLES[robot]
    if robot in ROBOT_TRAITS and not ROBOT_TRAITS[robot].lateral:
        return functools.partial(planar_table, robot=robot)
    raise ValueError(f"robot must be one of {sorted(TABLES)} or another registered planar robot (its acceptance "
                     f"table), got {robot!r}")


def checkpoints_of(folder: Path) -> tuple[set[str], set[str]]:
    """The checkpoints the folder's evaluations name: their file names (the CSVs' `checkpoint`
    column, the summaries' `checkpoint`) and the sha256 prefixes the CSVs record."""
    names, shas = set(), set()
    for path in folder.rglob("*.csv"):
        if path.name == "acceptance.csv":
            continue
        for r in _rows(path):
            if r.get("checkpoint"):
                names.add(Path(r["checkpoint"]).name)
            if r.get("checkpoint_sha256"):
                shas.add(r["checkpoint_sha256"][:12])
    for path in folder.rglob("*_summary.json"):
        if ck := json.loads(path.read_text()).get("checkpoint"):
            names.add(Path(ck).name)
    return names, shas


def table(folder: Path, robot: str) -> list[dict]:
    """The acceptance rows of one folder (one checkpoint on one held-out seed); evaluations of more
    than one checkpoint in it cannot pass (cannot_pass's rule)."""
    names, shas = checkpoints_of(folder)
    mixed = (f"the evaluations name {len(names)} checkpoints {sorted(names)}" if len(names) > 1 else
             f"the evaluations hold {len(shas)} checkpoint sha256 prefixes {sorted(shas)}" if len(shas) > 1 else "")
    return cannot_pass(table_for(robot)(folder), mixed)


def over_seeds(tables: list[list[dict]], names: list[str]) -> list[dict]:
    """Each criterion's mean over the seeds' tables (matched by criterion name, in the order they
    first appear), judged against its bound, with the per-seed values and their range; missing
    where any seed's value is missing or a seed's table lacks the criterion (e.g. an absent
    evaluation, listed under its own name). 'undefined' and 'info' rows keep their result."""
    order = list(dict.fromkeys(r["criterion"] for rows in tables for r in rows))
    by_seed = [{r["criterion"]: r for r in rows} for rows in tables]
    out = []
    for name in order:
        rows = [t.get(name) or missing(name, "not in this seed's table") for t in by_seed]
        first = rows[0]  # read only when no seed is missing
        vals = [float(r["measured"]) for r in rows]
        per_seed = "; ".join(f"{n}: {v:.4g}" for n, v in zip(names, vals, strict=True))
        if any(r["result"] == "missing" for r in rows):
            row = missing(name, "missing for " + ", ".join(
                n for n, r in zip(names, rows, strict=True) if r["result"] == "missing"))
        elif first["result"] in ("undefined", "info"):
            row = {**first, "measured": float(np.mean(vals)) if not any(math.isnan(v) for v in vals) else math.nan}
        else:
            row = criterion(name, float(np.mean(vals)), float(first["bound"]), first["kind"])
        finite = [v for v in vals if not math.isnan(v)]
        out.append({**row, "seeds": len(rows), "per_seed": per_seed,
                    "seed_min": min(finite) if finite else math.nan, "seed_max": max(finite) if finite else math.nan,
                    "detail": row["detail"] or f"mean over {len(rows)} seeds"})
    return out


def _print(rows: list[dict]) -> None:
    for r in rows:
        spread = f" [seeds {r['seed_min']:.3f}..{r['seed_max']:.3f}]" if r.get("seeds", 1) > 1 else ""
        print(f"{r['result']:>9}  {r['criterion']}: {r['measured']:.3f} (bound {r['bound']:.3f}, margin "
              f"{r['margin']:+.3f}){spread} {r['detail']}")


def main(cfg: Config) -> list[dict]:
    """Writes <folder>/acceptance.csv per folder and, for several, the table over the seeds;
    returns the rows of the one folder, or those over the seeds."""
    folders = [Path(f) for f in cfg.folders]
    tables = []
    for folder in folders:
        rows = table(folder, cfg.robot)
        write_table(folder / "acceptance.csv" if len(folders) > 1 or cfg.out is None else cfg.out, rows)
        tables.append(rows)
    if len(folders) == 1:
        _print(tables[0])
        return tables[0]
    seen: dict[str, Path] = {}
    for folder in folders:  # the mean is over training seeds: one checkpoint per folder, each its own
        for sha in checkpoints_of(folder)[1]:
            if sha in seen:
                raise ValueError(f"folders {seen[sha]} and {folder} evaluate the same checkpoint (sha256 {sha}...): "
                                 "the mean over seeds is over training seeds, one folder per seed's checkpoint")
            seen[sha] = folder
    rows = over_seeds(tables, [f.name for f in folders])
    write_table(cfg.out or folders[0].parent / "acceptance_mean.csv", rows)
    _print(rows)
    return rows


if __name__ == "__main__":
    main(tyro.cli(Config, description=__doc__))
