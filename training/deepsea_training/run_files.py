"""The names of a training run's files, which training writes and evaluation, bundling and benchmarks read, and
whether a model or its statistics is whole (a write cut short by a kill is not)."""

from __future__ import annotations

import json
import re
from pathlib import Path

MODEL = "model.zip"
NORMALIZATION = "vecnormalize.pkl"
META = "meta.json"
# An off-policy run's replay buffer (SAC), kept so that --resume continues with the transitions it had.
REPLAY_BUFFER = "replay_buffer.pkl"

# A CheckpointCallback file: <algorithm>_<steps>_steps.zip, its statistics <algorithm>_vecnormalize_<steps>_steps.pkl.
CHECKPOINT = re.compile(r"(?P<algo>[a-z]+)_(?P<steps>\d+)_steps")


def whole_statistics(path: Path) -> bool:
    """Whether ``path`` holds a whole pickled VecNormalize (its running statistics): a file cut short does not
    unpickle. Read without the env, which VecNormalize.load would attach."""
    import pickle

    try:
        with open(path, "rb") as f:
            statistics = pickle.load(f)
        return hasattr(statistics, "obs_rms")
    except Exception:  # noqa: BLE001 - any failure to unpickle is a file that is not whole
        return False


def whole_model(path: Path) -> bool:
    """Whether ``path`` is a whole SB3 model file: its archive opens with SB3's members (``data``, the
    policy's ``policy.pth``), every member's checksum holds, ``data`` is JSON and each inner torch archive
    is whole too. A file cut short can open as one of its inner archives, so opening it is not enough."""
    import io
    import zipfile

    try:
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
            if not {"data", "policy.pth"} <= names or z.testzip() is not None:
                return False
            json.loads(z.read("data"))
            for name in names:
                if name.endswith(".pth"):
                    with zipfile.ZipFile(io.BytesIO(z.read(name))) as inner:
                        if inner.testzip() is not None:
                            return False
        return True
    except (OSError, ValueError, zipfile.BadZipFile, EOFError):
        return False
