"""The supervised experiment's record (``tart robot classify``): curves and final accuracy.

The record is a tidy TSV (``*_classify.tsv``) with one row per model, run, step
and split (``train`` or ``val``) and the accuracy there. These functions reduce it
the way the paper's Fig. 2 shows it: mean ± SD across runs at every step, and the
final validation accuracy per model.

Examples
--------
>>> import pandas as pd
>>> rec = pd.DataFrame({"model": ["m"] * 4, "run": [0, 0, 1, 1], "step": [10] * 4,
...                     "split": ["train", "val"] * 2, "accuracy": [1.0, 0.5, 0.8, 0.7]})
>>> final_accuracy(rec)[["model", "runs", "val_mean", "val_sd"]].round(3).values.tolist()
[['m', 2, 0.6, 0.141]]
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

__all__ = ["CLASSIFY_SUFFIX", "classify_curves", "final_accuracy", "read_classify"]

CLASSIFY_SUFFIX = "_classify.tsv"
COLUMNS = ("model", "run", "step", "split", "accuracy")
MODEL_ORDER = ("inception-s", "inception-ri", "inception-pt", "inception-tactile")
"""``tart robot classify``'s models, in the order (and so the colours) every figure uses."""


def read_classify(data_dir: str | Path) -> pd.DataFrame:
    """Every ``*_classify.tsv`` under ``data_dir``, concatenated (empty if none)."""
    files = sorted(Path(data_dir).rglob(f"*{CLASSIFY_SUFFIX}"))
    if not files:
        return pd.DataFrame(columns=list(COLUMNS))
    frames = []
    for path in files:
        frame = pd.read_csv(path, sep="\t")
        missing = [c for c in COLUMNS if c not in frame.columns]
        if missing:
            from protocols import TartError

            raise TartError(f"{path}: missing column(s) {', '.join(missing)}")
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def classify_curves(record: pd.DataFrame) -> pd.DataFrame:
    """Mean and SD (ddof = 1) across runs of each model's accuracy, per split and step."""
    grouped = record.groupby(["model", "split", "step"], sort=False)["accuracy"]
    out = grouped.agg(mean="mean", sd="std", runs="count").reset_index()
    return out.sort_values(["model", "split", "step"], kind="stable").reset_index(drop=True)


def final_accuracy(record: pd.DataFrame) -> pd.DataFrame:
    """Per model: runs, the last step, and training / validation accuracy there (mean, SD)."""
    last = record[record["step"] == record.groupby("model")["step"].transform("max")]
    wide = last.pivot_table(index=["model", "run"], columns="split", values="accuracy")
    rows = []
    for model, part in wide.groupby(level="model", sort=False):
        rows.append({"model": model, "runs": len(part),
                     "step": int(last.loc[last["model"] == model, "step"].iloc[0]),
                     "train_mean": part["train"].mean(), "train_sd": part["train"].std(),
                     "val_mean": part["val"].mean(), "val_sd": part["val"].std()})
    return pd.DataFrame(rows)
