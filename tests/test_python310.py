"""Python 3.10, which pyproject.toml's requires-python allows: the packages' code is 3.10 syntax, uses no
standard-library name 3.11 added, and reads TOML through tomli where tomllib is missing. The test machine
has no 3.10; the checks stand in for one: the syntax by the parser's 3.10 grammar, the missing tomllib by
blocking its import in a fresh process."""

from __future__ import annotations

import ast
import re
import subprocess
import sys

import pytest

from conftest import CONFIGS, REPO

PACKAGES = [REPO / "py_env" / "python" / "deepsea_gym", REPO / "training" / "deepsea_training", REPO / "tests"]
SOURCES = sorted(
    p for d in PACKAGES for p in d.rglob("*.py") if "build" not in p.parts and p.name != "test_python310.py"
)
# What 3.11 added to the standard library that code here might reach for.
NEW_IN_311 = re.compile(r"\b(typing\.Self|import Self\b|StrEnum|datetime\.UTC|ExceptionGroup|TaskGroup|"
                        r"LiteralString|NotRequired|\.add_note\(|except\*)")


def test_requires_python_is_what_the_tests_stand_for():
    text = (REPO / "pyproject.toml").read_text()
    assert 'requires-python = ">=3.10"' in text and "tomli>=1.1; python_version < '3.11'" in text


@pytest.mark.parametrize("source", SOURCES, ids=lambda p: str(p.relative_to(REPO)))
def test_the_code_is_python_3_10(source):
    text = source.read_text()
    ast.parse(text, filename=str(source), feature_version=(3, 10))
    assert not NEW_IN_311.findall(text), f"{source}: uses what Python 3.11 added"
    if re.search(r"^\s*(import tomllib|from tomllib)", text, re.M):
        assert "import tomli as tomllib" in text, f"{source}: imports tomllib with no tomli fallback"


def test_without_tomllib_configs_and_scenarios_are_read_with_tomli():
    code = f"""
import sys
sys.modules["tomllib"] = None  # as on Python 3.10: import tomllib raises ModuleNotFoundError
import deepsea_gym
from deepsea_training import config
cfg = config.load({str(CONFIGS / "train" / "ppo.toml")!r})
assert cfg.variant == "DeepSeaPathFollowingYawRate-v0" and cfg.timesteps > 0
table = deepsea_gym.load_toml({str(CONFIGS / "scenarios" / "straight.toml")!r}, "scenario")
assert table["system"] == "paper", table
try:
    deepsea_gym.load_toml({str(REPO / "Makefile")!r}, "scenario")
except deepsea_gym.ConfigError as e:
    assert "not valid TOML" in str(e), e
else:
    raise AssertionError("a Makefile read as TOML")
print("tomli" in sys.modules)
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "True", "the reader was tomli"
