"""Comparison of a regenerated reference gait with the committed one."""

import numpy as np

from envs.reference_gait import load_reference, reference_path


def assert_regenerates(robot: str, tmp_path, atol: float, atol_qvel: float | None = None) -> None:
    """The script is deterministic (two runs here: the same bytes), and its output matches the
    committed file: bit for bit on the machine type that made it; elsewhere (another CPU's
    floating-point rounding in MuJoCo / pinocchio) the same header, the positions within atol and
    the velocities within atol_qvel (default atol)."""
    import make_reference_gait  # noqa: PLC0415

    first = make_reference_gait.main(make_reference_gait.Config(robot=robot, out=tmp_path / "a.csv"))
    second = make_reference_gait.main(make_reference_gait.Config(robot=robot, out=tmp_path / "b.csv"))
    assert first.read_bytes() == second.read_bytes()
    if first.read_bytes() == reference_path(robot).read_bytes():
        return
    new, old = load_reference(robot, first), load_reference(robot, reference_path(robot))
    assert (new.speed_command, new.qpos.shape, new.qvel.shape) == (old.speed_command, old.qpos.shape, old.qvel.shape)
    assert abs(new.speed - old.speed) < atol and abs(new.cycle_duration - old.cycle_duration) < 1e-9
    dq, dv = np.abs(new.qpos - old.qpos).max(), np.abs(new.qvel - old.qvel).max()
    assert dq <= atol and dv <= (atol if atol_qvel is None else atol_qvel), (dq, dv)
