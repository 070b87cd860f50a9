"""The hose's wall density tuned for the paper's 17.5 kN of static vertical pull on the miner
(docs/model.md#hose-weight-tuning): the static hose of `deepsea validate`'s L2 case 3 (miner 50 m from the
ship, the hose at the coupling attachment, still water, the paper system's modules), solved for a few
densities, then bisected to the target. Prints a Markdown table and the tuned density.

    python docs/tune_hose_density.py [--target-n 17500] [--config-dir configs]
"""

from __future__ import annotations

import argparse

import deepsea_gym

HOSE_END = {"x_m": 50.0, "y_m": 0.0, "height_above_seafloor_m": 3.0, "heading_deg": 0.0}


def vertical_pull_n(density_kg_m3: float, config_dir: str | None) -> float:
    scenario = {
        "system": "paper",
        "components": ["ship", "lift_pipe", "buffer", "hose"],
        "duration_s": 0.1,
        "sample_interval_s": 0.1,
        "waves": {"heave_amplitude_m": 0.0, "heave_period_s": 8.0},
        "hose_end": dict(HOSE_END),
        "overrides": {"hose.density_kg_m3": density_kg_m3},
    }
    run = deepsea_gym.simulate(scenario, config_dir=config_dir)
    return float(run["hose_force_vert_n"][0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--target-n", type=float, default=17500.0)
    parser.add_argument("--config-dir", default=None)
    args = parser.parse_args()
    print("| hose.density_kg_m3 | static vertical pull on the miner (N) |")
    print("|---|---|")
    grid = {d: vertical_pull_n(d, args.config_dir) for d in (2860.0, 2880.0, 2900.0, 2920.0, 2940.0)}
    for d, f in grid.items():
        print(f"| {d:g} | {f:,.0f} |")
    # A heavier hose pulls less (its arch sinks and more of it rests in the sag): bracket, then bisect.
    below = max((d for d, f in grid.items() if f >= args.target_n), default=None)
    above = min((d for d, f in grid.items() if f < args.target_n), default=None)
    if below is None or above is None:
        raise SystemExit(f"the target {args.target_n:g} N is outside the grid's pulls")
    for _ in range(12):
        mid = 0.5 * (below + above)
        if vertical_pull_n(mid, args.config_dir) >= args.target_n:
            below = mid
        else:
            above = mid
    tuned = round(0.5 * (below + above))
    print(f"\ntuned: hose.density_kg_m3 = {tuned} gives {vertical_pull_n(tuned, args.config_dir):,.0f} N")


if __name__ == "__main__":
    main()
