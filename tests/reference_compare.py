"""Comparison of a regenerated reference gait with the committed one."""

import numpy as np

from envs.reference_gait import load_reference, reference_path


def assert_regenerates(robot: str, tmp_path, atol: float, atol_qvel: float | None = None,
                       speed: float | None = None) -> None:
    """The script is deterministic (two runs here: the same bytes), and its output matches the
    committed file (the single reference, or the per-speed cycle at `speed`): bit for bit on the
    machine type that made it; elsewhere (another CPU's floating-point rounding in MuJoCo /
    pinocchio) the same header, the positions within atol and the velocities within atol_qvel
    (default atol)."""
    import make_reference_gait  # noqa: PLC0415

    cfg = make_reference_gait.Config(robot=robot)
    from envs import ROBOT_TRAITS  # noqa: PLC0415

    v = ROBOT_TRAITS[robot].reference_gait_speed if speed is None else speed
    paths = []
    for name in ("a.csv", "b.csv"):
        text = make_reference_gait.record(robot, v, cfg.seconds, cfg.samples)
        paths.append(tmp_path / name)
        paths[-1].write_text(text)
    first, second = paths
    assert first.read_bytes() == second.read_bytes()
    committed = reference_path(robot, speed)
    if first.read_bytes() == committed.read_bytes():
        return
    new, old = load_reference(robot, first), load_reference(robot, committed)
    assert (new.speed_command, new.qpos.shape, new.qvel.shape) == (old.speed_command, old.qpos.shape, old.qvel.shape)
    assert abs(new.speed - old.speed) < atol and abs(new.cycle_duration - old.cycle_duration) < 1e-9
    dq, dv = np.abs(new.qpos - old.qpos).max(), np.abs(new.qvel - old.qvel).max()
    assert dq <= atol and dv <= (atol if atol_qvel is None else atol_qvel), (dq, dv)
