"""The docs point at things that exist."""

import re
from pathlib import Path


def test_every_test_docs_reliability_md_names_exists():
    """docs/reliability.md maps each fault to the test that shows it: a renamed or removed test
    must not leave the page pointing at nothing."""
    root = Path(__file__).resolve().parents[1]
    text = (root / "docs" / "reliability.md").read_text()
    sources = {p.name: p.read_text() for p in (root / "tests").glob("test_*.py")}
    named = set(re.findall(r"(test_[a-z0-9_]+\.py)::(_?[a-z0-9_]+)", text))
    bare = set(re.findall(r"(?:`|::)(test_[a-z0-9_]+)\b(?!\.py)", text)) - {n for _, n in named}
    assert len(named) >= 20
    for file, name in sorted(named):
        assert file in sources, file
        assert re.search(rf"^def {name}\(", sources[file], re.M), f"{file}::{name}"
    for name in sorted(bare):
        assert any(re.search(rf"^def {name}\(", src, re.M) for src in sources.values()), name
