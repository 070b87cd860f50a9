"""L2 of the validation report: the quick MoorDyn comparison runs and every row is inside its tolerance."""

import math

import pytest

pytest.importorskip("moordyn")

from deepsea_gym.validation import ROW_KEYS, moordyn_cases  # noqa: E402

# More than a second each on a quiet machine: `make test-quick` leaves them out.
pytestmark = pytest.mark.slow


def test_quick_rows_pass_and_are_complete(tmp_path):
    rows = moordyn_cases.rows(quick=True, out_dir=tmp_path)
    assert rows
    quantities = {r["quantity"] for r in rows}
    assert any("top tension, amplitude" in q for q in quantities)
    assert any("lag behind the ship" in q for q in quantities), "the towed lift pipe (its transient in quick)"
    assert any("module 1 depth" in q for q in quantities)
    assert any(q.startswith("speed") for q in quantities)
    for r in rows:
        assert set(r) == set(ROW_KEYS), r
        assert r["level"] == "L2"
        assert r["error_kind"] in ("relative", "absolute")
        assert r["reference_source"].startswith("MoorDyn ")
        assert math.isfinite(r["reference"]) and math.isfinite(r["ours"]), r
        if r["plot"] is not None:
            assert (tmp_path / r["plot"]).is_file(), r["plot"]
        assert r["passed"], f"{r['case']}: {r['quantity']}: ours {r['ours']} vs MoorDyn {r['reference']} ({r['note']})"
