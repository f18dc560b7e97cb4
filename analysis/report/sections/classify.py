"""The supervised experiment (``tart robot classify``, the paper's Fig. 2), when recorded."""

from __future__ import annotations

from collections.abc import Iterator

import pandas as pd

from analysis.classify import classify_curves, final_accuracy
from analysis.report.items import Context, Plot, Table, figures, mean_sd, section


@section(80, "Supervised classification (the paper's Fig. 2)", needs_trials=False)
def classify_section(ctx: Context) -> Iterator[Table | Plot]:
    """Final training and validation accuracy per model, and the curves per step."""
    record = ctx.classify
    if record.empty:
        return
    final = final_accuracy(record)
    display = pd.DataFrame({
        "Model": final["model"], "Runs": final["runs"], "Step": final["step"],
        "Training accuracy": [mean_sd(m, s) for m, s in
                              zip(final["train_mean"], final["train_sd"], strict=True)],
        "Validation accuracy": [mean_sd(m, s) for m, s in
                                zip(final["val_mean"], final["val_sd"], strict=True)]})
    yield Table(
        "classify_final", "Final accuracy of the supervised experiment",
        "tart robot classify: every layer trained, no dropout, on the same training and "
        "validation touches for every model; mean ± SD (ddof = 1) across runs at the last step.",
        final, display)
    curves = classify_curves(record)
    models = list(dict.fromkeys(record["model"].astype(str)))  # as the record first names them
    yield Plot(
        "classify_curves", "Training and validation accuracy per step",
        "Line = mean across runs, shaded band = ± SD across runs.",
        lambda: figures().classify_figure(curves, models))
