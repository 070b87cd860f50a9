"""``deepsea validate``: the model against closed forms (L1), an established code, MoorDyn (L2), and the
paper's reported results (L3), as rows of one format, written to ``VALIDATION.md`` and
``validation.json`` with the PNGs beside them.

A row is a dict::

    {"level": "L1"|"L2"|"L3", "case": str, "quantity": str, "unit": str, "reference": float,
     "ours": float, "error": float, "error_kind": "relative"|"absolute", "tolerance": float,
     "passed": bool, "reference_source": str, "note": str, "plot": str | None}

``error`` is ``ours / reference - 1`` (relative) or ``ours - reference`` (absolute, in ``unit``) and
``passed`` is ``|error| <= tolerance``. ``plot`` is a PNG's path relative to the output folder. A row may
also carry ``"exception": str``: outside its tolerance, with the documented reason why (the paper rows
whose difference is explained, not tuned away); such a row is reported as an explained exception, not a
failure. Tolerances are fixed in code beside each case, before the run, from the reference's own
uncertainty.

The physics of L1 lives in the Rust core (``deepsea_core::run::validation``); this package only runs it,
plots its curves and writes the report.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

LEVELS = ("L1", "L2", "L3")
ROW_KEYS = ("level", "case", "quantity", "unit", "reference", "ours", "error", "error_kind", "tolerance",
            "passed", "reference_source", "note", "plot")
LEVEL_TITLES = {
    "L1": "closed forms",
    "L2": "an established code (MoorDyn)",
    "L3": "the paper (Dai et al., modes I and II, Figs. 13-15)",
}


def check_row(row: dict[str, Any]) -> dict[str, Any]:
    """``row`` itself if it has every key of the row format with the right types; else ValueError naming
    the key."""
    for key in ROW_KEYS:
        if key not in row:
            raise ValueError(f"validation row {row.get('case')!r}/{row.get('quantity')!r}: missing key {key!r}")
    if row["level"] not in LEVELS:
        raise ValueError(f"validation row {row['case']!r}: level = {row['level']!r}, must be one of {LEVELS}")
    if row["error_kind"] not in ("relative", "absolute"):
        raise ValueError(f"validation row {row['case']!r}: error_kind = {row['error_kind']!r}, "
                         "must be 'relative' or 'absolute'")
    if row["tolerance"] is None and row["passed"] is not True:
        raise ValueError(f"validation row {row['case']!r}: tolerance = None (informational) must have passed = true")
    for key in ("reference", "ours", "error") + (() if row["tolerance"] is None else ("tolerance",)):
        if not isinstance(row[key], (int, float)) or isinstance(row[key], bool):
            raise ValueError(f"validation row {row['case']!r}: {key} = {row[key]!r}, must be a number")
    if not isinstance(row["passed"], bool):
        raise ValueError(f"validation row {row['case']!r}: passed = {row['passed']!r}, must be true or false")
    return row


def outcome(row: dict[str, Any]) -> str:
    """``"passed"``, ``"exception"`` (outside its tolerance, with a documented reason) or ``"failed"``."""
    if row["passed"]:
        return "passed"
    return "exception" if row.get("exception") else "failed"


def make_row(level: str, case: str, quantity: str, unit: str, reference: float, ours: float,
             error_kind: str, tolerance: float | None, reference_source: str, note: str = "",
             plot: str | None = None, exception: str | None = None) -> dict[str, Any]:
    """A row with its error and verdict computed (a non-finite error never passes). A tolerance of None
    makes the row informational (a speed, say): reported, never failed."""
    error = ours / reference - 1.0 if error_kind == "relative" else ours - reference
    passed = tolerance is None or (math.isfinite(error) and abs(error) <= tolerance)
    row = {"level": level, "case": case, "quantity": quantity, "unit": unit, "reference": float(reference),
           "ours": float(ours), "error": float(error), "error_kind": error_kind,
           "tolerance": None if tolerance is None else float(tolerance),
           "passed": bool(passed), "reference_source": reference_source, "note": note, "plot": plot}
    if exception and not passed:
        row["exception"] = exception
    return check_row(row)


def moordyn_available() -> bool:
    """Whether L2's peer code, the ``moordyn`` package, can be imported (looked up, not imported)."""
    import importlib.util

    return importlib.util.find_spec("moordyn") is not None


def _l2(quick: bool, out_dir: Path, config_dir: Path | str | None) -> tuple[list[dict[str, Any]], str]:
    from . import moordyn_cases

    try:
        return moordyn_cases.rows(quick, out_dir, config_dir=config_dir), ""
    except ImportError as e:
        return [], (f"MoorDyn is not installed ({e}): `pip install moordyn` (`make test` installs it with the "
                    "test extra).")


def run(out_dir: Path | str, quick: bool = False, *, config_dir: Path | str | None = None,
        log: Callable[[str], None] | None = None, skip_l2: bool = False) -> dict[str, Any]:
    """Runs every level (or the quick subset), writes ``VALIDATION.md``, ``validation.json`` and the PNGs
    into ``out_dir`` (created), and returns the report: ``rows``, ``summary`` per level, ``levels``
    (each's note and wall time), ``quick``, ``wall_s``, and ``failed`` (the rows outside their tolerance
    without an explained exception). ``skip_l2`` leaves MoorDyn's level out, saying so in its note."""
    from . import closed_forms, paper, report

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    say = log or (lambda line: None)
    levels: dict[str, dict[str, Any]] = {}
    rows: list[dict[str, Any]] = []
    start = time.perf_counter()
    for level, runner in (
        ("L1", lambda: (closed_forms.rows(quick, out_dir, config_dir=config_dir), "")),
        ("L2", lambda: ([], "skipped (--skip-l2)") if skip_l2 else _l2(quick, out_dir, config_dir)),
        ("L3", lambda: (paper.rows(quick, out_dir, config_dir=config_dir), "")),
    ):
        t0 = time.perf_counter()
        level_rows, note = runner()
        for r in level_rows:
            check_row(r)
            if r["level"] != level:
                raise ValueError(f"validation row {r['case']!r}: level {r['level']!r} returned by the {level} cases")
        wall = time.perf_counter() - t0
        levels[level] = {"title": LEVEL_TITLES[level], "note": note, "wall_s": wall}
        rows.extend(level_rows)
        say(f"{level} ({LEVEL_TITLES[level]}): {len(level_rows)} rows in {wall:.1f} s" + (f"; {note}" if note else ""))
    summary = {level: {"rows": 0, "passed": 0, "exceptions": 0, "failed": 0} for level in LEVELS}
    for r in rows:
        s = summary[r["level"]]
        s["rows"] += 1
        s[{"passed": "passed", "exception": "exceptions", "failed": "failed"}[outcome(r)]] += 1
    result = {
        "quick": quick,
        "wall_s": time.perf_counter() - start,
        "summary": summary,
        "levels": levels,
        "rows": rows,
        "failed": [r for r in rows if outcome(r) == "failed"],
    }
    report.write(result, out_dir)
    return result
