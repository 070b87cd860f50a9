"""Training, evaluation and comparison of deepsea-gym controllers with Stable-Baselines3.

``deepsea train``, ``deepsea evaluate --controller MODEL.zip|pretrained|pretrained-direct`` and ``deepsea compare``
call in
here; the environment itself is ``deepsea_gym``.
"""

from pathlib import Path

POLICIES = Path(__file__).resolve().parent / "policies"
PRETRAINED = POLICIES / "pretrained"
# The bundled policies by controller name: the residual PPO on the baseline controller (DeepSeaMiningResidual-v1's
# task), and the path-following task's PPO (DeepSeaPathFollowingYawRate-v0, the default task), which steers by
# itself: its actions are the miner's speed and yaw rate, held by an inner loop on the two tracks, and the ship.
BUNDLED = {"pretrained": PRETRAINED, "pretrained-direct": POLICIES / "pretrained_direct"}
