"""The documents match the code: the config reference is the dataclasses' own, every citation
of a design or format section resolves to a heading in the repository, and the README stays a
front page."""

import re
from pathlib import Path

from feaso_jax import config

ROOT = Path(__file__).parents[1]


def test_config_reference_is_generated_from_the_dataclasses():
    text = (ROOT / "docs" / "config.md").read_text()
    block = text.split("<!-- generated: python -m feaso_jax.config -->\n", 1)[1].split("<!-- end generated -->", 1)[0]
    assert block == config.reference_markdown(), "docs/config.md is stale: regenerate it with python -m feaso_jax.config"


CITATION = re.compile(r"(docs/[\w-]+\.md) §(\d+(?:\.\d+)?)")


def _sources():
    for pattern in ("feaso_jax/**/*.py", "tests/*.py", "perf/*.py", "docs/*.md", "README.md", "experiments/*.toml", "examples/*.py"):
        yield from ROOT.glob(pattern)


def test_every_section_citation_resolves():
    missing = []
    for path in _sources():
        for doc, section in CITATION.findall(path.read_text()):
            target = ROOT / doc
            headings = target.read_text() if target.exists() else ""
            if not re.search(rf"^#+ §{re.escape(section)}[. ]", headings, re.M):
                missing.append(f"{path.relative_to(ROOT)} cites {doc} §{section}")
    assert not missing, "\n".join(missing)


def test_no_citation_of_documents_outside_the_repository():
    stale = [f"{p.relative_to(ROOT)}: {m}" for p in _sources() if p.name != "test_docs.py"
             for m in re.findall(r"(?<![\w/])(?:design\.md|reference/[\w-]+\.md)", p.read_text())]
    assert not stale, "\n".join(stale)


def test_readme_is_a_front_page_with_the_two_commands():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 200
    assert lines[3].startswith("python3 -m venv .venv") and lines[4] == "python -m pytest"
    assert (ROOT / ".ci" / "run").read_text().strip().endswith("python -m pytest")


PATH_IN_DOCS = re.compile(r"`((?:feaso_jax/)?(?:[a-z_]+/)*[a-z_0-9]+\.(?:py|toml|json|md|cpp|sh|txt))(?::[A-Za-z_.]+)?")
PACKAGES = ("engine", "ea", "teams", "logs", "config", "evaluation", "evolution", "studies", "cli", "strategies", "experiments")


def _exists(path: str) -> bool:
    """A path as the docs write it: from the repository's root, from the package's, or from one of
    its subpackages (``studies/scout.py``)."""
    return any((base / path).exists() for base in (ROOT, ROOT / "feaso_jax", ROOT / "docs"))


def test_every_file_the_docs_name_exists():
    """A module, script, config or test named in the README or docs/ is in the tree: the docs
    move when the code does."""
    missing = []
    for doc in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for m in PATH_IN_DOCS.finditer(doc.read_text()):
            path = m.group(1)
            if "/" in path and path.split("/")[0] in (*PACKAGES, "feaso_jax", "perf", "tests", "examples", "docs", "notebooks") \
                    and not _exists(path):
                missing.append(f"{doc.relative_to(ROOT)}: {path}")
    assert not missing, "the docs name files that are not there:\n" + "\n".join(sorted(set(missing)))


def test_the_readme_layout_names_every_package():
    """The README's layout block lists every subpackage of feaso_jax (and design.md names each)."""
    readme, design = (ROOT / "README.md").read_text(), (ROOT / "docs" / "design.md").read_text()
    layout = readme.split("## Layout", 1)[1].split("```", 2)[1]
    packages = sorted(p.name for p in (ROOT / "feaso_jax").iterdir() if (p / "__init__.py").exists() and p.name != "examples")
    assert not [p for p in packages if f"feaso_jax/{p}/" not in layout], packages
    assert not [p for p in packages if f"feaso_jax/{p}" not in design and f"`{p}/" not in design], packages
