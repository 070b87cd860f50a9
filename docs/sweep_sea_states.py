"""The docs' figure of the sea-state study: completion time, the lift pipe's peak deflection, the hose's
peak pull and lateral force on the miner and the lift pipe's least and largest top tension against the
significant wave height, per path family and tow strategy (the mean over the seeds and the range), the
paper's regular sea beside them at its 2.5 m.

    deepsea sweep configs/sweeps/sea_states.toml --out out/sweep_sea_states
    python docs/sweep_sea_states.py out/sweep_sea_states  # -> docs/sweep_sea_states.png, _results.csv
"""

from __future__ import annotations

import argparse
import csv
import shutil
from pathlib import Path

DOCS = Path(__file__).resolve().parent
PANELS = [("time_s", "completion time (s)", 1.0), ("lift_deflection_max_deg", "lift-pipe deflection max (deg)", 1.0),
          ("hose_force_long_min_n", "hose pull on the miner, long min (kN)", 1e-3),
          ("hose_force_lat_absmax_n", "lateral hose force, abs max (kN)", 1e-3),
          ("lift_top_tension_max_n", "lift-pipe top tension, largest (kN)", 1e-3),
          ("lift_top_tension_min_n", "lift-pipe top tension, least (kN)", 1e-3)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="the sweep's output folder (holds results.csv)")
    args = ap.parse_args(argv)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    with open(args.run / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    fig = Figure(figsize=(15, 7.5))
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 3).ravel()
    groups = sorted({(r["path_family"], r["tow_strategy"]) for r in rows})
    for k, (family, tow) in enumerate(groups):
        color = f"C{k}"
        mine = [r for r in rows if (r["path_family"], r["tow_strategy"]) == (family, tow)]
        irregular = sorted({float(r["ship.sea.hs_m"]) for r in mine if r["ship.sea.spectrum"] != "regular"})
        for ax, (key, label, scale) in zip(axes, PANELS):
            def values(sel, key=key, scale=scale):
                return [float(r[key]) * scale for r in sel if key != "time_s" or r["path_completed"] == "true"]
            means, lows, highs = [], [], []
            for hs in irregular:
                v = values([r for r in mine if r["ship.sea.spectrum"] != "regular" and float(r["ship.sea.hs_m"]) == hs])
                means.append(sum(v) / len(v))
                lows.append(min(v))
                highs.append(max(v))
            ax.plot(irregular, means, "o-", color=color, label=f"{family.replace('_', ' ')}, {tow}")
            ax.fill_between(irregular, lows, highs, color=color, alpha=0.12)
            reg = values([r for r in mine if r["ship.sea.spectrum"] == "regular"])
            mean = sum(reg) / len(reg)
            spread = [[max(mean - min(reg), 0.0)], [max(max(reg) - mean, 0.0)]]
            ax.errorbar([2.5 + 0.08 * (k - 1.5)], [mean], yerr=spread, fmt="s", color=color, mfc="white", capsize=3)
            ax.set_ylabel(label)
            ax.set_xlabel("significant wave height Hs (m); squares: the regular sea (16)")
            ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Operation modes in JONSWAP seas of sea states 3-6 (mean and range over 10 seeds)")
    fig.tight_layout()
    fig.savefig(DOCS / "sweep_sea_states.png", dpi=110)
    shutil.copyfile(args.run / "results.csv", DOCS / "sweep_sea_states_results.csv")
    print(f"-> {DOCS / 'sweep_sea_states.png'}, {DOCS / 'sweep_sea_states_results.csv'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
