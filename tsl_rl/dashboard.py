"""The W&B workspace of tsl-rl training runs, built from the committed definition
`docs/wandb_workspace.json` with wandb-workspaces (the `dashboard` extra).

    python -m tsl_rl.dashboard --entity <you> --project tsl-rl            # print what it would build
    python -m tsl_rl.dashboard --entity <you> --project tsl-rl --save     # create it (online, API key)

The definition lists sections of line plots against the trainer's step (samples), plus the
evaluation's video (media browser) and per-world table; every key is one the trainer logs
(`train/<metrics.csv column>`, `eval/<eval.csv column>`, and the eval_fn's `video/<name>` and
`table/<name>` as `eval/<name>`; tests check them against short training runs). Offline runs
(`WANDB_MODE=offline`, the default) upload later with `wandb sync runs/<run>/wandb/offline-run-*`;
the workspace then shows them.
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
            if p.get("kind", "line") not in PANEL_KINDS:
                raise ValueError(f"{path}: panel {p['title']!r} has kind {p['kind']!r}; expected one of {PANEL_KINDS}")
            if p.get("kind") == "table" and len(p["y"]) != 1:
                raise ValueError(f"{path}: table panel {p['title']!r} shows one table, got {p['y']}")
    return d


PANEL_KINDS = ("line", "media", "table")  # a panel's "kind" (default line): line plot, media browser, table


def metric_keys(defn: dict, kind: str = "line") -> set[str]:
    """Every logged key the definition shows in panels of `kind` (line: scalars; media: videos;
    table: W&B tables)."""
    return {y for s in defn["sections"] for p in s["panels"] if p.get("kind", "line") == kind for y in p["y"]}


def build_workspace(defn: dict, entity: str, project: str):
    """wandb_workspaces Workspace for `entity/project` (nothing is sent until .save())."""
    import wandb_workspaces.reports.v2 as wr  # noqa: PLC0415  (optional: the dashboard extra)
    import wandb_workspaces.workspaces as ws  # noqa: PLC0415

    def panel(p):
        kind = p.get("kind", "line")
        if kind == "media":
            return wr.MediaBrowser(title=p["title"], media_keys=list(p["y"]), mode="gallery", gallery_axis="step")
        if kind == "table":
            return wr.WeavePanelSummaryTable(table_name=p["y"][0])
        return wr.LinePlot(title=p["title"], x=defn["x"], y=list(p["y"]), title_x=defn.get("x_title", defn["x"]))

    sections = [ws.Section(name=s["name"], is_open=bool(s.get("open", False)), panels=[panel(p) for p in s["panels"]])
                for s in defn["sections"]]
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
