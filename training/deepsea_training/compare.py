"""``deepsea compare``: several controllers on the same paths (modes I and II and seeded random lane
patterns), side by side in one table and one figure."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np

from .evaluate import Controller, run

# (key, label, how the per-path values combine, which way is better)
METRICS = [
    ("cross_track_rms_m", "cross-track rms [m]", "mean", "lower"),
    ("cross_track_max_m", "cross-track max [m]", "max", "lower"),
    ("lift_deflection_max_deg", "deflection max [deg]", "max", "lower"),
    ("hose_force_long_min_N", "hose long min [N]", "min", "higher"),
    ("hose_force_long_max_N", "hose long max [N]", "max", "lower"),
    ("hose_force_lat_absmax_N", "hose lat |max| [N]", "max", "lower"),
    ("time_s", "completion time mean [s]", "mean", "lower"),
]


def paths_for(random_paths: int) -> list[str]:
    return ["mode_I", "mode_II"] + [f"random:{k}" for k in range(random_paths)]


def compare(controllers: list[str], random_paths: int = 20, out: Path | None = None, config_dir=None,
            log=print) -> dict[str, Any]:
    paths = paths_for(random_paths)
    per_path: dict[str, list[dict[str, Any]]] = {}
    for spec in controllers:
        c = Controller(spec)
        rows = []
        for p in paths:
            summary, _ = run(c, p, config_dir=config_dir)
            rows.append(summary)
            log(f"  {c.name:<12} {p:<10} {summary['status']:<13} {summary['time_s']:7.0f} s  cross-track rms "
                f"{summary['cross_track_rms_m']:.3f} m  deflection max {summary['lift_deflection_max_deg']:.2f} deg")
        per_path[c.name] = rows
    table = {}
    for name, rows in per_path.items():
        entry: dict[str, Any] = {
            "completed": sum(r["path_completed"] for r in rows), "paths": len(rows),
            "limit_violations": sum(len(r["limit_violations"]) for r in rows),
        }
        for key, _, how, _ in METRICS:
            values = np.array([r[key] for r in rows], dtype=float)
            entry[key] = float({"mean": np.mean, "max": np.max, "min": np.min}[how](values))
        table[name] = entry
    result = {"paths": paths, "table": table, "per_path": per_path}
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        with open(out / "comparison.json", "w") as f:
            json.dump(result, f, indent=2, allow_nan=False)
        with open(out / "comparison.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["controller", "completed", "paths", "limit_violations"] + [k for k, *_ in METRICS])
            for name, e in table.items():
                w.writerow([name, e["completed"], e["paths"], e["limit_violations"]] + [e[k] for k, *_ in METRICS])
        result["figure"] = str(figure(table, out / "comparison.png"))
    return result


def format_table(result: dict[str, Any]) -> str:
    table = result["table"]
    names = list(table)
    base = table.get("baseline")
    lines = [f"{'':<28}" + "".join(f"{n:>16}" for n in names)]
    lines.append(f"{'completed / paths':<28}" + "".join(f"{str(table[n]['completed']) + ' / ' + str(table[n]['paths']):>16}" for n in names))
    lines.append(f"{'limit violations':<28}" + "".join(f"{table[n]['limit_violations']:>16}" for n in names))
    for key, label, _, better in METRICS:
        cells = []
        for n in names:
            v = table[n][key]
            cell = f"{v:.3f}" if abs(v) < 100 else f"{v:.0f}"
            if base is not None and n != "baseline" and base[key] != 0:
                change = (v - base[key]) / abs(base[key]) * 100
                cell += f" ({change:+.0f}%)"
            cells.append(f"{cell:>16}")
        lines.append(f"{label:<28}" + "".join(cells))
    return "\n".join(lines)


def figure(table: dict[str, Any], path: Path) -> Path:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    names = list(table)
    fig = Figure(figsize=(11, 4.5), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(METRICS))
    for ax, (key, label, _, better) in zip(axes, METRICS):
        values = [abs(table[n][key]) for n in names]
        ax.bar(range(len(names)), values, color=[f"C{i}" for i in range(len(names))])
        ax.set_xticks(range(len(names)), names, rotation=45, ha="right", fontsize="small")
        ax.set_title(label.replace(" [", "\n["), fontsize="small")
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle("controllers on modes I, II and seeded random paths (|value|, lower is better)")
    fig.savefig(path, dpi=110)
    return path
