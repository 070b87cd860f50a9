"""PNG figures of a miner or pipeline run. Uses matplotlib's Agg canvas directly: no display, no pyplot
state."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

Series = Mapping[str, np.ndarray]

# Heading arrows drawn along the path.
_ARROWS = 16


def _figure(rows: int, height_per_row: float = 2.6) -> tuple[Figure, list]:
    fig = Figure(figsize=(9.0, 0.8 + height_per_row * rows), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    return fig, list(axes)


def _save(fig: Figure, path: Path, title: str) -> Path:
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    return path


def _time_axes(axes: list, t: np.ndarray) -> None:
    for ax in axes:
        ax.grid(True, alpha=0.3)
        if len(t):
            ax.set_xlim(float(t[0]), float(t[-1]))
    axes[-1].set_xlabel("time t [s]")


def _legend(ax) -> None:
    ax.legend(loc="best", fontsize="small")


def trajectory(res: Series, path: Path, title: str) -> Path:
    """World x-y path of the mass centre with heading arrows (yaw from +x, counter-clockwise)."""
    fig = Figure(figsize=(8.0, 7.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    x, y, yaw = res["miner_x_m"], res["miner_y_m"], np.radians(res["miner_yaw_deg"])
    ax.plot(x, y, color="tab:blue", lw=1.5, label="mass centre")
    if len(x):
        idx = np.unique(np.linspace(0, len(x) - 1, _ARROWS).round().astype(int))
        span = max(float(np.ptp(x)), float(np.ptp(y)), 1.0)
        ax.quiver(x[idx], y[idx], np.cos(yaw[idx]), np.sin(yaw[idx]), color="tab:red", angles="xy",
                  scale_units="xy", scale=12.0 / span, width=0.004, label="heading")
        ax.plot(x[0], y[0], "o", color="tab:green", label="start")
        ax.plot(x[-1], y[-1], "s", color="black", label="end")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("world x (east) [m]")
    ax.set_ylabel("world y (north) [m]")
    ax.grid(True, alpha=0.3)
    _legend(ax)
    return _save(fig, path, f"{title}: trajectory")


def speeds_slip(res: Series, path: Path, title: str) -> Path:
    """Track speeds and body velocities, yaw rate, and track slips over time."""
    t = res["t_s"]
    fig, (ax_v, ax_r, ax_s) = _figure(3)
    ax_v.plot(t, res["track_speed_left_m_s"], label="track left")
    ax_v.plot(t, res["track_speed_right_m_s"], label="track right", ls="--")
    ax_v.plot(t, res["miner_u_m_s"], label="miner u (forward)")
    ax_v.plot(t, res["miner_v_m_s"], label="miner v (left)")
    ax_v.set_ylabel("speed [m/s]")
    _legend(ax_v)
    ax_r.plot(t, res["miner_yaw_rate_deg_s"], color="tab:purple")
    ax_r.set_ylabel("yaw rate [deg/s]")
    ax_s.plot(t, res["slip_left"], label="left")
    ax_s.plot(t, res["slip_right"], label="right", ls="--")
    ax_s.set_ylabel("slip [-]")
    _legend(ax_s)
    _time_axes([ax_v, ax_r, ax_s], t)
    return _save(fig, path, f"{title}: speeds and slip")


def forces(res: Series, path: Path, title: str) -> Path:
    """Track thrusts, total resistance and sinkage over time."""
    t = res["t_s"]
    fig, (ax_f, ax_z) = _figure(2, 3.2)
    ax_f.plot(t, res["thrust_left_n"] / 1e3, label="thrust left")
    ax_f.plot(t, res["thrust_right_n"] / 1e3, label="thrust right", ls="--")
    ax_f.plot(t, res["resistance_total_n"] / 1e3, label="resistance total")
    ax_f.set_ylabel("force [kN]")
    _legend(ax_f)
    ax_z.plot(t, res["miner_sinkage_m"] * 1e3, color="tab:brown")
    ax_z.set_ylabel("sinkage [mm]")
    _time_axes([ax_f, ax_z], t)
    return _save(fig, path, f"{title}: forces")


def pipeline(res: Series, path: Path, title: str) -> Path:
    """Ship and buffer tracks (top view), the pipe's shape at four instants (side and top views),
    lift-pipe deflection and top tension over time."""
    t = res["t_s"]
    hose = "hose_force_vert_n" in res
    fig = Figure(figsize=(9.0, 15.5 if hose else 13.0), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(6 if hose else 5, 1)
    ax_top, ax_side, ax_plan, ax_defl, ax_tension = axes[:5]
    shape = res.get("pipe_shape_m")
    if shape is not None and len(t):
        for k in np.linspace(0, len(t) - 1, 4).round().astype(int):
            pts = shape[k]
            ax_side.plot(pts[:, 0], pts[:, 2], label=f"t = {t[k]:.0f} s")
            ax_plan.plot(pts[:, 0], pts[:, 1], label=f"t = {t[k]:.0f} s")
    ax_side.set_xlabel("x (east) [m]")
    ax_side.set_ylabel("z [m]")
    ax_side.grid(True, alpha=0.3)
    _legend(ax_side)
    ax_plan.set_xlabel("x (east) [m]")
    ax_plan.set_ylabel("y (north) [m]")
    ax_plan.grid(True, alpha=0.3)
    ax_top.plot(res["ship_x_m"], res["ship_y_m"], label="ship")
    ax_top.plot(res["buffer_x_m"], res["buffer_y_m"], label="buffer")
    ax_top.set_xlabel("x (east) [m]")
    ax_top.set_ylabel("y (north) [m]")
    ax_top.set_aspect("equal", adjustable="datalim")
    ax_top.grid(True, alpha=0.3)
    _legend(ax_top)
    ax_defl.plot(t, res["lift_deflection_deg"], label="deflection (chord)")
    ax_defl.plot(t, res["lift_max_tilt_deg"], label="largest element tilt")
    ax_defl.set_ylabel("angle from vertical [deg]")
    _legend(ax_defl)
    ax_tension.plot(t, res["lift_top_tension_n"] / 1e3, label="lift pipe, top")
    ax_tension.set_ylabel("tension [kN]")
    time_axes = [ax_defl, ax_tension]
    if hose:
        ax_tension.plot(t, res["hose_top_tension_n"] / 1e3, label="hose, top")
        _legend(ax_tension)
        ax_hose = axes[5]
        for key, label in (("hose_force_long_n", "longitudinal"), ("hose_force_lat_n", "lateral"),
                           ("hose_force_vert_n", "vertical")):
            ax_hose.plot(t, res[key] / 1e3, label=label)
        ax_hose.set_ylabel("hose force on its end [kN]")
        _legend(ax_hose)
        time_axes.append(ax_hose)
    _time_axes(time_axes, t)
    return _save(fig, path, f"{title}: pipeline")


def write_all(res: Series, out_dir: Path, title: str) -> list[Path]:
    """Write the figures of the run into ``out_dir``: for a miner trajectory.png, speeds_slip.png and
    forces.png; for a pipeline pipeline.png."""
    out_dir = Path(out_dir)
    if "miner_x_m" not in res:
        return [pipeline(res, out_dir / "pipeline.png", title)]
    return [trajectory(res, out_dir / "trajectory.png", title),
            speeds_slip(res, out_dir / "speeds_slip.png", title),
            forces(res, out_dir / "forces.png", title)]


def _paper_band(ax, lo: float, hi: float, label: str) -> None:
    ax.axhspan(lo, hi, color="0.85", alpha=0.5, label=label)


def evaluation_figures(res: Series, summary: Mapping, out_dir: Path) -> list[Path]:
    """The paper's Figs. 13-15 for a coupled run: trajectories of ship, buffer and miner (top view) with
    the pipe's side view; the hose's force on the miner in its body frame; the lift pipe's deflection."""
    out_dir = Path(out_dir)
    title = f"{summary.get('path', '')} ({summary.get('controller', '')}, {summary.get('status', '')})"
    t = res["t_s"]
    paths = []

    fig = Figure(figsize=(11.0, 5.2), layout="constrained")
    FigureCanvasAgg(fig)
    top, side = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.2, 1.0]})
    top.plot(res["ship_x_m"], res["ship_y_m"], label="ship", lw=1.2)
    top.plot(res["buffer_x_m"], res["buffer_y_m"], label="buffer", lw=1.2)
    top.plot(res["miner_x_m"], res["miner_y_m"], label="miner", lw=1.6)
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.grid(True, alpha=0.3)
    _legend(top)
    top.set_title("trajectories (top view)")
    shape = res.get("pipe_shape_m")
    if shape is not None and len(shape):
        for k in np.linspace(0, len(shape) - 1, 4).astype(int):
            p = shape[k]
            horizontal = np.hypot(p[:, 0] - p[0, 0], p[:, 1] - p[0, 1])
            side.plot(horizontal, p[:, 2], label=f"t = {t[k]:.0f} s")
    side.set_xlabel("horizontal distance from the ship [m]")
    side.set_ylabel("z [m]")
    side.grid(True, alpha=0.3)
    _legend(side)
    side.set_title("pipe shape (side view)")
    paths.append(_save(fig, out_dir / "trajectories.png", f"{title}: trajectories (paper Fig. 13)"))

    # The paper's values come with the summary (deepsea_core's PAPER table), so the figures cannot drift
    # from the comparison; the vertical band is the paper's mean +- 0.5 kN, its figure's line width.
    paper = {row["key"]: row["paper"] / (1e3 if row["unit"] == "N" else 1.0) for row in summary["paper_comparison"]}
    fig, axes = _figure(3, 2.2)
    for ax, key, label, band in (
        (
            axes[0],
            "hose_force_long_n",
            "longitudinal [kN]",
            (paper["hose_force_long_min_n"], paper["hose_force_long_max_n"]),
        ),
        (
            axes[1],
            "hose_force_lat_n",
            "lateral [kN]",
            (-paper["hose_force_lat_absmax_n"], paper["hose_force_lat_absmax_n"]),
        ),
        (
            axes[2],
            "hose_force_vert_n",
            "vertical [kN]",
            (paper["hose_force_vert_mean_n"] - 0.5, paper["hose_force_vert_mean_n"] + 0.5),
        ),
    ):
        _paper_band(ax, *band, "paper's reported range")
        ax.plot(t, res[key] / 1e3, label="this run")
        ax.set_ylabel(label)
        _legend(ax)
    _time_axes(axes, t)
    paths.append(
        _save(fig, out_dir / "hose_force.png", f"{title}: hose force on the miner, body frame (paper Fig. 14)")
    )

    fig, axes = _figure(2, 2.4)
    axes[0].plot(t, res["lift_deflection_deg"], label="chord from vertical")
    limit, straight, turns = (summary["lift_deflection_limit_deg"], paper["lift_deflection_max_first_straight_deg"],
                              paper["lift_deflection_max_from_first_turn_deg"])
    axes[0].axhline(limit, color="r", ls="--", lw=1.0, label=f"design limit {limit:g} deg")
    axes[0].axhline(straight, color="0.5", ls=":", lw=1.0, label=f"paper: {straight:g} deg max on straights")
    axes[0].axhline(turns, color="0.5", ls="-.", lw=1.0, label=f"paper: {turns:g} deg in and after turns")
    axes[0].set_ylabel("lift-pipe deflection [deg]")
    _legend(axes[0])
    axes[1].plot(t, res["cross_track_m"], label="cross-track error")
    axes[1].set_ylabel("cross-track [m]")
    _legend(axes[1])
    _time_axes(axes, t)
    paths.append(_save(fig, out_dir / "deflection.png", f"{title}: lift-pipe deflection (paper Fig. 15)"))
    return paths
