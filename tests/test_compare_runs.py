"""scripts/digit_ppo/compare_runs.py: two runs' training batches and evaluations at equal iterations."""

import csv
import importlib.util
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "digit_ppo" / "compare_runs.py"


def _load():
    spec = importlib.util.spec_from_file_location("compare_runs", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _write_run(run_dir: Path, iterations: int, episode_length: float) -> None:
    run_dir.mkdir()
    with (run_dir / "metrics.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["iteration", "frames", "episode_length", "speed_abs_err", "falls"])
        for i in range(1, iterations + 1):
            w.writerow([i, 100 * i, episode_length + i, 0.5, 2])
    with (run_dir / "eval.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["iteration", "falls", "speed_rmse_settled", "speed_rmse_penalized"])
        for i in range(10, iterations + 1, 10):
            w.writerow([i, i // 10, 0.25, 0.5])


def test_windows_cover_the_same_iterations_and_leave_out_unfinished_ones(tmp_path, capsys):
    _write_run(tmp_path / "a", 40, 100.0)
    _write_run(tmp_path / "b", 30, 200.0)
    _load().main(["--window", "20", f"a={tmp_path / 'a'}", f"b={tmp_path / 'b'}"])
    rows = [line.split(" | ") for line in capsys.readouterr().out.splitlines()[1:]]
    assert [(r[0], r[1]) for r in rows] == [("1-20", "a"), ("1-20", "b"), ("21-40", "a")]
    assert rows[0][2:5] == ["2000", "110", "0.500"]  # samples at the window's end, mean episode length 100 + 10.5
    assert rows[1][3] == "210"
    assert rows[2][6] == "30: 3, 0.25, 0.50; 40: 4, 0.25, 0.50"


@pytest.mark.parametrize("argv, message", [
    (["nodir"], "expected NAME=DIR"),
    (["a=/no/such/run"], "metrics.csv: no such file"),
    (["--window", "0", "a=x"], "--window 0"),
])
def test_bad_input_names_the_value(argv, message):
    with pytest.raises(SystemExit, match=message):
        _load().main(argv)
