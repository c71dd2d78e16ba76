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


def test_docs_reliability_md_table_is_generated_from_the_tests_fault_markers():
    """The fault table is the tests' `fault` markers, rendered (tests/reliability_doc.py): a test that
    changes what a fault does changes its marker, and the page must be regenerated with it."""
    from tests import reliability_doc

    rows = reliability_doc.collect()
    assert len(rows) >= 20 and all(r.tests for r in rows)
    page = reliability_doc.PAGE.read_text()
    assert reliability_doc.render(page, rows) == page, "docs/reliability.md is stale: python tests/reliability_doc.py"


def test_reliability_doc_refuses_a_fault_without_its_text(tmp_path):
    import pytest

    from tests import reliability_doc

    (tmp_path / "test_faults.py").write_text('import pytest\n\n@pytest.mark.fault("orphan", note="x")\n'
                                             'def test_x():\n    pass\n')
    with pytest.raises(ValueError, match="orphan"):
        reliability_doc.collect(tmp_path)


def test_readme_and_docs_cite_only_files_in_the_repository():
    """README.md and docs/*.md name files by repository path: each must exist (a renamed module or
    a launch script that was never committed is caught), and none may point outside the repository."""
    root = Path(__file__).resolve().parents[1]
    dirs = "bench|cluster|docs|envs|recipes|results|tests|tsl_rl"
    cited = re.compile(rf"`((?:{dirs})/[\w./-]*\w\.(?:py|md|json|csv|xml|yaml|sh|c|cpp|png))`")
    for page in [root / "README.md", *sorted((root / "docs").glob("*.md"))]:
        text = page.read_text()
        # relative links (docs/results.md's ../results/...) must resolve inside the repository
        outside = [p for p in re.findall(r"(?:\.\./)+[\w./-]+", text)
                   if not (page.parent / p).resolve().is_relative_to(root)]
        assert not outside, f"{page.name} points outside the repository: {outside}"
        missing = sorted({p for p in cited.findall(text) if "<" not in p and not (root / p).exists()})
        assert not missing, f"{page.name} cites files that do not exist: {missing}"
