"""Training, evaluation and comparison of deepsea-gym controllers with Stable-Baselines3.

``deepsea train``, ``deepsea evaluate --controller MODEL.zip|pretrained|pretrained-direct`` and ``deepsea compare`` call in
here; the environment itself is ``deepsea_gym``.
"""

from pathlib import Path

POLICIES = Path(__file__).resolve().parent / "policies"
PRETRAINED = POLICIES / "pretrained"
# The bundled policies by controller name: the residual PPO on the baseline controller (DeepSeaMiningResidual-v1's
# task), and the direct PPO of the path-following task (DeepSeaPathFollowing-v0), which steers by itself.
BUNDLED = {"pretrained": PRETRAINED, "pretrained-direct": POLICIES / "pretrained_direct"}
