"""The documentation stands on its own: every relative link in the Markdown files resolves
inside the repository, nothing points at material outside it, and the README stays short."""
from __future__ import annotations

import re

import pytest

from conftest import REPO

DOCS = sorted([REPO / "README.md", *(REPO / "docs").rglob("*.md")])
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(REPO)))
def test_every_relative_link_resolves(doc):
    for target in LINK.findall(doc.read_text()):
        if re.match(r"[a-z]+://", target):
            continue
        path = (doc.parent / target).resolve()
        assert path.exists(), f"{doc.relative_to(REPO)}: link to {target} (no such file)"
        assert REPO in path.parents, f"{doc.relative_to(REPO)}: {target} is outside the repository"


def test_nothing_points_outside_the_repository():
    texts = [*DOCS, *(REPO / "config").glob("*.yaml"), *(REPO / "robotctl_ros").rglob("*.py"),
             *(REPO / "plant_sim").rglob("*.py"), *(REPO / "test").glob("*.py")]
    outside = ("../" + "shared", "models " + "file")     # (spelt so that this file passes)
    for path in texts:
        text = " ".join(path.read_text().replace("#", " ").split())   # (across line breaks)
        for phrase in outside:
            assert phrase not in text, f"{path.relative_to(REPO)} mentions {phrase!r}"


def test_the_readme_fits_a_first_read():
    assert len((REPO / "README.md").read_bytes()) < 15_000
