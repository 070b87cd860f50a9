"""Training, evaluation and comparison of deepsea-gym controllers with Stable-Baselines3.

``deepsea train``, ``deepsea evaluate --controller MODEL.zip|pretrained`` and ``deepsea compare`` call in
here; the environment itself is ``deepsea_gym``.
"""

from pathlib import Path

POLICIES = Path(__file__).resolve().parent / "policies"
PRETRAINED = POLICIES / "pretrained"
