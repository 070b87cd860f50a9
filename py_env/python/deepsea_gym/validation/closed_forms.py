"""L1: the closed-form cases of the Rust core (``deepsea_core::run::validation``) as report rows, with their
curves drawn. No physics here: the cases, their references and their tolerances are in the core."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from .. import _core, default_config_dir
from . import check_row, plots


def cases(quick: bool, config_dir: Path | str | None = None) -> list[dict[str, Any]]:
    """The core's cases: each ``case``, ``title``, ``rows``, ``curves``, ``wall_s``."""
    directory = config_dir if config_dir is not None else default_config_dir()
    return json.loads(_core.validate_closed_forms(quick=quick, config_dir=os.fspath(directory)))


def rows(quick: bool, out_dir: Path, *, config_dir: Path | str | None = None) -> list[dict[str, Any]]:
    """Every L1 row, each case's curves drawn to ``L1_<case>.png`` in ``out_dir`` and linked from its rows."""
    out: list[dict[str, Any]] = []
    for case in cases(quick, config_dir):
        plot = None
        if case["curves"]:
            plot = f"L1_{case['case']}.png"
            plots.curves(case["curves"], out_dir / plot, case["title"])
        for r in case["rows"]:
            out.append(check_row({"level": "L1", **r, "plot": plot}))
    return out
