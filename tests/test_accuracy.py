"""The default steps against a converged small-step run of the same model (the speed issue's "same
answers"): modes I and II under the baseline, the pipeline at 0.01 s instead of 0.1 s and the miner in
fixed 0.001 s steps instead of adaptive ones (and 0.05 s cruising), the controller held at its own 0.1 s in
both. Every summary figure below stays within 3 % of the reference or the issue's floor (0.1 deg, 0.3 kN,
0.02 m), whichever is larger; the tolerance is the issue's, fixed before the run. About 30 s.

The issue named a 0.02 s / 0.002 s reference; it is not converged in the hose force's extremes, which ring:
mode II's most negative longitudinal force is -9,638 N at 0.02 s and -10,003 N at 0.01 s (365 N apart, more
than the 300 N tolerance), while every figure moves less than 50 N from 0.02 s to 0.01 s otherwise."""

from __future__ import annotations

import pytest

import deepsea_gym

# More than a second each on a quiet machine: `make test-quick` leaves them out.
pytestmark = pytest.mark.slow

REFERENCE = {"solver.pipe_dt_s": 0.01, "solver.dt_s": 0.001, "solver.miner_cruise_dt_s": 0.001,
             "solver.miner_step_tolerance_m_s": 0.0}
FLOORS = {
    "cross_track_rms_m": 0.02,
    "lift_deflection_max_deg": 0.1,
    "hose_force_long_min_n": 300.0,
    "hose_force_long_max_n": 300.0,
    "hose_force_lat_absmax_n": 300.0,
    "hose_force_vert_mean_n": 300.0,
    "hose_force_vert_min_n": 300.0,
    "hose_force_vert_max_n": 300.0,
}


@pytest.mark.parametrize("mode", ["I", "II"])
def test_default_steps_match_the_converged_reference(mode):
    default = deepsea_gym.evaluate(mode, plot=False)
    reference = deepsea_gym.evaluate(mode, overrides=REFERENCE, plot=False)
    assert default["path_completed"] and reference["path_completed"]
    outside = {}
    for key, floor in FLOORS.items():
        allowed = max(0.03 * abs(reference[key]), floor)
        if abs(default[key] - reference[key]) > allowed:
            outside[key] = (default[key], reference[key], allowed)
    assert not outside, f"mode {mode}: (default, reference, allowed) {outside}"
    # Completion is not a tolerance of the issue, but a relay that switched differently shows here first.
    assert abs(default["time_s"] - reference["time_s"]) < 0.01 * reference["time_s"]
