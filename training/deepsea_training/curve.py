"""A training run's ``learning_curve.csv``, SB3's and RLlib's alike."""

from __future__ import annotations

import csv
from pathlib import Path

# Per evaluation: the mean over its paths of the return and the episode length, and the share of paths
# completed with no limit broken (info["is_success"] at the episode's end).
CURVE_COLUMNS = ["timesteps", "eval_return_mean", "eval_length_mean", "eval_success_rate"]


def write_curve(out: Path, rows: list[dict[str, float | None]]) -> None:
    from deepsea_gym.outputs import replacing

    with replacing(out / "learning_curve.csv") as tmp, open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CURVE_COLUMNS)
        w.writeheader()
        w.writerows(rows)
