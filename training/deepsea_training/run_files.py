"""The names of a training run's files, which training writes and evaluation, bundling and benchmarks read."""

from __future__ import annotations

import re

MODEL = "model.zip"
NORMALIZATION = "vecnormalize.pkl"
META = "meta.json"
# An off-policy run's replay buffer (SAC), kept so that --resume continues with the transitions it had.
REPLAY_BUFFER = "replay_buffer.pkl"

# A CheckpointCallback file: <algorithm>_<steps>_steps.zip, its statistics <algorithm>_vecnormalize_<steps>_steps.pkl.
CHECKPOINT = re.compile(r"(?P<algo>[a-z]+)_(?P<steps>\d+)_steps")
