"""``deepsea bundle MODEL``: makes a trained model (a run's model.zip, best model or checkpoint) the bundled
policy, with its normalisation, its run's meta.json (plus where it came from and why), learning curve and
training config, so that ``--controller pretrained`` (or ``pretrained-direct``, ``--as``) uses it."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

from deepsea_gym import ConfigError
from deepsea_gym.outputs import replacing, write_json

from . import PRETRAINED
from .evaluate import locate_model
from .run_files import CHECKPOINT, META, MODEL, NORMALIZATION


def bundle(model: str, why: str, into: Path = PRETRAINED) -> dict[str, Any]:
    model_file, normalization, meta_file = locate_model(model)
    if meta_file is None:
        raise ConfigError(f"bundle {model!r}: no {META} beside it or in its run folder: it says how the policy acts")
    # The run's folder (its curve and config): above best/ and checkpoints/, which hold models only.
    run = model_file.parent.parent if model_file.parent.name in ("best", "checkpoints") else meta_file.parent
    meta = json.loads(meta_file.read_text())
    checkpoint = CHECKPOINT.fullmatch(model_file.stem)
    meta["bundled_from"] = str(model_file)
    meta["bundled_model_timesteps"] = (
        int(checkpoint["steps"])
        if checkpoint
        else _best_model_timesteps(run)
        if model_file.parent.name == "best"
        else meta.get("timesteps")
    )
    meta["selected"] = why
    into.mkdir(parents=True, exist_ok=True)
    for source, name in [(model_file, MODEL), (normalization, NORMALIZATION)] + [
            (run / n, n) for n in ("learning_curve.csv", "train_config.toml") if (run / n).is_file()]:
        with replacing(into / name) as tmp:
            shutil.copyfile(source, tmp)
    write_json(meta, into / META)
    return meta


def _best_model_timesteps(run: Path) -> int | None:
    """The step count of a run's best model: SB3's EvalCallback keeps the evaluation of the highest mean return
    (the first such, as it replaces only on a higher one)."""
    import numpy as np

    f = run / "eval" / "evaluations.npz"
    if not f.is_file():
        return None
    d = np.load(f)
    return int(d["timesteps"][int(np.argmax(d["results"].mean(axis=1)))])
