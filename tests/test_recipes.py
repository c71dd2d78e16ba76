import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "recipes"))

import alip_walk  # noqa: E402


def test_alip_walk_smoke(tmp_path):
    summary = alip_walk.main(alip_walk.Config(robot="walker2d", speed=0.25, worlds=1, steps=20, out=tmp_path))
    assert summary["falls"] == 0 and summary["hl_steps"] == 20
    csv = (tmp_path / "alip_walk_walker2d_+0.25.csv").read_text().splitlines()
    assert csv[0].startswith("t_s,v_cmd") and len(csv) == 21
    assert (tmp_path / "alip_walk_walker2d_+0.25.png").stat().st_size > 1000
