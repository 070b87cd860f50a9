"""The README stays true: its column table names exactly the columns a run returns, and its Python example runs."""

from __future__ import annotations

import re

import deepsea_gym
from conftest import REPO, SCENARIOS

README = (REPO / "README.md").read_text(encoding="utf-8")


def _section(title: str) -> str:
    match = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)", README, re.S | re.M)
    assert match, title
    return match.group(1)


def test_column_table_matches_the_output():
    rows = [line for line in _section("Output columns").splitlines() if line.startswith("| `")]
    documented = [name for row in rows for name in re.findall(r"`([a-z_]+)`", row.split("|")[1])]
    res = deepsea_gym.simulate(SCENARIOS / "straight.toml")
    assert documented == res.columns


def test_python_example_runs(monkeypatch):
    code = re.search(r"### Python\n\n```python\n(.*?)```", README, re.S).group(1)
    monkeypatch.chdir(REPO)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    assert namespace["cfg"]["miner"]["elements_per_track"] == 40
