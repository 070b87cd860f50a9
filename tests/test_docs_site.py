"""The documentation site: its generated tables are what docs/gen_tables.py writes from the code now, it
builds with `mkdocs build --strict` without a warning, and the README stays a short front page."""

from __future__ import annotations

import os
import re
import subprocess
import sys

from conftest import REPO

DOCS = REPO / "docs"


def test_generated_tables_are_current():
    run = subprocess.run(
        [sys.executable, str(DOCS / "gen_tables.py"), "--check"], capture_output=True, text=True, cwd=REPO
    )
    assert run.returncode == 0, f"run python docs/gen_tables.py\n{run.stdout[-4000:]}\n{run.stderr[-2000:]}"


def test_every_block_has_a_generator_and_every_id_a_page():
    sys.path.insert(0, str(DOCS))
    try:
        import gen_tables
    finally:
        sys.path.remove(str(DOCS))
    blocks = [
        m.group("name") for p in gen_tables.pages() for m in gen_tables.BLOCK.finditer(p.read_text(encoding="utf-8"))
    ]
    assert blocks and all(b.partition(":")[0] in gen_tables.GENERATORS for b in blocks), blocks
    for name in (
        "observation",
        "actions",
        "reward",
        "cost",
        "variants",
        "columns-miner",
        "columns-pipeline",
        "columns-coupled",
        "renamed",
    ):
        assert name in blocks, name
    assert gen_tables.problems_of_layout() == []


def test_environment_page_keeps_its_anchors():
    """Code comments point at these sections of docs/environment.md."""
    text = (DOCS / "environment.md").read_text(encoding="utf-8")
    headings = {re.sub(r"[^a-z0-9]+", "-", h.lower()).strip("-") for h in re.findall(r"^#+ (.+)$", text, re.M)}
    for anchor in ("actions", "observation", "reward", "episode-end", "baseline-controller"):
        assert anchor in headings, anchor


def test_site_builds_strict_without_warnings(tmp_path):
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "mkdocs",
            "build",
            "--strict",
            "--config-file",
            str(REPO / "mkdocs.yml"),
            "--site-dir",
            str(tmp_path / "site"),
        ],
        capture_output=True,
        text=True,
        cwd=REPO,
        env=env,
    )
    output = run.stdout + run.stderr
    assert "No module named mkdocs" not in output, "install the docs tools: pip install 'mkdocs-material>=9.5,<10'"
    assert run.returncode == 0, output[-6000:]
    warnings = [line for line in output.splitlines() if line.startswith(("WARNING", "ERROR"))]
    assert warnings == [], warnings
    for page in (
        "index.html",
        "environment/index.html",
        "env/DeepSeaPathFollowingYawRate-v0/index.html",
        "outputs/index.html",
    ):
        assert (tmp_path / "site" / page).is_file(), page


def test_readme_is_a_short_front_page():
    text = (REPO / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 150
    assert "MODEL" + ".md" not in text
    for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text):
        if "://" in target:
            continue
        assert not target.startswith(("/", "..")), target
        assert (REPO / target).exists(), target
