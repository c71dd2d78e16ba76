"""Every recipe's --help shows its module docstring (usage lines included), and the docstrings
name only files that exist in the repository (no paths outside it, no stale names)."""

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CLI_CALLS = ("tyro.cli", "preset_cli", "tyro.extras.overridable_config_cli")
RECIPES = sorted(p for p in (ROOT / "recipes").glob("*.py") if p.stem != "task_space_ppo"
                 and any(f"{c}(" in p.read_text() for c in CLI_CALLS))
# repository-relative file names a docstring may cite: dir/.../name.ext
DIRS = "bench|cluster|docs|envs|recipes|results|tests|tsl_rl"
PATH_RE = re.compile(rf"(?<![\w./<-])((?:{DIRS})/[\w./-]*\w\.(?:py|md|json|csv|xml|yaml|sh))\b")


@pytest.mark.parametrize("recipe", RECIPES, ids=lambda p: p.stem)
def test_recipe_docstring_is_its_help(recipe):
    tree = ast.parse(recipe.read_text())
    doc = ast.get_docstring(tree)
    last = doc.rstrip().splitlines()[-1].strip() if doc else ""
    assert last.endswith((".", ")", ":")) or last.startswith("python "), f"{recipe.name}: docstring missing or cut off"
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and ast.unparse(n.func) in CLI_CALLS]
    assert calls, recipe.name
    for call in calls:
        desc = {k.arg: ast.unparse(k.value) for k in call.keywords}.get("description", "")
        assert desc.startswith("__doc__"), f"{recipe.name}: tyro.cli without description=__doc__"
    assert "../" not in doc, f"{recipe.name} cites a file outside the repository"
    missing = [p for p in PATH_RE.findall(doc) if "*" not in p and not (ROOT / p).exists()]
    assert not missing, f"{recipe.name} cites files that do not exist: {missing}"


def _help(*argv) -> str:
    out = subprocess.run([sys.executable, *argv, "--help"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout


def test_help_prints_usage_lines():
    out = _help("recipes/fig_slope_grid.py")
    assert "python recipes/fig_slope_grid.py --robot digit" in out and "--replot" in out
    out = _help("recipes/rabbit_ppo.py")  # tyro subcommands: the docstring and each preset's line
    assert "python recipes/rabbit_ppo.py --preset default --resume" in out and "paper's speed-reward width" in out
