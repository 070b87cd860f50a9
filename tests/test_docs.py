"""The documentation stands alone: no file of the project points outside the repository for the model, and
every `docs/<page>.md#<anchor>` reference names a heading of that page.

Needs only git and the work tree (not the built package).
"""

from __future__ import annotations

import re
import subprocess
import unicodedata
from functools import lru_cache
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

# Spelled in pieces so that this file does not name them itself.
FORBIDDEN = ("MODEL" + ".md", "RL_" + "INTERFACE", ".." + "/shared")

# Never project files, even where a checkout does not ignore them.
SKIPPED_DIRS = (".venv", "target", "build")

# `docs/model.md#frames-and-signs`; the anchor is taken as written, so a wrong case or a stray character fails.
REFERENCE = re.compile(r"docs/([\w./-]+?\.md)#([\w-]+)")
HEADING = re.compile(r"^(#{1,6})\s+(.+?)\s*#*\s*$")
FENCE = re.compile(r"^\s*(```|~~~)")
# An in-page link of a docs page: `[text](#anchor)`.
IN_PAGE_LINK = re.compile(r"\]\(#([^)\s]+)\)")


@lru_cache(maxsize=None)
def project_files() -> tuple[Path, ...]:
    """Tracked files, and files not yet added that git does not ignore (a new page or test), text only."""
    listed = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=REPO, capture_output=True, check=True,
    ).stdout.decode("utf-8", "surrogateescape")
    files = []
    for name in sorted(set(filter(None, listed.split("\0")))):
        if name.split("/")[0] in SKIPPED_DIRS or "/target/" in name or "/build/" in name:
            continue
        path = REPO / name
        if path.is_file() and not path.is_symlink():
            files.append(path)
    return tuple(files)


@lru_cache(maxsize=None)
def text_of(path: Path) -> str | None:
    """The file's text, or None for a binary file (a NUL byte, or not UTF-8)."""
    data = path.read_bytes()
    if b"\0" in data[:8192]:
        return None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return None


def slugify(text: str) -> str:
    """MkDocs' default heading anchor (Python-Markdown's toc `slugify`): to ASCII, drop every character but
    word characters, spaces and hyphens, lowercase, and join the words with hyphens."""
    text = re.sub(r"[`*]", "", text)  # inline code and emphasis marks are not part of the rendered text
    text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode("ascii")
    text = re.sub(r"[^\w\s-]", "", text).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


def anchors_of(page: Path) -> set[str]:
    """The anchors MkDocs makes for a page's headings (fenced code skipped; repeated slugs get _1, _2 ...)."""
    anchors: set[str] = set()
    in_fence = False
    for line in page.read_text(encoding="utf-8").splitlines():
        if FENCE.match(line):
            in_fence = not in_fence
            continue
        match = None if in_fence else HEADING.match(line)
        if match:
            slug = slugify(match.group(2))
            unique, k = slug, 0
            while unique in anchors:
                k += 1
                unique = f"{slug}_{k}"
            anchors.add(unique)
    return anchors


def test_the_project_names_no_file_outside_it():
    offenders = []
    for path in project_files():
        text = text_of(path)
        if text is None:
            continue
        for number, line in enumerate(text.splitlines(), 1):
            for name in FORBIDDEN:
                if name in line:
                    offenders.append(f"{path.relative_to(REPO)}:{number}: {name}")
    assert not offenders, "references to files outside the repository:\n" + "\n".join(offenders)


def test_the_model_page_exists_with_its_sections():
    page = REPO / "docs" / "model.md"
    assert page.is_file()
    anchors = anchors_of(page)
    for section in ("frames-and-signs", "miner-body", "pipeline-structure", "mining-ship", "coupled-system"):
        assert section in anchors, f"docs/model.md has no section #{section}: {sorted(anchors)}"


def test_every_docs_anchor_reference_names_a_heading():
    references: dict[str, list[tuple[str, str]]] = {}
    for path in project_files():
        text = text_of(path)
        if text is None:
            continue
        for number, line in enumerate(text.splitlines(), 1):
            for page, anchor in REFERENCE.findall(line):
                references.setdefault(page, []).append((f"{path.relative_to(REPO)}:{number}", anchor))
    assert "model.md" in references, "no file cites docs/model.md"
    broken = []
    for page, cited in sorted(references.items()):
        target = REPO / "docs" / page
        if not target.is_file():
            broken += [f"{where}: docs/{page}#{anchor} (no such page)" for where, anchor in cited]
            continue
        anchors = anchors_of(target)
        broken += [f"{where}: docs/{page}#{anchor}" for where, anchor in cited if anchor not in anchors]
    assert not broken, "references to headings that do not exist:\n" + "\n".join(broken)


@pytest.mark.parametrize("page", ["model.md"])
def test_in_page_links_name_a_heading(page):
    target = REPO / "docs" / page
    anchors = anchors_of(target)
    broken = sorted({a for a in IN_PAGE_LINK.findall(target.read_text(encoding="utf-8")) if a not in anchors})
    assert not broken, f"docs/{page} links to missing headings: {broken}"


@pytest.mark.parametrize(
    ("heading", "anchor"),
    [
        ("Frames and signs", "frames-and-signs"),
        ("Shear displacement and shear force", "shear-displacement-and-shear-force"),
        ("Miner equations of motion and integrator", "miner-equations-of-motion-and-integrator"),
        ("Results (reported) by the paper", "results-reported-by-the-paper"),
        ("Départ — from `(14)`", "depart-from-14"),
    ],
)
def test_slugify_matches_mkdocs(heading, anchor):
    assert slugify(heading) == anchor
    try:
        from markdown.extensions.toc import slugify as mkdocs_slugify
    except ImportError:
        return
    # The same as Python-Markdown's own, for headings without inline markup.
    if "`" not in heading:
        assert mkdocs_slugify(heading, "-") == anchor
