"""Why the suite fits its mixed model itself: statsmodels' Bayesian mixed GLM against lme4.

statsmodels' ``BinomialBayesMixedGLM`` is the maintained Python GLMM that installs beside
torch; its ``fit_vb`` (mean-field variational Bayes) and ``fit_map`` (posterior mode
with a Laplace SD) are fitted here on the committed lme4 fixture
(``tests/analysis/data/glmm/trials.tsv``) with the suite's random effects (an intercept
per participant on their own trials, one per participant on the matched runs' trials,
one per layout), and their fixed-effect SDs set beside glmer's SEs (``fit_lme4.R``,
tight tolerances) and the suite's Laplace fit (``analysis.glmm``).

Run from the repository root::

    PYTHONPATH=. python benchmarks/glmm_engines.py     # writes results, rewrites the docs block
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import pandas as pd  # noqa: E402

from benchmarks._tsv import read_rows, write_rows  # noqa: E402
from protocols import atomic_write_text  # noqa: E402

FIXTURE = ROOT / "tests" / "analysis" / "data" / "glmm"
RESULTS = ROOT / "benchmarks" / "results" / "glmm-engines.tsv"
DOC = ROOT / "docs" / "analysis.md"
START, END = "<!-- glmm_engines:start -->", "<!-- glmm_engines:end -->"
FIELDS = ["strategy", "term", "lme4_estimate", "lme4_se", "suite_estimate", "suite_se",
          "vb_estimate", "vb_sd", "map_estimate", "map_sd"]


def lme4_reference(strategy: str) -> pd.DataFrame:
    ref = pd.read_csv(FIXTURE / "lme4_estimates.tsv", sep="\t", comment="#")
    return ref[(ref.strategy == strategy) & (ref.model == "participants")
               & (ref.control == "tight") & (ref.kind == "fixed")].set_index("name")


def measure() -> list[dict]:
    from statsmodels.genmod.bayes_mixed_glm import BinomialBayesMixedGLM

    from analysis.glmm import fit_mixed

    trials = pd.read_csv(FIXTURE / "trials.tsv", sep="\t", dtype={"participant": str})
    rows = []
    for strategy in sorted(set(trials.group) - {"humans"}):
        pair = trials[trials.group.isin(["humans", strategy])].copy()
        pair["human"] = (pair.group == "humans").astype(float)
        pair["robot"] = 1.0 - pair["human"]
        groups = {"ph": "0 + C(participant):human", "pr": "0 + C(participant):robot",
                  "dt": "0 + C(design_trial)"}
        model = BinomialBayesMixedGLM.from_formula("correct ~ robot", groups, pair)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            vb, mode = model.fit_vb(), model.fit_map()
        suite = fit_mixed(pair, versus="humans", shared=["design_trial"])[0]
        ref = lme4_reference(strategy)
        for k, term in enumerate(("(Intercept)", "robot")):
            rows.append({"strategy": strategy, "term": term,
                         "lme4_estimate": f"{ref.loc[term, 'estimate']:.4f}",
                         "lme4_se": f"{ref.loc[term, 'se']:.4f}",
                         "suite_estimate": f"{suite.beta[k]:.4f}",
                         "suite_se": f"{suite.se[k]:.4f}",
                         "vb_estimate": f"{vb.fe_mean[k]:.4f}", "vb_sd": f"{vb.fe_sd[k]:.4f}",
                         "map_estimate": f"{mode.fe_mean[k]:.4f}",
                         "map_sd": f"{mode.fe_sd[k]:.4f}"})
    return rows


def render(rows: list[dict[str, str]]) -> str:
    lines = ["| strategy vs participants | term | glmer (tight): estimate (SE) "
             "| suite: estimate (SE) | statsmodels fit_vb: mean (SD) "
             "| statsmodels fit_map: mode (SD) |",
             "| --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {r['strategy']} | {r['term']} | {r['lme4_estimate']} ({r['lme4_se']}) | "
                     f"{r['suite_estimate']} ({r['suite_se']}) | {r['vb_estimate']} ({r['vb_sd']}) "
                     f"| {r['map_estimate']} ({r['map_sd']}) |")
    return "\n".join(lines) + "\n"


def rewrite_doc(rows: list[dict[str, str]]) -> None:
    text = DOC.read_text(encoding="utf-8")
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    atomic_write_text(DOC, f"{head}{START}\n{render(rows)}{END}{tail}")


if __name__ == "__main__":
    if "--render-only" not in sys.argv:
        write_rows(RESULTS, FIELDS, measure())
    rewrite_doc(read_rows(RESULTS))
    print(render(read_rows(RESULTS)))
