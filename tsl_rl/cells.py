"""Scenario grids run cell by cell in worker processes, with a resumable cache of finished cells."""

import json
import multiprocessing as mp
from pathlib import Path

import torch

from tsl_rl.io import atomic_write_text


def _init_cell_worker() -> None:
    torch.set_num_threads(1)


def run_cells(fn, cells: list[dict], workers: int = 1, cache=None, key: dict | None = None,
              on_done=None) -> list:
    """fn(**cell) for every cell of a scenario grid, in `workers` processes; results in cell order.

    fn must be a module-level function returning JSON-serializable results (rows of scalars; nan
    allowed). Each cell must be independent of the others (its own env and seed), so the results
    do not depend on `workers` or on the order cells finish. With `cache` (a path), every finished
    cell's result is kept there (JSON lines, full float precision, rewritten atomically) under
    `key` (the grid's settings and checkpoint hash): a rerun with the same key skips the cells
    already done, so an interrupted grid resumes where it stopped and ends with exactly the
    results of an uninterrupted run. A cache written under another key is an error that names it.
    on_done(index, cell, result), if given, runs in this process as each cell finishes."""
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    key = json.loads(json.dumps(key or {}))
    done: dict[int, object] = {}
    if cache is not None and Path(cache).exists():
        lines = Path(cache).read_text().splitlines()
        head = json.loads(lines[0]) if lines else {}
        if head.get("key") != key:
            raise ValueError(f"cache {cache} was written for other settings ({head.get('key')}), not {key}; "
                             f"delete it or write to another folder")
        for line in lines[1:]:
            rec = json.loads(line)
            if rec["cell"] == json.loads(json.dumps(cells[rec["index"]])):
                done[rec["index"]] = rec["result"]

    def keep(i, result):
        done[i] = result
        if on_done is not None:
            on_done(i, cells[i], result)
        if cache is not None:
            text = "\n".join([json.dumps({"key": key})] + [json.dumps({"index": j, "cell": cells[j], "result": done[j]})
                                                          for j in sorted(done)])
            atomic_write_text(cache, text + "\n")

    todo = [i for i in range(len(cells)) if i not in done]
    if workers == 1 or len(todo) <= 1:
        for i in todo:
            keep(i, json.loads(json.dumps(fn(**cells[i]))))  # the cache's own round trip: same values either way
    else:
        with mp.get_context("spawn").Pool(min(workers, len(todo)), initializer=_init_cell_worker) as pool:
            pending = {i: pool.apply_async(fn, (), cells[i]) for i in todo}
            while pending:
                for i in [i for i, r in pending.items() if r.ready()]:
                    keep(i, json.loads(json.dumps(pending.pop(i).get())))
                if pending:
                    next(iter(pending.values())).wait(0.5)
    return [done[i] for i in range(len(cells))]
