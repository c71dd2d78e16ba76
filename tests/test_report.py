"""Figure runs reach an offline W&B run directory: scalars, image, table and video files."""

import csv

import numpy as np
from PIL import Image

from tsl_rl.report import log_figure_run


def test_offline_run_holds_scalars_image_table_and_video(tmp_path):
    png, gif, table = tmp_path / "fig.png", tmp_path / "roll.gif", tmp_path / "t.csv"
    Image.fromarray(np.zeros((16, 16, 3), dtype=np.uint8)).save(png)
    frames = [Image.fromarray(np.full((16, 16, 3), 40 * k, dtype=np.uint8)) for k in range(4)]
    frames[0].save(gif, save_all=True, append_images=frames[1:], duration=30)
    with table.open("w", newline="") as f:
        csv.writer(f).writerows([["a", "b"], [1, 2.5]])
    files = log_figure_run("unit", {"x": 1}, {"score": 0.5}, {"fig": png}, {"tab": table},
                           wandb_dir=str(tmp_path / "wb"), videos={"roll": gif})
    run_dir = next((tmp_path / "wb" / "wandb").glob("offline-run-*"))
    assert str(run_dir) in files
    media = {p.suffix for p in (run_dir / "files" / "media").rglob("*") if p.is_file()}
    assert {".png", ".gif"} <= media
    assert list((run_dir / "files" / "media" / "table").glob("tab_*.table.json"))
    assert list(run_dir.glob("*.wandb"))  # the history that `wandb sync` uploads
