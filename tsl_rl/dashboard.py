"""The W&B workspace of tsl-rl training runs, built from the committed definition
`docs/wandb_workspace.json` with wandb-workspaces (the `dashboard` extra).

    python -m tsl_rl.dashboard --entity <you> --project tsl-rl            # print what it would build
    python -m tsl_rl.dashboard --entity <you> --project tsl-rl --save     # create it (online, API key)

The definition lists sections of line plots against the trainer's step (samples); every key is
one the trainer logs (`train/<metrics.csv column>`, `eval/<eval.csv column>`; tests check them
against a short training run). Offline runs (`WANDB_MODE=offline`, the default) upload later with
`wandb sync runs/<run>/wandb/offline-run-*`; the workspace then shows them.
"""

import argparse
import json
from pathlib import Path

DEFINITION = Path(__file__).resolve().parents[1] / "docs" / "wandb_workspace.json"


def load_definition(path=DEFINITION) -> dict:
    """The definition as a dict; ValueError names a malformed section or panel."""
    d = json.loads(Path(path).read_text())
    for key in ("name", "x", "sections"):
        if key not in d:
            raise ValueError(f"{path}: workspace definition needs {key!r}")
    for s in d["sections"]:
        if not s.get("name") or not s.get("panels"):
            raise ValueError(f"{path}: section {s!r} needs a name and panels")
        for p in s["panels"]:
            if not p.get("title") or not p.get("y"):
                raise ValueError(f"{path}: panel {p!r} in section {s['name']!r} needs a title and y keys")
    return d


def metric_keys(defn: dict) -> set[str]:
    """Every logged key the definition plots."""
    return {y for s in defn["sections"] for p in s["panels"] for y in p["y"]}


def build_workspace(defn: dict, entity: str, project: str):
    """wandb_workspaces Workspace for `entity/project` (nothing is sent until .save())."""
    import wandb_workspaces.reports.v2 as wr  # noqa: PLC0415  (optional: the dashboard extra)
    import wandb_workspaces.workspaces as ws  # noqa: PLC0415

    sections = [ws.Section(name=s["name"], is_open=bool(s.get("open", False)), panels=[
        wr.LinePlot(title=p["title"], x=defn["x"], y=list(p["y"]), title_x=defn.get("x_title", defn["x"]))
        for p in s["panels"]]) for s in defn["sections"]]
    return ws.Workspace(entity=entity, project=project, name=defn["name"], sections=sections)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--entity", required=True)
    ap.add_argument("--project", default="tsl-rl")
    ap.add_argument("--definition", default=str(DEFINITION))
    ap.add_argument("--save", action="store_true", help="create the workspace on W&B (needs network and a key)")
    args = ap.parse_args(argv)
    defn = load_definition(args.definition)
    w = build_workspace(defn, args.entity, args.project)
    w._to_model()  # validates the whole view offline
    for s in defn["sections"]:
        print(f"{s['name']}: " + "; ".join(p["title"] for p in s["panels"]))
    if args.save:
        w.save()
        print(w.url)


if __name__ == "__main__":
    main()
