"""The env's rendered frame at a straight, a turn and a U-turn under the baseline's commands (the residual
task with a zero action drives as the baseline does), as docs/frame_{straight,turn,uturn}.png:

    python docs/render_frames.py [OUT_DIR] [--size 1280x720]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

import deepsea_gym  # noqa: F401 - registers the ids
from deepsea_gym import render

def _drive_until(env, turned_deg: float, after_s: float = 0.0):
    """Steps under the baseline's commands until the miner has turned ``turned_deg`` from its start heading
    (0: until ``after_s``); returns the frame data there."""
    yaw0 = env.unwrapped.render_data()["miner_yaw_rad"]
    t = 0
    while True:
        data = env.unwrapped.render_data()
        turned = abs(np.degrees(np.angle(np.exp(1j * (data["miner_yaw_rad"] - yaw0)))))
        if t >= after_s and turned >= turned_deg:
            return data
        _, _, terminated, truncated, info = env.step(np.zeros(4, np.float32))
        if terminated or truncated:
            raise RuntimeError(f"the episode ended at {t} s ({info['status']}) before the frame")
        t += 1


def frames(size: tuple[int, int] = (640, 360)) -> dict[str, np.ndarray]:
    """A straight (mode I at 120 s), the middle of mode I's 90-degree turn (45 degrees turned) and the
    middle of mode II's first U-turn (90 degrees turned)."""
    out = {}
    for name, path, turned_deg, after_s in (("straight", "mode_I", 0.0, 120), ("turn", "mode_I", 45.0, 0),
                                            ("uturn", "mode_II", 90.0, 0)):
        env = gym.make("deepsea_gym/DeepSeaMiningResidual-v1", path=path, render_mode="rgb_array")
        env.reset(seed=0)
        out[name] = render.frame(_drive_until(env, turned_deg, after_s), size=size)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", type=Path, default=Path(__file__).parent)
    parser.add_argument("--size", default="640x360", help="WIDTHxHEIGHT in pixels")
    args = parser.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    from PIL import Image

    args.out.mkdir(parents=True, exist_ok=True)
    for name, image in frames(size).items():
        path = args.out / f"frame_{name}.png"
        Image.fromarray(image).save(path)
        print(path)


if __name__ == "__main__":
    main()
