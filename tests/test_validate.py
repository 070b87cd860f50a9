"""``deepsea validate --quick``: the report's files, its row format, and every row inside its tolerance
(or an explained exception). `make test` runs this and the CLI's exit code."""

from __future__ import annotations

import importlib.util
import json

import pytest

from conftest import run_cli
from deepsea_gym.validation import LEVELS, ROW_KEYS, check_row, make_row, outcome


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("validation")
    done = run_cli("validate", "--quick", "--out", out)
    return out, done


@pytest.mark.slow
def test_quick_validation_passes_and_writes_its_files(quick_report):
    out, done = quick_report
    assert done.returncode == 0, done.stdout + done.stderr
    report = json.loads((out / "validation.json").read_text(encoding="utf-8"))
    assert report["quick"] is True and report["failed"] == []
    md = (out / "VALIDATION.md").read_text(encoding="utf-8")
    for level in LEVELS:
        assert f"## {level}:" in md
    rows = report["rows"]
    assert {r["level"] for r in rows} >= {"L1", "L3"}
    for r in rows:
        assert set(ROW_KEYS) <= set(r), r
        check_row(r)
        assert outcome(r) in ("passed", "exception"), r
        if outcome(r) == "exception":
            assert len(r["exception"]) > 40, "an exception states its reason"
        if r["plot"] is not None:
            assert (out / r["plot"]).is_file(), r["plot"]
    # Every closed-form case of the quick subset is there, each with its figure where it has a curve.
    cases = {r["case"] for r in rows if r["level"] == "L1"}
    assert {"static_sinkage", "thrust_slip", "hanging_chain_modes", "catenary", "seabed_contact_creep"} <= cases
    assert (out / "L1_thrust_slip.png").is_file() and (out / "L3_mode_II" / "hose_force.png").is_file()
    summary = report["summary"]
    assert sum(s["rows"] for s in summary.values()) == len(rows)
    assert "| L1: closed forms |" in done.stdout


@pytest.mark.slow
def test_l2_has_rows_when_moordyn_is_installed(quick_report):
    out, _ = quick_report
    report = json.loads((out / "validation.json").read_text(encoding="utf-8"))
    have_moordyn = importlib.util.find_spec("moordyn") is not None
    l2 = [r for r in report["rows"] if r["level"] == "L2"]
    if have_moordyn:
        assert l2, "MoorDyn is installed: L2 must have rows"
    else:
        assert not l2 and report["levels"]["L2"]["note"], "a row-less L2 section says why"


def test_rows_compute_their_verdicts():
    assert make_row("L1", "c", "q", "m", 2.0, 2.01, "relative", 0.01, "s")["passed"]
    assert not make_row("L1", "c", "q", "m", 1.0, 1.5, "absolute", 0.4, "s")["passed"]
    assert not make_row("L1", "c", "q", "m", 1.0, float("nan"), "absolute", 0.4, "s")["passed"]
    # An informational row (no tolerance, a speed say) is reported and never fails.
    info = make_row("L2", "c", "speed", "sim s / wall s", 50.0, 1500.0, "relative", None, "s")
    assert info["passed"] and info["tolerance"] is None
    late = make_row("L3", "c", "q", "m", 1.0, 2.0, "absolute", 0.1, "s", exception="known cause")
    assert outcome(late) == "exception"
    with pytest.raises(ValueError, match="error_kind"):
        make_row("L1", "c", "q", "m", 1.0, 1.0, "percent", 0.1, "s")


def test_bad_arguments_exit_2(tmp_path):
    a_file = tmp_path / "file"
    a_file.write_text("x")
    done = run_cli("validate", "--out", a_file)
    assert done.returncode == 2 and "deepsea: error: --out" in done.stderr
    assert run_cli("validate", "--fast").returncode == 2


def test_without_moordyn_validate_refuses_before_the_run_unless_l2_is_skipped(tmp_path, monkeypatch, capsys):
    from deepsea_gym import cli, validation

    monkeypatch.setattr(validation, "moordyn_available", lambda: False)
    ran = []
    monkeypatch.setattr(validation, "run", lambda *a, **kw: ran.append(kw) or {"wall_s": 0.0, "failed": []})
    monkeypatch.setattr("deepsea_gym.validation.report.summary_table", lambda report: "")
    assert cli.main(["validate", "--quick", "--out", str(tmp_path / "v")]) == 2
    err = capsys.readouterr().err
    assert "MoorDyn" in err and "--skip-l2" in err and not ran
    assert cli.main(["validate", "--quick", "--skip-l2", "--out", str(tmp_path / "v")]) == 0
    assert ran and ran[0]["skip_l2"] is True


@pytest.mark.slow
def test_the_docs_table_of_modes_i_and_ii_is_the_runs(quick_report):
    """docs/coupled-system.md's table against the paper holds the figures of deepsea evaluate's runs (level L3
    runs the same evaluations), formatted as the table shows them."""
    from conftest import REPO

    out, _ = quick_report
    page = (REPO / "docs" / "coupled-system.md").read_text(encoding="utf-8")
    section = page[page.index("## Modes I and II against the paper"):]
    table = section[section.index("| quantity"):section.index("\n\n", section.index("| quantity"))]
    rows = {cells[0]: cells[1:] for cells in ([c.strip() for c in line.split("|")[1:-1]]
                                                for line in table.splitlines()[2:])}

    def kn(n: float, digits: int = 1) -> str:
        return f"{n / 1000:.{digits}f}".replace("-", "−")

    for column, mode in ((1, "I"), (2, "II")):
        s = json.loads((out / f"L3_mode_{mode}" / "summary.json").read_text(encoding="utf-8"))
        assert s["path_completed"] and s["status"] == "completed"
        expected = {
            "completed, limits broken": f"yes ({s['time_s']:.0f} s), none",
            "cross-track rms / max": f"{s['cross_track_rms_m']:.2f} / {s['cross_track_max_m']:.2f} m",
            "hose force on the miner, longitudinal":
                f"{kn(s['hose_force_long_min_n'])} to {kn(s['hose_force_long_max_n'])} kN",
            "lateral, largest magnitude": f"{kn(s['hose_force_lat_absmax_n'])} kN",
            "vertical, mean": f"{kn(s['hose_force_vert_mean_n'])} kN",
            "lift-pipe deflection, first straight": f"{s['lift_deflection_max_first_straight_deg']:.2f}°",
            "lift-pipe deflection, from the first turn on": f"{s['lift_deflection_max_from_first_turn_deg']:.2f}°",
        }
        for quantity, text in expected.items():
            assert rows[quantity][column] == text, (mode, quantity, rows[quantity][column], text)
