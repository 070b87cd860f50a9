"""Fuzzing in the tests: Hypothesis generates env keyword arguments, actions (dtypes,
shapes, values), call orders, vector-env batches, mutated scenario files and faults of training runs (signals,
kills, a second writer, cut checkpoints and statistics) (tests/fuzz_driver.py), each
group in its own process, so that a crash in native code shows as that process dying. Asserted for every
case: no crash, no hang, the documented exception type, a one-line message naming the argument or key."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

# More than a second each on a quiet machine: `make test-quick` leaves them out.
pytestmark = pytest.mark.slow

pytest.importorskip("hypothesis")
DRIVER = Path(__file__).with_name("fuzz_driver.py")
# Cases per group. `make test` fixes the seed so a failure reproduces;
# `make fuzz` sets DEEPSEA_FUZZ_SEED to the day (YYYYMMDD) and DEEPSEA_FUZZ_SCALE to 5, so each day searches
# cases no earlier day tried (a failure's message gives the seed that reproduces it).
# training_faults: each case is several `deepsea train` processes stopped, killed and damaged (seconds each).
GROUPS = {"env_kwargs": 500, "actions": 500, "call_order": 200, "vector": 200, "vector_misuse": 100,
          "scenarios": 400, "training_faults": 2}
SEED = int(os.environ.get("DEEPSEA_FUZZ_SEED", "20261215"))
SCALE = float(os.environ.get("DEEPSEA_FUZZ_SCALE", "1"))


@pytest.mark.parametrize("group", list(GROUPS))
def test_fuzzed_inputs_get_the_documented_errors(group, tmp_path):
    cases = max(1, round(GROUPS[group] * SCALE))
    # A training-faults case runs several trainings one after another.
    per_group_s = 900 if group == "training_faults" else 300
    proc = subprocess.run([sys.executable, str(DRIVER), group, str(cases), str(SEED)], capture_output=True,
                          text=True, timeout=per_group_s * max(1.0, SCALE), cwd=tmp_path)
    # A negative code is a signal: an abort or a segfault in native code.
    assert proc.returncode >= 0, (
        f"the {group} cases crashed the process (signal {-proc.returncode}): {proc.stderr[-3000:]}"
    )
    assert proc.stdout.strip(), proc.stderr[-3000:]
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert proc.returncode == 0 and "failed" not in report, (
        f"seed {SEED} (DEEPSEA_FUZZ_SEED={SEED} reproduces it): " + report.get("failed", proc.stderr[-3000:]))
    outcomes = report["outcomes"]
    assert outcomes["cases"] >= cases
    # Both kinds of case happened: some inputs were accepted and worked, some were refused.
    assert len(outcomes) >= 3, outcomes
    print(group, json.dumps(outcomes))
