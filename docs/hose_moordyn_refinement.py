"""The buoyed hose's static end force against MoorDyn, by structure and element length
(docs/validation.md#the-buoyed-hose-against-moordyn): the L2 hose case of ``deepsea validate``
(``deepsea_gym.validation.moordyn_cases``) with the modules on element joints, ours bending through them
(``continuous``, the default) or hinged there as MoorDyn's lines are at its points (``hinged``), at 10 m and 5 m
elements (MoorDyn gets one segment per element: 40 and 80). ``--youngs-factor F ...`` instead scales the hose's
Young's modulus (EI and EA together) in both codes, the continuous hose at 10 m.

    python docs/hose_moordyn_refinement.py
    python docs/hose_moordyn_refinement.py --youngs-factor 0.01 0.1 0.5 1 2
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path


def main() -> int:
    import deepsea_gym
    from deepsea_gym.validation import moordyn_cases

    base = f"MoorDyn {moordyn_cases._moordyn_version()}"
    if len(sys.argv) > 2 and sys.argv[1] == "--youngs-factor":
        youngs_pa = deepsea_gym.load_system("paper")["hose"]["youngs_modulus_pa"]
        cases = [("joints", {"hose.youngs_modulus_pa": youngs_pa * float(f)}, f"E x {f}") for f in sys.argv[2:]]
    else:
        cases = [(placement, {"hose.element_length_m": length}, f"{length:g} m elements")
                 for placement in ("joints", "hinged") for length in (10.0, 5.0)]
    print("| hose at the modules | case | module depths, MoorDyn / ours (m) | vertical force on the miner, "
          "MoorDyn / ours (N) | horizontal force on the miner, MoorDyn / ours (N) |")
    print("|---|---|---|---|---|")
    for placement, overrides, label in cases:
        with tempfile.TemporaryDirectory() as out:
            rows = moordyn_cases._case_hose(Path(out), base, placement, None, overrides=overrides)
        depths = ", ".join(f"{r['reference']:.2f} / {r['ours']:.2f}" for r in rows[:-2])
        vertical, horizontal = rows[-2], rows[-1]
        structure = "continuous" if placement == "joints" else "hinged"
        print(f"| {structure} | {label} | {depths} | {vertical['reference']:,.0f} / {vertical['ours']:,.0f} | "
              f"{horizontal['reference']:,.0f} / {horizontal['ours']:,.0f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
