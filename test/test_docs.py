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


def _layout_entries() -> list[str]:
    """The paths docs/layout.md's tree names (one entry per line, nested by two spaces; lines
    indented to the description column continue the entry above)."""
    text = (REPO / "docs" / "layout.md").read_text()
    tree = text.split("```\n")[1]
    stack: list[str] = []
    paths = []
    for line in tree.splitlines():
        indent = len(line) - len(line.lstrip(" "))
        if not line.strip() or indent >= 30:
            continue
        depth, name = indent // 2, line.split()[0]
        stack[depth:] = [name.rstrip("/")]
        paths.append("/".join(stack))
    return paths


def test_the_layout_tree_names_every_module_and_nothing_else():
    entries = _layout_entries()
    missing = [p for p in entries if not (REPO / p).exists()]
    assert not missing, f"docs/layout.md names what does not exist: {missing}"
    modules = [str(p.relative_to(REPO)) for pkg in ("plant_sim", "robotctl_ros")
               for p in (REPO / pkg).rglob("*.py") if p.name != "__init__.py"]
    packages = [str(p.parent.relative_to(REPO)) for pkg in ("plant_sim", "robotctl_ros")
                for p in (REPO / pkg).rglob("__init__.py")]
    top = [p.name for p in REPO.iterdir() if p.is_dir() and p.name not in {
        ".git", ".venv", ".venv-oldest", "build", "install", "log"} and (
            not p.name.startswith(".") or p.name == ".ci") and not p.name.endswith(
                ".egg-info") and not p.name.startswith("__")]
    unlisted = sorted(set(modules + packages + top) - set(entries))
    assert not unlisted, f"docs/layout.md does not list: {unlisted}"


EXTENSION_API = {"robotctl_ros.control.base:ControlLaw": ("Parameters", "Attributes", "Methods",
                                                          "Examples"),
                 "plant_sim.plants.base:Plant": ("Parameters", "Attributes", "Methods",
                                                 "Examples"),
                 "robotctl_ros.reference.base:Reference": ("Parameters", "Attributes",
                                                           "Methods", "Examples"),
                 "robotctl_ros.observers.base:Observer": ("Attributes", "Methods"),
                 "robotctl_ros.hardware.interface:HardwareInterface": ("Attributes", "Methods",
                                                                       "Examples")}


@pytest.mark.parametrize("target", sorted(EXTENSION_API))
def test_the_extension_api_has_numpydoc_sections(target):
    import importlib
    import inspect
    module, name = target.split(":")
    doc = inspect.cleandoc(getattr(importlib.import_module(module), name).__doc__)
    for section in EXTENSION_API[target]:
        assert f"\n{section}\n{'-' * len(section)}\n" in doc, f"{target}: no '{section}' section"
    # every name a Methods section lists is a method of the class
    methods = doc.split("\nMethods\n-------\n")[1].split("\n\n")[0] if "Methods" in doc else ""
    cls = getattr(importlib.import_module(module), name)
    for line in methods.splitlines():
        if line and not line.startswith(" "):
            assert hasattr(cls, line.split("(")[0]), f"{target}: no method {line}"
