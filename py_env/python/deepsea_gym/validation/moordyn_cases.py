"""L2 of the validation report: the pipeline against MoorDyn v2 (the ``moordyn`` package, run through its
Python API), at matched discretisation.

MoorDyn is a lumped-mass code: a line of N segments has N + 1 nodes carrying the segment masses, with axial
springs and dampers between them and bending from the nodes' curvature; points carry clump masses,
volumes and drag. Ours is a chain of rigid elements joined by six-spring connectors. Each case builds the
MoorDyn model from the same resolved system values our run uses (EA, EI, mass with contents, outer
diameter for buoyancy and drag, Cd/Ca, the buffer's and modules' masses, volumes and drag), with one
MoorDyn segment per element of ours:

1. heaving lift pipe with the buffer hanging free at its bottom (the ship heaves z_a sin(2 pi t / T),
   ramped in as ours is): top tension mean and amplitude, buffer heave amplitude; and (1b) the same pipe
   in an irregular sea, MoorDyn's top point on our ship's heave series: the spreads of both;
2. the same pipe towed: both hanging vertical at rest in still water, then the ship accelerates to a
   steady 0.5 m/s (MoorDyn's top point on the path our ship took): top tension, deflection, the lift
   pipe's lag and rise at the steady tow, and the transient's overshoot and rise time (the full set; the
   quick set compares the transient at 120 s). Not a uniform current: MoorDyn 2.7.2's initial-condition
   solvers leave currents out, so the two codes would start from different shapes;
3. the buoyed hose's static shape between the buffer's bottom joint and the miner attachment (both ends
   where our static solve puts them): module depths, force on the miner; with the modules on element
   joints (matched) and, in the full set, at the paper's arc lengths;
4. each code's speed on case 1, in the same process.

``rows(quick, out_dir)`` returns the report rows (the format shared by all levels) and writes one PNG per
case into ``out_dir``. Tolerances are fixed here, before the run, from the models' known differences;
the reason is beside each.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

import numpy as np

LEVEL = "L2"

# MoorDyn's explicit RK2 step. The stiffest mode is the 10 m lift-pipe segment's axial one (EA/L 2.1e8 N/m
# on 1.1 t, 436 rad/s) with its structural damper (BA/L/m about 380 1/s): 2 ms is stable (CFL 0.14) and
# converged: on case 1 the tension amplitude changed by 8e-6 relative between 2, 1 and 0.5 ms.
MOORDYN_DT_S = 0.002
# The ship's motion is handed to MoorDyn once per MoorDyn step. Step(x, v) moves a coupled point from x
# at the velocity v for the whole call, so a call spanning many steps with the end-of-call state both
# shifts the motion by a call and leaves a position jump at each call that the stiff top segment reads as
# hundreds of kilonewtons; one step per call with the secant velocity follows the prescribed path.
SAMPLE_S = 0.1
HEAVE_AMPLITUDE_M = 1.0
HEAVE_PERIOD_S = 8.0
# The tow: cruise speed, the command's ramp, and the window averaged at the steady tow.
TOW_SPEED_M_S = 0.5
TOW_RAMP_S = 40.0
TOW_WINDOW_S = 50.0
# The hose's lower end, as in configs/scenarios/pipe_hose_lazy_wave.toml and the coupled system's start.
HOSE_END = {"x_m": 50.0, "y_m": 0.0, "height_above_seafloor_m": 3.0, "heading_deg": 0.0}


def _num(x: float) -> str:
    """A number as MoorDyn's input reads it, at full precision."""
    return repr(float(x))


def _moordyn() -> Any:
    try:
        import moordyn  # noqa: PLC0415 (an optional test dependency)
    except ImportError as e:
        raise ImportError("the L2 validation needs MoorDyn: pip install 'deepsea-gym[test]' (or 'moordyn')") from e
    return moordyn


def _moordyn_version() -> str:
    from importlib.metadata import version  # noqa: PLC0415

    return version("moordyn")


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """MoorDyn-C prints its banner and progress to the process's stdout; keep the report's output clean."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


# ---------------------------------------------------------------------------------------------------------
# The MoorDyn model from our resolved configuration


@dataclass
class _LineType:
    name: str
    diameter_m: float
    mass_kg_m: float
    ea_n: float
    ba_n_s: float
    ei_n_m2: float
    cd: float
    ca: float
    cd_axial: float

    def row(self) -> str:
        # CaAx 0: our elements carry no axial added mass.
        return (f"{self.name} {self.diameter_m!r} {self.mass_kg_m!r} {self.ea_n!r} {self.ba_n_s!r} {self.ei_n_m2!r} "
                f"{self.cd!r} {self.ca!r} {self.cd_axial!r} 0.0")


def _line_type(name: str, pipe: dict, contents_density: float) -> _LineType:
    do, di = pipe["outer_diameter_m"], pipe["inner_diameter_m"]
    wall = math.pi / 4.0 * (do * do - di * di)
    bore = math.pi / 4.0 * di * di
    e = pipe["youngs_modulus_pa"]
    ea = e * wall
    return _LineType(
        name=name,
        # Buoyancy and drag on the outer diameter, the contents' mass in the line's: as our elements.
        diameter_m=do,
        mass_kg_m=pipe["density_kg_m3"] * wall + contents_density * bore,
        ea_n=ea,
        # Our connectors' damping is beta x stiffness, beta EA / L per segment; MoorDyn's BA is per strain
        # rate, so BA = beta EA gives the same damper on every segment.
        ba_n_s=pipe["structural_damping_s"] * ea,
        ei_n_m2=e * math.pi / 64.0 * (do**4 - di**4),
        cd=pipe["cd_normal"],
        ca=pipe["ca_normal"],
        # Both on the wetted perimeter pi D.
        cd_axial=pipe["cd_tangential"],
    )


def _input_file(system: dict, line_types: list[_LineType], points: list[str], lines: list[str],
                extra_options: str = "") -> str:
    water = system["water"]
    return "\n".join([
        "--------------------- MoorDyn Input File ------------------------------------",
        "deepsea-gym validation (L2), written from the resolved system configuration",
        "---------------------- LINE TYPES ----------------------------------------------------------------------",
        "TypeName Diam Mass/m EA BA/-zeta EI Cd Ca CdAx CaAx",
        "(name) (m) (kg/m) (N) (N-s/-) (N-m^2) (-) (-) (-) (-)",
        *[t.row() for t in line_types],
        "---------------------- POINTS ---------------------------------------",
        "ID Attachment X Y Z Mass Volume CdA Ca",
        "(#) (word/ID) (m) (m) (m) (kg) (m^3) (m^2) (-)",
        *points,
        "---------------------- LINES ----------------------------------------",
        "ID LineType AttachA AttachB UnstrLen NumSegs LineOutputs",
        "(#) (name) (ID) (ID) (m) (-) (-)",
        *lines,
        "---------------------- OPTIONS -----------------------------------------",
        "0 writeLog",
        f"{MOORDYN_DT_S!r} dtM",
        f"{water['gravity_m_s2']!r} g",
        f"{water['density_kg_m3']!r} rho",
        f"{water['depth_m']!r} WtrDpth",
        # The stationary initial-condition solver, run to a tight residual so the start is the static
        # shape (its default 1e-3 relative tension error is looser than the comparisons here).
        "1e-6 threshIC",
        "400 TmaxIC",
        "1 disableOutput",
        "1 disableOutTime",
        *([extra_options] if extra_options else []),
        "------------------------- need this line -------------------------------------",
        "",
    ])


class _MoorDyn:
    """One MoorDyn system in its own temporary folder (it writes its output files beside its input)."""

    def __init__(self, text: str, coupled_m: list[float], files: dict[str, str] | None = None):
        self.md = _moordyn()
        self._dir = tempfile.TemporaryDirectory(prefix="deepsea_moordyn_")
        path = Path(self._dir.name) / "lines.txt"
        path.write_text(text)
        for name, body in (files or {}).items():
            (Path(self._dir.name) / name).write_text(body)
        self.coupled_m = list(coupled_m)
        with _quiet():
            self.system = self.md.Create(str(path))
            t0 = time.perf_counter()
            err = self.md.Init(self.system, self.coupled_m, [0.0] * len(self.coupled_m))
            self.init_wall_s = time.perf_counter() - t0
        if err != 0:
            raise RuntimeError(f"MoorDyn Init failed with error {err}")

    def close(self) -> None:
        self.md.Close(self.system)
        self._dir.cleanup()


# ---------------------------------------------------------------------------------------------------------
# Helpers


def _first_harmonic(t: np.ndarray, y: np.ndarray, period_s: float) -> tuple[float, float]:
    """Mean and amplitude of the component at the forcing period (least squares over whole periods), so the
    axial mode's leftover ringing (0.84 s) does not count as response amplitude."""
    w = 2.0 * math.pi / period_s
    a = np.column_stack([np.ones_like(t), np.cos(w * t), np.sin(w * t)])
    c, *_ = np.linalg.lstsq(a, y, rcond=None)
    return float(c[0]), float(math.hypot(c[1], c[2]))


def _heave_m(t_s: float, ramp_s: float) -> float:
    """The ship's prescribed heave: z_a sin(2 pi t / T) under the envelope (1 - cos(pi t / T_r)) / 2 until
    T_r, as configs/system/paper.toml's ship.heave_ramp_s sets for our run (the input, not physics)."""
    r = 0.5 * (1.0 - math.cos(math.pi * t_s / ramp_s)) if 0.0 < ramp_s and t_s < ramp_s else 1.0
    return r * HEAVE_AMPLITUDE_M * math.sin(2.0 * math.pi * t_s / HEAVE_PERIOD_S)


def _heave_acceleration_m_s2(t_s: float, ramp_s: float, h: float = 1e-4) -> float:
    return (_heave_m(t_s + h, ramp_s) - 2.0 * _heave_m(t_s, ramp_s) + _heave_m(t_s - h, ramp_s)) / (h * h)


def _row(case: str, quantity: str, unit: str, reference: float, ours: float, error_kind: str, tolerance: float | None,
         source: str, note: str, plot: str | None, exception: str | None = None) -> dict:
    from . import make_row  # the package's one row builder; imported late, as the package imports this module

    return make_row(LEVEL, case, quantity, unit, reference, ours, error_kind, tolerance, source, note, plot, exception)


def _plt() -> Any:
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    return plt


def _save(plt: Any, fig: Any, path: Path, title: str) -> None:
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _lift_scenario(duration_s: float, heave_m: float, hose: bool = False) -> dict:
    s: dict[str, Any] = {
        "system": "paper",
        "components": ["ship", "lift_pipe", "buffer"] + (["hose"] if hose else []),
        "duration_s": duration_s,
        "sample_interval_s": SAMPLE_S,
        "waves": {"heave_amplitude_m": heave_m, "heave_period_s": HEAVE_PERIOD_S},
    }
    if hose:
        s["hose_end"] = dict(HOSE_END)
    return s


def _segments(ours: Any) -> int:
    """Our lift pipe's element count, as the builder laid it out (the run's resolved ``element_lengths_m``);
    MoorDyn gets as many. Each case checks it against the shape our run reports."""
    return len(ours.config["element_lengths_m"]["lift_pipe"])


def _lift_moordyn_text(system: dict, n_seg: int, extra_options: str = "") -> str:
    lp, b = system["lift_pipe"], system["buffer"]
    lift = _line_type("lift", lp, system["contents"]["density_kg_m3"])
    points = [
        "1 Coupled 0 0 0 0 0 0 0",
        # The buffer as a clump at the pipe's end: its mass, volume (buoyancy and, with Ca, added mass
        # rho V as ours), and drag on Cd x area in every direction as ours.
        f"2 Free 0 0 {-lp['length_m']!r} {b['mass_kg']!r} {b['volume_m3']!r} {b['cd'] * b['drag_area_m2']!r} "
        f"{b['added_mass_coefficient']!r}",
    ]
    return _input_file(system, [lift], points, [f"1 lift 2 1 {lp['length_m']!r} {n_seg} -"], extra_options)


@dataclass
class _HeavedRun:
    """MoorDyn's lift pipe and buffer under a prescribed heave, sampled every SAMPLE_S."""

    t_s: np.ndarray
    top_tension_n: np.ndarray
    buffer_z_m: np.ndarray
    wall_s: float
    init_wall_s: float


def _heave_moordyn(system: dict, n_seg: int, steps: int, heave_pair: Any, acceleration: Any) -> _HeavedRun:
    """Steps MoorDyn's lift pipe with the buffer ``steps`` times: in step k its top point goes from
    ``heave_pair(k)[0]`` to ``heave_pair(k)[1]`` at the secant velocity. Every SAMPLE_S (after step k, at
    index k + 1) the top tension, with the top node's inertia added back from ``acceleration(k + 1)``, and
    the buffer's depth."""
    md = _MoorDyn(_lift_moordyn_text(system, n_seg), [0.0, 0.0, 0.0])
    m = md.md
    buffer_pt = m.GetPoint(md.system, 2)
    # MoorDyn's top node is moved kinematically and the force it returns is the node's net force without
    # that node's own inertia (half a segment, 550 kg: 340 N at the heave's acceleration, 0.54 % of the
    # amplitude; it halved with 160 segments, as a node's mass does). The ship holds that node too, so its
    # m a is added back to compare the same force (our hang-off force carries the whole top element).
    top_node_mass_kg = float(np.asarray(m.GetLineNodeM(m.GetLine(md.system, 1), n_seg))[2, 2])
    every = int(round(SAMPLE_S / MOORDYN_DT_S))
    t_md, tension_md, buffer_md = [], [], []
    t0 = time.perf_counter()
    for k in range(steps):
        z0, z1 = heave_pair(k)
        f = m.Step(md.system, [0.0, 0.0, z0], [0.0, 0.0, (z1 - z0) / MOORDYN_DT_S], k * MOORDYN_DT_S, MOORDYN_DT_S)
        if (k + 1) % every == 0:
            fz = f[2] - top_node_mass_kg * acceleration(k + 1)
            t_md.append((k + 1) * MOORDYN_DT_S)
            tension_md.append(math.sqrt(f[0] ** 2 + f[1] ** 2 + fz**2))
            buffer_md.append(m.GetPointPos(buffer_pt)[2])
    wall_s = time.perf_counter() - t0
    md.close()
    return _HeavedRun(np.array(t_md), np.array(tension_md), np.array(buffer_md), wall_s, md.init_wall_s)


# ---------------------------------------------------------------------------------------------------------
# Case 1: heave


def _case_heave(quick: bool, out_dir: Path, source_base: str, config_dir: Any) -> tuple[list[dict], dict]:
    import deepsea_gym  # noqa: PLC0415

    # The heave ramps in over 8 s; the comparison fits the last four periods. The axial mode (0.84 s) is
    # barely excited by the ramp and the fit is blind to it, so 40 s already gives the periodic state.
    duration_s = 40.0 if quick else 96.0
    window_s = 4 * HEAVE_PERIOD_S
    t0 = time.perf_counter()
    ours = deepsea_gym.simulate(_lift_scenario(duration_s, HEAVE_AMPLITUDE_M), config_dir=config_dir)
    ours_wall_s = time.perf_counter() - t0
    system = ours.config["system"]
    ramp_s = system["ship"]["heave_ramp_s"]
    n_seg = _segments(ours)
    assert ours["pipe_shape_m"].shape[1] == n_seg + 2, "lift pipe joints + the buffer's bottom"

    run = _heave_moordyn(
        system, n_seg, int(round(duration_s / MOORDYN_DT_S)),
        lambda k: (_heave_m(k * MOORDYN_DT_S, ramp_s), _heave_m(k * MOORDYN_DT_S + MOORDYN_DT_S, ramp_s)),
        lambda k: _heave_acceleration_m_s2(k * MOORDYN_DT_S, ramp_s),
    )
    t_md_a, tension_md_a, buffer_md_a = run.t_s, run.top_tension_n, run.buffer_z_m

    t_ours = ours["t_s"]
    w_ours = t_ours > duration_s - window_s + 1e-9
    w_md = t_md_a > duration_s - window_s + 1e-9
    mean_o, amp_o = _first_harmonic(t_ours[w_ours], ours["lift_top_tension_n"][w_ours], HEAVE_PERIOD_S)
    mean_r, amp_r = _first_harmonic(t_md_a[w_md], tension_md_a[w_md], HEAVE_PERIOD_S)
    _, heave_o = _first_harmonic(t_ours[w_ours], ours["buffer_z_m"][w_ours], HEAVE_PERIOD_S)
    _, heave_r = _first_harmonic(t_md_a[w_md], buffer_md_a[w_md], HEAVE_PERIOD_S)

    plot = "l2_heave_top_tension.png"
    plt = _plt()
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax[0].plot(t_ours, ours["lift_top_tension_n"] / 1e3, label="ours")
    ax[0].plot(t_md_a, tension_md_a / 1e3, "--", label=source_base)
    ax[0].set_ylabel("top tension (kN)")
    ax[0].axvspan(duration_s - window_s, duration_s, color="0.9", zorder=0, label="compared")
    ax[0].legend(loc="upper right")
    ax[1].plot(t_ours, ours["buffer_z_m"] - ours["buffer_z_m"][0], label="ours")
    ax[1].plot(t_md_a, buffer_md_a - buffer_md_a[0], "--", label="MoorDyn")
    ax[1].set_ylabel("buffer heave (m)")
    ax[1].set_xlabel("t (s)")
    _save(
        plt,
        fig,
        out_dir / plot,
        f"L2 case 1: lift pipe + buffer, ship heave {HEAVE_AMPLITUDE_M} m, T {HEAVE_PERIOD_S} s",
    )

    case = "heaving lift pipe with the buffer"
    source = (
        f"{source_base}, {n_seg} segments, RK2 dtM {MOORDYN_DT_S * 1e3:g} ms, coupled top point on the "
        f"prescribed heave, buffer as a free point; first harmonic over the last {window_s:g} s of {duration_s:g} s"
    )
    rows = [
        _row(
            case,
            "top tension, mean",
            "N",
            mean_r,
            mean_o,
            "relative",
            0.002,
            source,
            "Both equal the submerged weight (pipe with slurry and buffer, 665.3 kN); tolerance 0.2 %: the "
            "mean of the quadratic drag over a cycle and the fit window, both far below it.",
            plot,
        ),
        _row(
            case,
            "top tension, amplitude",
            "N",
            amp_r,
            amp_o,
            "relative",
            0.015,
            source,
            "Mostly the inertia of 102 t (pipe, contents, buffer and its added mass) at the heave's 0.62 m/s2, "
            "slightly amplified by the axial mode. MoorDyn's value has its top node's inertia added back "
            "(see the code). Tolerance 1.5 %: our 0.1 s step (with backward Euler the amplitude fell by 0.1 % "
            "towards 0.01 s; the default θ = 0.52 damps less), the top half-segment's inertia (0.5 %, corrected, so "
            "its residue), lumped vs "
            "rigid mass distribution in the axial mode's amplification (under 0.1 % of the 1.4 % "
            "amplification).",
            plot,
        ),
        _row(
            case,
            "buffer heave amplitude",
            "m",
            heave_r,
            heave_o,
            "relative",
            0.005,
            source,
            "The ship's 1 m times the axial mode's amplification (1.4 %); tolerance 0.5 %, a third of "
            "the amplification, for the two mass and time discretisations.",
            plot,
        ),
    ]
    speed = {"sim_s": duration_s, "ours_wall_s": ours_wall_s, "moordyn_wall_s": run.wall_s,
             "moordyn_init_wall_s": run.init_wall_s, "n_seg": n_seg, "ours_dt_s": ours.config["dt_s"]}
    return rows, speed


# ---------------------------------------------------------------------------------------------------------
# Case 1b: heave in an irregular sea

# Sea state 5 in DNV-RP-C205's JONSWAP with gamma 3.3 (the JONSWAP experiment's mean, the system's
# default): about the worst in which a mining ship would operate.
IRREGULAR_SEA = {"ship.sea.spectrum": "jonswap", "ship.sea.hs_m": 4.0, "ship.sea.tp_s": 10.0}


def _case_irregular_heave(quick: bool, out_dir: Path, source_base: str, config_dir: Any) -> list[dict]:
    import deepsea_gym  # noqa: PLC0415
    from deepsea_gym import _core  # noqa: PLC0415

    duration_s = 150.0 if quick else 600.0
    start_s = 30.0  # past the ramp (8 s) and the start's transient
    scenario = {
        "system": "paper",
        "components": ["ship", "lift_pipe", "buffer"],
        "duration_s": duration_s,
        "sample_interval_s": SAMPLE_S,
        "overrides": dict(IRREGULAR_SEA),
    }
    ours = deepsea_gym.simulate(scenario, config_dir=config_dir)
    system = ours.config["system"]
    n_seg = _segments(ours)
    # MoorDyn's top point follows our ship's heave, taken from the core at every MoorDyn step: one input.
    steps = int(round(duration_s / MOORDYN_DT_S))

    def heave(at: list[float]) -> tuple[list[float], list[float]]:
        return _core.ship_heave(at, overrides=IRREGULAR_SEA, config_dir=None if config_dir is None else str(config_dir))

    z, _ = heave([k * MOORDYN_DT_S for k in range(steps + 1)])
    # The acceleration at the sampled steps only (every SAMPLE_S), by a central difference of the core's rate.
    every, h = int(round(SAMPLE_S / MOORDYN_DT_S)), 1e-4
    sampled = [k * MOORDYN_DT_S for k in range(every, steps + 1, every)]
    (_, after), (_, before) = heave([t + h for t in sampled]), heave([t - h for t in sampled])
    acceleration = [(a - b) / (2 * h) for a, b in zip(after, before)]
    run = _heave_moordyn(system, n_seg, steps, lambda k: (z[k], z[k + 1]), lambda k: acceleration[k // every - 1])
    t_md_a, tension_md_a, buffer_md_a = run.t_s, run.top_tension_n, run.buffer_z_m
    t_ours = ours["t_s"]
    w_ours, w_md = t_ours > start_s + 1e-9, t_md_a > start_s + 1e-9

    def spread(y: np.ndarray) -> float:
        return float(np.std(y))

    plot = "l2_irregular_heave_top_tension.png"
    plt = _plt()
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    ax[0].plot(t_ours, ours["ship_z_m"], label="ship heave (both codes' input)")
    ax[0].set_ylabel("ship heave (m)")
    ax[1].plot(t_ours, ours["lift_top_tension_n"] / 1e3, label="ours")
    ax[1].plot(t_md_a, tension_md_a / 1e3, "--", label=source_base)
    ax[1].axvspan(start_s, duration_s, color="0.9", zorder=0, label="compared")
    ax[1].set_ylabel("top tension (kN)")
    ax[1].legend(loc="upper right")
    ax[2].plot(t_ours, ours["buffer_z_m"] - ours["buffer_z_m"][0], label="ours")
    ax[2].plot(t_md_a, buffer_md_a - buffer_md_a[0], "--", label="MoorDyn")
    ax[2].set_ylabel("buffer heave (m)")
    ax[2].set_xlabel("t (s)")
    _save(plt, fig, out_dir / plot, "L2 case 1b: lift pipe + buffer in a JONSWAP sea, Hs 4 m, Tp 10 s")

    case = "heaving lift pipe with the buffer, irregular sea"
    source = (
        f"{source_base}, {n_seg} segments, RK2 dtM {MOORDYN_DT_S * 1e3:g} ms, coupled top point on our ship's "
        f"heave (JONSWAP Hs 4 m, Tp 10 s, gamma 3.3, through the heave RAO); standard deviation over "
        f"{start_s:g}-{duration_s:g} s"
    )
    note = ("The input of case 1 made broadband: the heave's components have periods from 3 s (below it the "
            "RAO is 0) to 20 s, all far longer than the axial mode's 0.84 s, so case 1's discretisation "
            "differences apply (1.5 %); tolerance 2 %, 0.5 % more for the wider band (the axial mode amplifies "
            "a 3 s component by 8.5 %, an 8 s one by 1.1 %).")
    return [
        _row(case, "top tension, standard deviation", "N", spread(tension_md_a[w_md]),
             spread(ours["lift_top_tension_n"][w_ours]), "relative", 0.02, source, note, plot),
        _row(case, "buffer heave, standard deviation", "m", spread(buffer_md_a[w_md]),
             spread(ours["buffer_z_m"][w_ours]), "relative", 0.01, source,
             "The ship's heave carried down 800 m, times the axial mode's amplification: case 1's buffer row "
             "allows 0.5 % (a third of the amplification at 8 s); 1 % here, as the amplification reaches "
             "8.5 % at the shortest (3 s) components, which carry a small part of the heave.", plot),
    ]


# ---------------------------------------------------------------------------------------------------------
# Case 2: the towed lift pipe


def _tow_command_m_s(t_s: float) -> float:
    """The ship's commanded surge: (1 - cos(pi t / T_r)) / 2 up to the cruise speed, then held."""
    r = 0.5 * (1.0 - math.cos(math.pi * t_s / TOW_RAMP_S)) if t_s < TOW_RAMP_S else 1.0
    return r * TOW_SPEED_M_S


def _tow_scenario(duration_s: float) -> dict:
    s = _lift_scenario(duration_s, 0.0)
    # A control per step, the ramp's value at that step's end: the DP lag then turns it into a smooth surge
    # (the ship model as configured: lag, acceleration limit).
    steps = int(round(TOW_RAMP_S / SAMPLE_S))
    s["controls"] = [{"t_s": k * SAMPLE_S, "ship_vx_m_s": _tow_command_m_s((k + 1) * SAMPLE_S), "ship_vy_m_s": 0.0}
                     for k in range(steps + 1)]
    return s


def _ship_path_m(t_s: float, t: np.ndarray, x: np.ndarray, vx: np.ndarray) -> tuple[float, float]:
    """The ship's x and surge acceleration at t_s from our sampled columns: within a step the ship's
    velocity is linear between the samples and its position the exact (trapezoidal) integral of it, as
    ship.rs advances it, so MoorDyn's top point follows our ship's path exactly."""
    dt = t[1] - t[0]
    k = min(int(t_s / dt + 1e-9), len(t) - 2)
    s = t_s - t[k]
    a = (vx[k + 1] - vx[k]) / dt
    return float(x[k] + vx[k] * s + 0.5 * a * s * s), float(a)


def _case_tow(quick: bool, out_dir: Path, source_base: str, config_dir: Any) -> list[dict]:
    """Both codes start hanging vertical at rest in still water (MoorDyn 2.7.2's initial-condition solvers
    leave currents out, so a current case would start the two from different shapes), then the ship
    accelerates to TOW_SPEED_M_S and tows. The full set runs to the steady tow; ``quick`` stops in the
    transient, at 120 s, and compares the state there."""
    import deepsea_gym  # noqa: PLC0415

    duration_s = 120.0 if quick else 800.0
    ours = deepsea_gym.simulate(_tow_scenario(duration_s), config_dir=config_dir)
    if abs(ours.config["dt_s"] - SAMPLE_S) > 1e-12:
        raise RuntimeError(f"the tow's ship path is read from samples that must be steps: dt_s {ours.config['dt_s']}")
    system = ours.config["system"]
    n_seg = _segments(ours)
    t_o = ours["t_s"]
    shape = ours["pipe_shape_m"]  # joints from the hang-off down; index n_seg is the buffer's top
    top_o, next_o, bottom_o = shape[:, 0], shape[:, 1], shape[:, n_seg]

    md = _MoorDyn(_lift_moordyn_text(system, n_seg), [0.0, 0.0, 0.0])
    m = md.md
    line = m.GetLine(md.system, 1)
    buffer_pt = m.GetPoint(md.system, 2)
    # The top node's inertia added back, as in case 1 (here 1.1 t of node with added mass at the surge's
    # 0.02 m/s2 at most: 20 N, only in the ramp).
    top_node_m = np.asarray(m.GetLineNodeM(line, n_seg))
    every = int(round(SAMPLE_S / MOORDYN_DT_S))
    n_out = int(round(duration_s / SAMPLE_S))
    force_md = np.zeros((n_out + 1, 3))
    top_md, next_md, bottom_md = (np.zeros((n_out + 1, 3)) for _ in range(3))
    top_md[0] = m.GetLineNodePos(line, n_seg)
    next_md[0] = m.GetLineNodePos(line, n_seg - 1)
    bottom_md[0] = m.GetPointPos(buffer_pt)
    x1, _ = _ship_path_m(0.0, t_o, ours["ship_x_m"], ours["ship_vx_m_s"])
    for k in range(n_out * every):
        t = k * MOORDYN_DT_S
        x0, (x1, _) = x1, _ship_path_m(t + MOORDYN_DT_S, t_o, ours["ship_x_m"], ours["ship_vx_m_s"])
        f = m.Step(md.system, [x0, 0.0, 0.0], [(x1 - x0) / MOORDYN_DT_S, 0.0, 0.0], t, MOORDYN_DT_S)
        if k == 0:
            force_md[0] = f  # the ship moves by nanometres in the first step: the static force
        if (k + 1) % every == 0:
            i = (k + 1) // every
            _, a = _ship_path_m(i * SAMPLE_S - 1e-9, t_o, ours["ship_x_m"], ours["ship_vx_m_s"])
            force_md[i] = np.asarray(f) - top_node_m @ np.array([a, 0.0, 0.0])
            top_md[i] = m.GetLineNodePos(line, n_seg)
            next_md[i] = m.GetLineNodePos(line, n_seg - 1)
            bottom_md[i] = m.GetPointPos(buffer_pt)
    md.close()
    assert len(t_o) == n_out + 1, "one MoorDyn sample per sample of ours"

    def angle_deg(upper: np.ndarray, lower: np.ndarray) -> np.ndarray:
        d = upper - lower
        return np.degrees(np.arctan2(np.hypot(d[:, 0], d[:, 1]), d[:, 2]))

    series = {
        # Our lift_deflection_deg is the chord to the lift pipe's own bottom point; pipe_shape_m holds the
        # buffer's top point, 1.5 mm of connector shear away in the tow (0.006 % of the lag).
        "ours": {"tension": ours["lift_top_tension_n"], "defl": ours["lift_deflection_deg"],
                 "top": angle_deg(top_o, next_o), "lag": top_o[:, 0] - bottom_o[:, 0], "z": bottom_o[:, 2]},
        "md": {"tension": np.linalg.norm(force_md, axis=1), "defl": angle_deg(top_md, bottom_md),
               "top": angle_deg(top_md, next_md), "lag": top_md[:, 0] - bottom_md[:, 0], "z": bottom_md[:, 2]},
    }
    window = TOW_WINDOW_S if not quick else SAMPLE_S
    last = t_o > duration_s - window + 1e-9
    before = (t_o > duration_s - 2 * window + 1e-9) & ~last

    def steady(code: str, key: str) -> float:
        return float(np.mean(series[code][key][last]))

    def settled(code: str) -> float:
        """Relative change of the lag between the last two windows: how far from steady the tow still is."""
        s = series[code]["lag"]
        return float(abs(np.mean(s[last]) / np.mean(s[before]) - 1.0))

    plot = "l2_tow_deflection.png"
    plt = _plt()
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    label_md = source_base
    for code, style, label in (("ours", "-", "ours"), ("md", "--", label_md)):
        s = series[code]
        ax[0].plot(t_o, s["defl"], style, label=label)
        ax[1].plot(t_o, (s["tension"] - s["tension"][0]) / 1e3, style, label=label)
        ax[2].plot(t_o, s["z"] - s["z"][0], style, label=label)
    ax[0].set_ylabel("lift-pipe deflection (deg)")
    ax[1].set_ylabel("top tension change (kN)")
    ax[2].set_ylabel("lift-pipe bottom rise (m)")
    ax[2].set_xlabel("t (s)")
    # Our tension's bursts in the ramp (up to 0.17 kN, every 5 s) are the axial mode kicked when the step's
    # Jacobian is refreshed (solver.pipe_jacobian_refresh_s; gone with a refresh every step): numerical,
    # and 0.03 % of the tension.
    ax0r = ax[0].twinx()
    ax0r.plot(t_o, ours["ship_vx_m_s"], ":", color="0.4", label="ship surge (right axis)")
    ax0r.set_ylabel("ship surge (m/s)")
    if not quick:
        for a in ax:
            a.axvspan(duration_s - window, duration_s, color="0.9", zorder=0)
    lines = ax[0].get_legend_handles_labels()
    extra = ax0r.get_legend_handles_labels()
    ax[0].legend(lines[0] + extra[0], lines[1] + extra[1], loc="lower right")
    _save(plt, fig, out_dir / plot, f"L2 case 2: lift pipe + buffer towed from rest to {TOW_SPEED_M_S} m/s "
          f"(ramp {TOW_RAMP_S:g} s)")

    case = "towed lift pipe with the buffer" + (" (transient, quick)" if quick else "")
    what = (f"the last {window:g} s of {duration_s:g} s" if not quick else f"t = {duration_s:g} s")
    source = (f"{source_base}, {n_seg} segments, RK2 dtM {MOORDYN_DT_S * 1e3:g} ms, coupled top point on our "
              f"ship's path (ship_x, ship_vx columns; command ramped to {TOW_SPEED_M_S} m/s over "
              f"{TOW_RAMP_S:g} s through the DP lag), buffer as a free point, still water, both from rest "
              f"hanging vertical; {what}")
    o, r = series["ours"], series["md"]
    # Tolerances, fixed from each code's own spread (measured alone, before these rows existed) and the
    # models' known differences. Steady tow at 0.5 m/s (MoorDyn, 80 segments): chord 1.879 deg, lag 26.24 m,
    # top element 2.347 deg, bottom rise 0.460 m, top tension down 320 N (the normal drag's lift on the
    # tilted pipe outweighs the 27 kN of drag in quadrature).
    #  - MoorDyn: 40 -> 80 segments moved the lag by 0.011 %, the chord by 0.016 %, the top segment's angle
    #    by 0.08 % (a 20 m vs 10 m segment), the rise by 0.02 %, the tension by 0.2 N; 2 -> 1 ms changed
    #    nothing (1e-9).
    #  - Ours: in the steady tow the linearly implicit step leaves a bias proportional to dt / L^2 (the lag
    #    at 0.1 s: -0.06 % with 10 m elements, -0.23 % with 5 m, -0.9 % with 2.5 m; 0.1 -> 0.02 s
    #    removes 4/5 of it), while dt -> 0 the three element lengths agree within 0.01 %. At the default
    #    10 m and 0.1 s: 0.06 % on the lag and chord, 0.03 % on the top angle, 0.07 % on the rise, 1 N on
    #    the tension, 0.9 N of which is the first sample's.
    #  - Not yet steady at 800 s: the slow, overdamped sway mode (the pendulum's minute period is
    #    overdamped by the 0.5 m/s drag, time constant ~75 s) leaves ~0.005 % of the lag (the last two
    #    windows' change is in the note); the same in both codes.
    #  - Model differences: the buffer's end, clamped to ours' bottom element and pinned at MoorDyn's
    #    point, within a bending length sqrt(EI / T) of 3.3 m: under 0.05 % of the lag, twice that of
    #    the rise (a second-order quantity). Tangential drag: both on pi D with the same Cd (our
    #    cd_tangential is MoorDyn's CdAx), ours per element on its axis and centre velocity, MoorDyn per
    #    node on the mean tangent; along-pipe flow is U sin(2 deg), under 1 N over the pipe. The buffer's
    #    drag (0.38 kN) acts at its centre in ours, at the pipe's end in MoorDyn: no effect on the pipe's
    #    bottom joint.
    # Sums: lag and chord 0.14 %, top angle 0.17 %, rise 0.25 %, tension change 3 N; tolerances rounded up
    # to 0.3 %, 0.3 %, 0.5 % and 15 N (5 % of the change).
    rows = []
    if quick:
        # The transient at 120 s (80 s into the steady command): both codes' own spread there is the same
        # as at the steady tow (MoorDyn 40 -> 80 segments 0.004 %; ours 10 -> 5 m and 0.1 -> 0.02 s under
        # 0.1 %), plus the mass distribution (added mass at nodes vs on elements), which a 75 s overdamped
        # mode barely sees.
        rows.append(_row(case, "lift-pipe deflection (chord from vertical) at t = 120 s", "deg", r["defl"][-1],
                         o["defl"][-1], "relative", 0.003, source,
                         "In the transient (the steady value is 1.88 deg). Tolerance 0.3 % as the steady tow's.",
                         plot))
        rows.append(_row(case, "lift-pipe bottom lag behind the ship at t = 120 s", "m", r["lag"][-1], o["lag"][-1],
                         "relative", 0.003, source, "Horizontal distance of the lift pipe's bottom joint behind "
                         "its top. Tolerance 0.3 % as the steady tow's.", plot))
        return rows
    for code in ("ours", "md"):
        if settled(code) > 1e-3:
            raise RuntimeError(f"tow not steady in {code}: the lag changed by {settled(code):.2e} between windows")
    settle_note = (f" Steady: the lag changed by {settled('md'):.1e} (MoorDyn) and {settled('ours'):.1e} (ours) "
                   f"between the last two {window:g} s windows.")
    d_tension = {c: steady(c, "tension") - float(series[c]["tension"][0]) for c in ("ours", "md")}
    d_z = {c: steady(c, "z") - float(series[c]["z"][0]) for c in ("ours", "md")}
    rows += [
        _row(case, "top tension, steady tow", "N", steady("md", "tension"), steady("ours", "tension"), "relative",
             0.002, source, "Within 0.05 % of the still-water weight; tolerance 0.2 % as case 1's mean (whose "
             "0.02 % weight difference it carries)." + settle_note, plot),
        _row(case, "top tension change, rest to steady tow", "N", d_tension["md"], d_tension["ours"], "absolute",
             15.0, source, "The drag's lift on the tilted pipe (down) against the drag in quadrature (up), each "
             "code against its own start, so the weight's offset cancels. Tolerance 15 N: 5 times the 3 N of "
             "the two codes' own spread (see the code). Our tension's bursts in the ramp (plot, up to "
             "0.17 kN) are numerical: the axial mode kicked at each Jacobian refresh.", plot),
        _row(case, "lift-pipe deflection (chord from vertical), steady tow", "deg", steady("md", "defl"),
             steady("ours", "defl"), "relative", 0.003, source,
             "Chord from the top joint to the bottom joint, our lift_deflection_deg. Tolerance 0.3 %: our "
             "time step's steady bias 0.06 %, the buffer's clamped vs pinned end 0.05 %, MoorDyn's "
             "segments 0.02 %.", plot),
        _row(case, "lift-pipe top angle from vertical (top element), steady tow", "deg", steady("md", "top"),
             steady("ours", "top"), "relative", 0.003, source,
             "The top 10 m element's (MoorDyn: segment's) angle, pinned at the ship in both. Tolerance 0.3 %: "
             "MoorDyn's 0.08 % between 20 and 10 m segments, our step's 0.03 %.", plot),
        _row(case, "lift-pipe bottom lag behind the ship, steady tow", "m", steady("md", "lag"),
             steady("ours", "lag"), "relative", 0.003, source,
             "Horizontal distance of the bottom joint behind the top. Tolerance 0.3 % as the chord's.", plot),
        _row(case, "lift-pipe bottom rise, rest to steady tow", "m", d_z["md"], d_z["ours"], "relative", 0.005,
             source, "The buffer's depth change (second order in the tilt, plus 0.1 mm of less stretch). "
             "Tolerance 0.5 %: twice the chord's sources.", plot),
    ]
    # The transient. The sway mode is overdamped at this speed: the deflection rises monotonically, so the
    # overshoot (its largest value above its end value) is zero in a converged run; an underdamped pendulum
    # would overshoot by percent. The rise time is set by drag against the restoring weight.
    overshoot = {c: float(np.max(series[c]["defl"]) / series[c]["defl"][-1] - 1.0) for c in ("ours", "md")}
    t90 = {c: float(t_o[np.argmax(series[c]["defl"] > 0.9 * steady(c, "defl"))]) for c in ("ours", "md")}
    rows += [
        _row(case, "deflection overshoot above its end value (transient)", "-", overshoot["md"], overshoot["ours"],
             "absolute", 1e-3, source, "max(deflection) / deflection(end) - 1: overdamped, monotonic rise in "
             "both. Tolerance 0.1 % of the deflection, under the steady tolerance; a lightly damped "
             "pendulum would show percent.", plot),
        _row(case, "deflection rise time to 90 % of its steady value (transient)", "s", t90["md"], t90["ours"],
             "absolute", 1.0, source, "From the start of the ramp. Tolerance 1 s: the 0.1 s sampling, our "
             "element length (0.3 s from 10 to 5 m) and the 90 % level's own uncertainty (0.3 s at the "
             "rise's slope).", plot),
    ]
    return rows


# ---------------------------------------------------------------------------------------------------------
# Case 3: the buoyed hose's static shape


def _along(points: np.ndarray, arc_m: float, joint_arcs_m: np.ndarray) -> np.ndarray:
    """The point at arc length arc_m along a chain of straight elements whose joints, ``points``, sit at the
    arc lengths ``joint_arcs_m``."""
    k = min(int(np.searchsorted(joint_arcs_m, arc_m, side="right")) - 1, len(points) - 2)
    f = (arc_m - joint_arcs_m[k]) / (joint_arcs_m[k + 1] - joint_arcs_m[k])
    return points[k] + f * (points[k + 1] - points[k])


# The hose cases: where the modules sit and how ours bends at them. MoorDyn's hose is three lines joined at
# a Free point per module, and a point carries no moment, so MoorDyn's hose is hinged at its modules; ours
# bends through a clamp-on module as anywhere else ("continuous") unless hose.module_joints = "hinged".
HOSE_PLACEMENTS = {
    "joints": "modules on element joints",
    "hinged": "modules on element joints, the hose hinged there in both codes",
    "paper": "paper placement",
    "paper_joint_at_each_module": "paper placement, our hose with a joint at each module",
    "paper_joint_at_each_module_hinged": "paper placement, a joint at each module, the hose hinged there in both codes",
}
# The placements whose hose has the same structure in both codes (hinged at the modules' points).
HINGED_PLACEMENTS = ("hinged", "paper_joint_at_each_module_hinged")


def _case_hose(out_dir: Path, source_base: str, placement: str, config_dir: Any,
               overrides: dict | None = None) -> list[dict]:
    """The static hose. ``placement`` "joints" moves the modules to the nearest element joints (130 m and 270
    m) in both codes, the matched discretisation; "hinged" also drops our bending springs at those joints,
    the matched structure (MoorDyn's lines meet at the modules' points); "paper" keeps the paper's 134 m and
    267 m, which ours places inside rigid elements (see the tolerances' comment); the two
    "paper_joint_at_each_module" placements keep them and give ours a joint at each (hose.element_layout),
    continuous or, "_hinged", hinged there as MoorDyn's. ``overrides`` go to our
    system as well (and so to MoorDyn's, built from it): docs/hose_moordyn_refinement.py's element lengths."""
    import deepsea_gym  # noqa: PLC0415

    scenario = _lift_scenario(SAMPLE_S, 0.0, hose=True)
    label = HOSE_PLACEMENTS[placement]
    moved_overrides: dict[str, Any] = dict(overrides or {})
    if placement.startswith("paper_joint_at_each_module"):
        moved_overrides["hose.element_layout"] = "joint_at_each_module"
        if placement in HINGED_PLACEMENTS:
            moved_overrides["hose.module_joints"] = "hinged"
    elif placement != "paper":
        paper = deepsea_gym.load_system("paper", config_dir=config_dir)["hose"]
        # The default elements' joints (130 m and 270 m), which shorter elements that divide them keep.
        step = paper["element_length_m"]
        moved = [dict(b, arc_length_m=step * round(b["arc_length_m"] / step)) for b in paper["buoyancy_modules"]]
        moved_overrides["hose.buoyancy_modules"] = moved
        if placement == "hinged":
            moved_overrides["hose.module_joints"] = "hinged"
    if moved_overrides:
        scenario["overrides"] = moved_overrides
    ours = deepsea_gym.simulate(scenario, config_dir=config_dir)
    system = ours.config["system"]
    hose = system["hose"]
    # Our layout as the builder made it (a joint at each module, or equal elements).
    lengths = ours.config["element_lengths_m"]
    n_lift, n_hose = len(lengths["lift_pipe"]), len(lengths["hose"])
    joint_arcs = np.concatenate([[0.0], np.cumsum(lengths["hose"])])
    joints = ours["pipe_shape_m"][0]  # the static shape, at t = 0
    hose_joints = joints[n_lift + 1:]
    assert len(hose_joints) == n_hose + 1
    modules = sorted(hose["buoyancy_modules"], key=lambda b: b["arc_length_m"])
    ours_modules = [_along(hose_joints, b["arc_length_m"], joint_arcs) for b in modules]

    # MoorDyn: the hose as lines between the fixed buffer joint, a free point per module and the fixed
    # miner attachment, the segments split among the lines as near our 10 m as whole numbers allow.
    rho, g = system["water"]["density_kg_m3"], system["water"]["gravity_m_s2"]
    ht = _line_type("hose", hose, system["contents"]["density_kg_m3"])
    top, end = hose_joints[0], hose_joints[-1]
    points = [f"1 Fixed {_num(top[0])} {_num(top[1])} {_num(top[2])} 0 0 0 0"]
    for i, (b, p) in enumerate(zip(modules, ours_modules)):
        # Net buoyancy B = (V rho - m) g gives the volume; added mass Ca rho V = the module's.
        volume = (b["net_buoyancy_n"] + b["mass_kg"] * g) / (rho * g)
        points.append(f"{i + 2} Free {_num(p[0])} {_num(p[1])} {_num(p[2])} {_num(b['mass_kg'])} {_num(volume)} "
                      f"{_num(b['cd'] * b['drag_area_m2'])} {_num(b['added_mass_kg'] / (rho * volume))}")
    points.append(f"{len(modules) + 2} Fixed {_num(end[0])} {_num(end[1])} {_num(end[2])} 0 0 0 0")
    arcs = [0.0] + [b["arc_length_m"] for b in modules] + [hose["length_m"]]
    # MoorDyn's segments per line: as many as our elements up to the joint nearest each module (a module
    # exactly half-way between two joints takes the upper one).
    cuts = [0] + [int(np.argmin(np.abs(joint_arcs - a))) for a in arcs[1:-1]] + [n_hose]
    lines = [f"{i + 1} hose {i + 1} {i + 2} {_num(arcs[i + 1] - arcs[i])} {cuts[i + 1] - cuts[i]} -"
             for i in range(len(arcs) - 1)]
    # MoorDyn's stationary IC solver stalled here (300 N left on the module points after 1000 s); its
    # dynamic relaxation with the drag scaled by 20 settles them to about 1 N. Drag does not enter the
    # static shape in still water.
    md = _MoorDyn(_input_file(system, [ht], points, lines, "1 ICgenDynamic\n20 CdScaleIC"), [])
    m = md.md
    md_modules = [np.array(m.GetPointPos(m.GetPoint(md.system, i + 2))) for i in range(len(modules))]
    # A fixed point's net force is not computed; the force the hose exerts on it is the net force of the
    # last line's end node (its segment's tension with the half segment's weight), which a point sums.
    last = m.GetLine(md.system, len(lines))
    miner_force = np.array(m.GetLineNodeForce(last, m.GetLineN(last)))
    md_shape = [np.array([m.GetLineNodePos(m.GetLine(md.system, i + 1), j) for j in range(cuts[i + 1] - cuts[i] + 1)])
                for i in range(len(lines))]
    md.close()

    plot = f"l2_hose_static_shape_{placement}.png"
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 6))
    ax.plot(hose_joints[:, 0], hose_joints[:, 2], "-", label="ours")
    for i, s in enumerate(md_shape):
        ax.plot(s[:, 0], s[:, 2], "--", color="C1", label=source_base if i == 0 else None)
    for i, (p, q) in enumerate(zip(ours_modules, md_modules)):
        ax.plot(p[0], p[2], "o", color="C0", ms=9, label="modules (ours)" if i == 0 else None)
        ax.plot(q[0], q[2], "x", color="C1", ms=11, mew=2, label="modules (MoorDyn)" if i == 0 else None)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_aspect("equal")
    # Outside the axes: the equal-aspect plot is tall and narrow and a legend inside hid the curves.
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    _save(plt, fig, out_dir / plot, f"L2 case 3: the buoyed hose's static shape, still water ({label})")

    arcs_text = ", ".join(f"{b['arc_length_m']:g}" for b in modules)
    case = f"buoyed hose, static shape ({label}: {arcs_text} m)"
    source = (
        f"{source_base}, {n_hose} segments in {len(lines)} lines "
        f"({'/'.join(str(cuts[i + 1] - cuts[i]) for i in range(len(lines)))}) "
        "joined by free points for the modules, ends fixed at our static solve's buffer bottom joint and "
        "hose end, dynamic relaxation IC (CdScaleIC 20, threshIC 1e-6)"
    )
    # Tolerances, from MoorDyn's own spread (measured on both placements, MoorDyn alone, before these rows
    # existed: 40 -> 80 segments, EI -> EI/2, EI -> EI/100): module depths moved by at most 0.4 m, the
    # vertical force by at most 0.9 %, the horizontal force by 60 N (segments), 310 N (EI/2) and 750 N
    # (EI/100). The horizontal force exists only through bending in a pinned-pinned hose, so where the two
    # hoses differ in structure ("joints": MoorDyn's hinged at the modules' points, ours continuous) it is
    # held to the size of its bending part, 750 N. With the hose hinged at the modules in both ("hinged", the
    # matched structure) it is held to twice MoorDyn's own change from 40 to 80 segments there (62 N,
    # measured before that row existed): 125 N. At the paper's 134 m and 267 m ours puts a module 4 m and 7 m
    # along a rigid 10 m element that must then span the sharp turn at the arch's crest; MoorDyn turns at the
    # module's node. MoorDyn's miner force moves by 1 % between the two placements, ours by 7 %: a genuine
    # discretisation difference of ours, reported as such, not widened away.
    exception = (None if placement != "paper" else "Paper placement: ours puts the module inside a rigid element "
                 "spanning the arch's sharp turn (MoorDyn at a node); where it leaves the tolerance that is this "
                 "genuine discretisation difference of ours (ours moves 7 % between placements, MoorDyn 1 %); see "
                 "the matched rows with the modules on joints, and the rows with a joint at each module "
                 "(hose.element_layout = \"joint_at_each_module\") at this placement, which pass.")
    rows = []
    for i, (b, p, q) in enumerate(zip(modules, ours_modules, md_modules)):
        rows.append(_row(case, f"module {i + 1} depth (z at {b['arc_length_m']:g} m from the buffer)", "m",
                         float(q[2]), float(p[2]), "absolute", 1.0, source,
                         "Tolerance 1 m: 2.5 times MoorDyn's own spread with segments and bending (0.4 m).",
                         plot, exception))
    vert_o, long_o = float(ours["hose_force_vert_n"][0]), float(ours["hose_force_long_n"][0])
    rows.append(_row(case, "force on the miner, vertical (up)", "N", float(miner_force[2]), vert_o, "relative", 0.02,
                     source, "The hose's pull on its lower end's attachment. Tolerance 2 %: twice MoorDyn's own "
                     "0.9 % spread.", plot, exception))
    if placement in HINGED_PLACEMENTS:
        horizontal_tolerance_n, horizontal_note = 125.0, (
            "Small (the hose arrives nearly vertical) and set by bending. Both hoses "
            "hinged at the modules, the same structure: tolerance 125 N, twice MoorDyn's own change from 40 to 80 "
            "segments here (62 N).")
    else:
        horizontal_tolerance_n, horizontal_note = 750.0, (
            "Small (1.7 % of the vertical; the hose arrives nearly vertical) and set by bending: tolerance 750 N, "
            "the change of MoorDyn's own value when its EI goes to EI/100. Ours pushes the ends apart slightly "
            "where MoorDyn pulls them together: MoorDyn's lines meet at the modules' points, which carry no "
            "moment, so its hose is hinged there, where ours bends through the clamp-on modules. Hinged there "
            "too (hose.module_joints = \"hinged\", the rows 'hinged there in both codes') ours pulls as "
            "MoorDyn's does. Not the buffer's clamp: pinned (buffer.hose_joint) it moves by under 0.3 N.")
    rows.append(_row(case, "force on the miner, horizontal (along +x, the heading)", "N", float(miner_force[0]),
                     long_o, "absolute", horizontal_tolerance_n, source, horizontal_note, plot, exception))
    return rows


# ---------------------------------------------------------------------------------------------------------


def rows(quick: bool, out_dir: Path, *, config_dir: Any = None) -> list[dict]:
    """The L2 rows (ours against MoorDyn) and one PNG per case in ``out_dir``, our side on the paper system
    of ``config_dir`` (the ``configs/`` folder; found as ``simulate`` finds it by default); raises
    ImportError without MoorDyn. ``quick`` shortens the dynamic runs and stops the tow in its transient (about 15 s in
    all;
    the full set about 35 s)."""
    _moordyn()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    base = f"MoorDyn {_moordyn_version()}"
    out: list[dict] = []
    heave_rows, speed = _case_heave(quick, out_dir, base, config_dir)
    out += heave_rows
    out += _case_irregular_heave(quick, out_dir, base, config_dir)
    out += _case_tow(quick, out_dir, base, config_dir)
    out += _case_hose(out_dir, base, "joints", config_dir)
    out += _case_hose(out_dir, base, "hinged", config_dir)
    if not quick:
        out += _case_hose(out_dir, base, "paper", config_dir)
        out += _case_hose(out_dir, base, "paper_joint_at_each_module", config_dir)
        out += _case_hose(out_dir, base, "paper_joint_at_each_module_hinged", config_dir)
    ours_speed = speed["sim_s"] / speed["ours_wall_s"]
    md_speed = speed["sim_s"] / speed["moordyn_wall_s"]
    out.append(_row(
        "speed on case 1 (heaving lift pipe with the buffer)", "speed (simulated s per wall s)", "sim s / wall s",
        md_speed, ours_speed, "relative", None,
        f"{base}, {speed['n_seg']} segments, RK2 dtM {MOORDYN_DT_S * 1e3:g} ms, stepped from Python one dtM per call",
        f"informational: ours is {ours_speed / md_speed:.0f}x MoorDyn's speed on the same {speed['sim_s']:g} "
        f"simulated s, one thread, in the same process. Ours: linearly implicit {speed['ours_dt_s']:g} s step, "
        f"whole simulate() call (static solve included). MoorDyn: time stepping only (its stationary IC solve "
        f"took {speed['moordyn_init_wall_s']:.2f} s more), explicit steps as its stability needs.", None))
    return out
