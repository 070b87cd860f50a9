"""``deepsea compare``: several controllers on the same paths (modes I and II and seeded random lane
patterns), side by side in one table and one figure."""

from __future__ import annotations

import csv
import textwrap
from pathlib import Path
from typing import Any

import numpy as np

from deepsea_gym.outputs import replacing, write_json

from .evaluate import Controller, run

# (key, label, how the per-path values combine, which way is better)
METRICS = [
    ("cross_track_rms_m", "cross-track rms [m]", "mean", "lower"),
    ("cross_track_max_m", "cross-track max [m]", "max", "lower"),
    ("lift_deflection_max_deg", "deflection max [deg]", "max", "lower"),
    ("hose_force_long_min_n", "hose long min [N]", "min", "higher"),
    ("hose_force_long_max_n", "hose long max [N]", "max", "lower"),
    ("hose_force_lat_absmax_n", "hose lat |max| [N]", "max", "lower"),
    ("time_s", "completion time mean [s]", "mean", "lower"),
    ("cost_step_share", "steps with cost > 0 (mean share)", "mean", "lower"),
]

# What a trained controller must do against the baseline to be worth bundling: complete every path with no
# limit broken, be better on at least two of these groups and no more than 10 % worse on the rest. A
# group is better when none of its quantities grows in magnitude and one shrinks.
GROUPS = {
    "cross-track rms": ["cross_track_rms_m"],
    "deflection max": ["lift_deflection_max_deg"],
    "hose-force extremes": ["hose_force_long_min_n", "hose_force_long_max_n", "hose_force_lat_absmax_n"],
}
WORSE_ALLOWED = 0.10


def verdict(table: dict[str, Any], name: str, reference: str = "baseline") -> dict[str, Any]:
    """How controller ``name`` stands against ``reference`` by the bar above."""
    base, e = table[reference], table[name]
    groups = {}
    for group, keys in GROUPS.items():
        changes = [(abs(e[k]) - abs(base[k])) / abs(base[k]) for k in keys if base[k] != 0]
        worst = max(changes)
        groups[group] = {"worst_change": worst, "better": worst <= 0 and min(changes) < 0,
                         "within_allowance": worst <= WORSE_ALLOWED}
    better = sum(g["better"] for g in groups.values())
    clean = e["completed"] == e["paths"] and e["limit_violations"] == 0
    meets = clean and better >= 2 and all(g["better"] or g["within_allowance"] for g in groups.values())
    return {"meets": meets, "all_completed_no_limits": clean, "groups_better": better, "groups": groups}


def paths_for(random_paths: int, first_random: int = 0) -> list[str]:
    return ["mode_I", "mode_II"] + [f"random:{k}" for k in range(first_random, first_random + random_paths)]


def compare(controllers: list[str], random_paths: int = 20, out: Path | None = None, config_dir=None,
            log=print, first_random: int = 0) -> dict[str, Any]:
    """Every controller on modes I and II and the random patterns first_random .. first_random +
    random_paths - 1 (choose checkpoints on one set of seeds, report on another)."""
    paths = paths_for(random_paths, first_random)
    per_path: dict[str, list[dict[str, Any]]] = {}
    for spec in controllers:
        c = Controller(spec)
        if c.name in per_path:
            # Two runs' checkpoints of the same step count share a file name: tell them apart by the spec.
            c.name = spec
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
    result: dict[str, Any] = {"paths": paths, "table": table, "per_path": per_path}
    if "baseline" in table:
        result["verdict"] = {n: verdict(table, n) for n in table if n != "baseline"}
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        write_json(result, out / "comparison.json")
        with replacing(out / "comparison.csv") as tmp, open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["controller", "completed", "paths", "limit_violations"] + [k for k, *_ in METRICS])
            for name, e in table.items():
                w.writerow([name, e["completed"], e["paths"], e["limit_violations"]] + [e[k] for k, *_ in METRICS])
        result["figure"] = str(figure(table, out / "comparison.png"))
    return result


def format_table(result: dict[str, Any]) -> str:
    """The table printed by ``deepsea compare``: each controller's value, and its change in magnitude from
    the baseline's (smaller is better for every row)."""
    table = result["table"]
    names = list(table)
    base = table.get("baseline")
    verdicts = result.get("verdict", {})
    columns: dict[str, list[str]] = {}
    for n in names:
        cells = [f"{table[n]['completed']} / {table[n]['paths']}", str(table[n]["limit_violations"])]
        for key, *_ in METRICS:
            v = table[n][key]
            cell = f"{v:.3f}" if abs(v) < 100 else f"{v:.0f}"
            if base is not None and n != "baseline" and base[key] != 0:
                cell += f" ({(abs(v) - abs(base[key])) / abs(base[key]) * 100:+.0f}%)"
            cells.append(cell)
        if verdicts:
            cells.append("-" if n not in verdicts else "met" if verdicts[n]["meets"]
                         else f"not met, {verdicts[n]['groups_better']}/3 better")
        columns[n] = cells
    labels = ["completed / paths", "limit violations"] + [label for _, label, *_ in METRICS]
    if verdicts:
        labels.append("beats the baseline (bar)")
    widths = {n: max(len(n), *(len(c) for c in columns[n])) + 2 for n in names}
    lines = [f"{'':<28}" + "".join(f"{n:>{widths[n]}}" for n in names)]
    for row, label in enumerate(labels):
        lines.append(f"{label:<28}" + "".join(f"{columns[n][row]:>{widths[n]}}" for n in names))
    if base is not None and len(names) > 1:
        lines.append("(%: change in magnitude from the baseline; smaller is better on every row)")
    if verdicts:
        lines.append("bar: every path completed with no limit broken; better on 2 of cross-track rms, deflection max")
        lines.append(
            f"and hose-force extremes (none larger, one smaller), no more than {WORSE_ALLOWED:.0%} worse on the other"
        )
    return "\n".join(lines)


def figure(table: dict[str, Any], path: Path) -> Path:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    names = list(table)
    fig = Figure(figsize=(11, 4.5), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(METRICS))
    for ax, (key, label, _, _better) in zip(axes, METRICS):
        values = [abs(table[n][key]) for n in names]
        ax.bar(range(len(names)), values, color=[f"C{i}" for i in range(len(names))])
        ax.set_xticks(range(len(names)), names, rotation=45, ha="right", fontsize="small")
        ax.set_title(textwrap.fill(label, 14), fontsize="small")
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle("controllers on modes I, II and seeded random paths (|value|, lower is better)")
    fig.savefig(path, dpi=110)
    return path
