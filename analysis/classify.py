"""The supervised experiment's record (``tart robot classify``): curves and final accuracy.

The record is a tidy TSV (``*_classify.tsv``) with one row per model, run, step
and split (``train`` or ``val``) and the accuracy there; its schema is
:data:`protocols.records.CLASSIFY`, like every record's. No list of models is kept
here: the tables sort them by name, the figure draws them in the order the record
first names them (and gives them their colours in that order). These functions reduce it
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

from protocols import read_table
from protocols.records import CLASSIFY, CLASSIFY_COLUMNS, CLASSIFY_SUFFIX

__all__ = ["CLASSIFY_SUFFIX", "COLUMNS", "classify_curves", "final_accuracy", "read_classify"]

COLUMNS = CLASSIFY_COLUMNS
"""The record's columns (:data:`protocols.records.CLASSIFY` holds the schema); kept for
code that still imports them from here."""


def read_classify(data_dir: str | Path) -> pd.DataFrame:
    """Every ``*_classify.tsv`` under ``data_dir``, checked and concatenated (empty if none).

    Parameters
    ----------
    data_dir : path
        Folder searched recursively.

    Returns
    -------
    pandas.DataFrame
        The records' rows in file order, with the columns of
        :data:`protocols.records.CLASSIFY`. A malformed file raises
        :class:`protocols.RecordError` naming its file, row and column.
    """
    files = sorted(Path(data_dir).rglob(f"*{CLASSIFY_SUFFIX}"))
    if not files:
        return pd.DataFrame(columns=list(COLUMNS))
    frames = [read_table(path, CLASSIFY) for path in files]
    frame = pd.concat(frames, ignore_index=True)
    return frame.astype({"model": object, "split": object})


def classify_curves(record: pd.DataFrame) -> pd.DataFrame:
    """Mean and SD (ddof = 1) across runs of each model's accuracy, per split and step.

    Parameters
    ----------
    record : pandas.DataFrame
        Rows of the classify record (:func:`read_classify`).

    Returns
    -------
    pandas.DataFrame
        ``model``, ``split``, ``step``, ``mean``, ``sd``, ``runs``, sorted by model,
        split and step.
    """
    grouped = record.groupby(["model", "split", "step"], sort=False)["accuracy"]
    out = grouped.agg(mean="mean", sd="std", runs="count").reset_index()
    return out.sort_values(["model", "split", "step"], kind="stable").reset_index(drop=True)


def final_accuracy(record: pd.DataFrame) -> pd.DataFrame:
    """Per model: runs, the last step, and training / validation accuracy there (mean, SD).

    Each run counts at its own last step: runs trained to their plateau
    (``tart robot classify --until-plateau``) stop at different steps, and ``step`` is
    then the longest run's.

    Parameters
    ----------
    record : pandas.DataFrame
        Rows of the classify record (:func:`read_classify`).

    Returns
    -------
    pandas.DataFrame
        One row per model (sorted by name): ``model``, ``runs``, ``step``,
        ``train_mean``, ``train_sd``, ``val_mean``, ``val_sd``.
    """
    last = record[record["step"] == record.groupby(["model", "run"])["step"].transform("max")]
    wide = last.pivot_table(index=["model", "run"], columns="split", values="accuracy")
    rows = []
    for model, part in wide.groupby(level="model", sort=False):
        rows.append({"model": model, "runs": len(part),
                     "step": int(last.loc[last["model"] == model, "step"].max()),
                     "train_mean": part["train"].mean(), "train_sd": part["train"].std(),
                     "val_mean": part["val"].mean(), "val_sd": part["val"].std()})
    return pd.DataFrame(rows)
