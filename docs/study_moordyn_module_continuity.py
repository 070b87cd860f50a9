"""A study for issue 37 item 2 (the hose's horizontal force on the miner): MoorDyn's static hose with each
buoyancy module as a free rigid Rod, the hose's lines cantilevered to its ends, so that bending passes
through the module as it does through our joint, beside `deepsea validate`'s L2 case 3, where MoorDyn's
lines meet at a free Point (pinned: no moment across a module). Prints, for the modules on 10 m joints and
at the paper's placement, both codes' module depths and force on the miner.

    python docs/study_moordyn_module_continuity.py [ROD_LENGTH_M ...]   (default 0.5 1 2)

Not a validation row: MoorDyn's force on the miner moves by 2 % with the rod's length here, more than its
own spread in case 3, so it is no reference yet (docs/validation.md).
"""

from __future__ import annotations

import math
import sys

import numpy as np

import deepsea_gym
from deepsea_gym.validation import moordyn_cases as mc


def study(rod_m: float, on_joints: bool) -> str:
    scenario = mc._lift_scenario(mc.SAMPLE_S, 0.0, hose=True)
    if on_joints:
        paper = deepsea_gym.load_system("paper")["hose"]
        scenario["overrides"] = {"hose.buoyancy_modules": [
            dict(b, arc_length_m=10.0 * round(b["arc_length_m"] / 10.0)) for b in paper["buoyancy_modules"]]}
    ours = deepsea_gym.simulate(scenario)
    system = ours.config["system"]
    hose = system["hose"]
    n_lift = len(mc._element_lengths(ours.config, "lift_pipe"))
    lengths = mc._element_lengths(ours.config, "hose")
    joints = ours["pipe_shape_m"][0][n_lift + 1:]
    arcs_of_joints = np.concatenate([[0.0], np.cumsum(lengths)])
    modules = sorted(hose["buoyancy_modules"], key=lambda b: b["arc_length_m"])
    at = [int(np.argmin(np.abs(arcs_of_joints - b["arc_length_m"]))) for b in modules]
    rho, g = system["water"]["density_kg_m3"], system["water"]["gravity_m_s2"]
    line = mc._line_type("hose", hose, system["contents"]["density_kg_m3"])
    top, end = joints[0], joints[-1]
    points = [f"1 Fixed {' '.join(mc._num(x) for x in top)} 0 0 0 0",
              f"2 Fixed {' '.join(mc._num(x) for x in end)} 0 0 0 0"]
    outer_m2 = math.pi / 4.0 * hose["outer_diameter_m"] ** 2
    rod_types, rods = [], []
    for i, (b, j) in enumerate(zip(modules, at)):
        # The rod replaces rod_m of hose: it carries the module and that hose's mass and displacement.
        tangent = (joints[j + 1] - joints[j - 1]) / np.linalg.norm(joints[j + 1] - joints[j - 1])
        volume = (b["net_buoyancy_n"] + b["mass_kg"] * g) / (rho * g) + outer_m2 * rod_m
        mass = b["mass_kg"] + line.mass_kg_m * rod_m
        diameter = math.sqrt(4.0 * volume / (math.pi * rod_m))
        added = b["added_mass_kg"] / (rho * volume)
        rod_types.append(f"module{i + 1} {diameter!r} {mass / rod_m!r} 0.0 {added!r} 0 0")
        a, z = joints[j] - tangent * rod_m / 2.0, joints[j] + tangent * rod_m / 2.0
        ends_m = " ".join(mc._num(x) for x in (*a, *z))
        rods.append(f"{i + 1} module{i + 1} Free {ends_m} 1 -")
    arcs = [0.0] + [b["arc_length_m"] for b in modules] + [hose["length_m"]]
    cuts = [0] + at + [len(lengths)]
    starts = ["1"] + [f"R{i + 1}B" for i in range(len(modules))]
    ends = [f"R{i + 1}A" for i in range(len(modules))] + ["2"]
    lines = []
    for i in range(len(arcs) - 1):
        cut = rod_m / 2.0 * ((i > 0) + (i < len(modules)))
        length = mc._num(arcs[i + 1] - arcs[i] - cut)
        lines.append(f"{i + 1} hose {starts[i]} {ends[i]} {length} {cuts[i + 1] - cuts[i]} -")
    text = mc._input_file(system, [line], points, lines, "1 ICgenDynamic\n20 CdScaleIC", rod_types, rods)
    md = mc._MoorDyn(text, [])
    m = md.md
    rods_md = [m.GetRod(md.system, i + 1) for i in range(len(modules))]
    depths = [0.5 * (m.GetRodNodePos(r, 0)[2] + m.GetRodNodePos(r, 1)[2]) for r in rods_md]
    last = m.GetLine(md.system, len(lines))
    force = np.array(m.GetLineNodeForce(last, m.GetLineN(last)))
    md.close()
    placement = "modules on 10 m joints" if on_joints else "paper placement"
    ours_long_n, ours_vert_n = float(ours["hose_force_long_n"][0]), float(ours["hose_force_vert_n"][0])
    return (f"| {placement} | {rod_m:g} | {', '.join(f'{d:.2f}' for d in depths)} | "
            f"{', '.join(f'{joints[j][2]:.2f}' for j in at)} | {force[0]:.0f} | {ours_long_n:.0f} | "
            f"{force[2]:.0f} | {ours_vert_n:.0f} |")


def main() -> None:
    rods_m = [float(a) for a in sys.argv[1:]] or [0.5, 1.0, 2.0]
    print("| placement | rod (m) | module depths, MoorDyn (m) | ours (m) | horizontal force on the miner, MoorDyn (N) "
          "| ours (N) | vertical, MoorDyn (N) | ours (N) |")
    print("|---|---|---|---|---|---|---|---|")
    for on_joints in (True, False):
        for rod_m in rods_m:
            print(study(rod_m, on_joints))


if __name__ == "__main__":
    main()
