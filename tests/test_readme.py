"""The manual stays true: the column tables of docs/outputs.md name exactly the columns a run returns, the
Python example of docs/getting-started.md runs, and the README's example of the default task runs."""

from __future__ import annotations

import re
import warnings

import pytest

import deepsea_gym
from conftest import REPO, SCENARIOS

README = (REPO / "README.md").read_text(encoding="utf-8")
OUTPUTS = (REPO / "docs" / "outputs.md").read_text(encoding="utf-8")
GETTING_STARTED = (REPO / "docs" / "getting-started.md").read_text(encoding="utf-8")


def _section(text: str, title: str) -> str:
    """A section's own text: from its heading to the next heading of any level."""
    match = re.search(rf"^#+ {re.escape(title)}\n(.*?)(?=^#|\Z)", text, re.S | re.M)
    assert match, title
    return match.group(1)


def _documented(section: str) -> list[str]:
    rows = [line for line in section.splitlines() if line.startswith("| `")]
    return [name for row in rows for name in re.findall(r"`([a-z_]+)`", row.split("|")[1])]


def test_column_table_matches_the_output():
    res = deepsea_gym.simulate(SCENARIOS / "straight.toml")
    assert _documented(_section(OUTPUTS, "Output columns")) == res.columns


def test_pipeline_column_table_matches_the_output():
    res = deepsea_gym.simulate({
        "system": "paper", "components": ["ship", "lift_pipe", "buffer", "hose"], "duration_s": 1.0,
        "sample_interval_s": 0.5, "hose_end": {"x_m": 50.0, "y_m": 0.0, "height_above_seafloor_m": 3.0},
    })
    assert _documented(_section(OUTPUTS, "Pipeline scenarios")) == res.columns


def test_python_example_runs(monkeypatch):
    code = re.search(r"^## Python\n\n```python\n(.*?)```", GETTING_STARTED, re.S | re.M).group(1)
    monkeypatch.chdir(REPO)
    namespace: dict = {}
    exec(compile(code, "docs/getting-started.md", "exec"), namespace)
    assert namespace["cfg"]["miner"]["elements_per_track"] == 40


@pytest.mark.slow
def test_readme_example_runs(monkeypatch):
    """The README's example makes the default task, steps it, and builds both vector envs of it."""
    code = re.search(r"```python\n(.*?)```", README, re.S).group(1)
    assert 'gym.make("deepsea_gym/DeepSeaPathFollowingYawRate-v0")' in code
    monkeypatch.chdir(REPO)
    namespace: dict = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        exec(compile(code, "README.md", "exec"), namespace)
    assert set(namespace["info"]["reward_terms"]) == set(deepsea_gym.env.REWARD_TERMS)
    assert namespace["venv"].num_envs == namespace["vec"].num_envs == 16
    for name in ("env", "venv", "vec"):
        namespace[name].close()
