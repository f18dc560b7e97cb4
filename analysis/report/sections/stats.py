"""Statistics: participants against each strategy on the same trials, strategies together."""

from __future__ import annotations

from collections.abc import Iterator

import pandas as pd

from analysis.groups import is_participant
from analysis.report.items import Context, Table, section, titles
from analysis.report.tables import fmt_number, fmt_p, fmt_percent
from analysis.stats import cochran_strategies, mcnemar_vs_humans, paired_participants


@section(90, "Statistics")
def stats_section(ctx: Context) -> Iterator[Table]:
    """McNemar and the paired per-participant tests per strategy; Cochran's Q across them."""
    comp = ctx.comparison
    matched = comp[(comp["agent_kind"] == "robot") & comp["matched_to"].notna()]
    if comp[is_participant(comp)].empty or matched.empty:
        ctx.notes.append("No participant trials with matched robot trials: McNemar and the "
                         "paired per-participant tests are left out.")
    else:
        yield _mcnemar(mcnemar_vs_humans(comp, order=ctx.order))
        yield _paired(paired_participants(comp, order=ctx.order))
    cq = cochran_strategies(comp)
    if cq.empty:
        ctx.notes.append("Fewer than two robot strategies on shared trials: Cochran's Q is "
                         "left out.")
        return
    yield Table(
        "stats_cochran", "Across strategies (Cochran's Q)",
        "Correctness of every strategy on the trials all of them did (same design trial, "
        "matched to the same participant); pingouin.cochran.", cq,
        pd.DataFrame({"Strategies": cq["n_strategies"], "Trials": cq["n_trials"],
                      "Q": [fmt_number(v, 3) for v in cq["Q"]], "dof": cq["dof"],
                      "p": [fmt_p(p) for p in cq["p_val"]]}))


def _mcnemar(mc: pd.DataFrame) -> Table:
    return Table(
        "stats_mcnemar", "Participants vs each strategy on the same trials (McNemar)",
        "Each matched robot trial paired with the trial of its participant with the same "
        "design trial; humans and simulated participants are tested apart "
        "('Participants'). Exact p = two-sided binomial test of the discordant pairs against "
        "1/2; χ² with continuity correction (|b − c| − 1)² / (b + c), df = 1.", mc,
        pd.DataFrame({
            "Participants": titles(mc["versus"]),
            "Strategy": titles(mc["group"]), "Pairs": mc["n_pairs"],
            "Both correct": mc["both_correct"], "Participant only": mc["human_only"],
            "Robot only": mc["robot_only"], "Both wrong": mc["both_wrong"],
            "Exact p": [fmt_p(p) for p in mc["p_exact"]],
            "χ² (cc)": [fmt_number(v, 3) for v in mc["chi2"]],
            "χ² p": [fmt_p(p) for p in mc["p_chi2"]]}))


def _paired(pp: pd.DataFrame) -> Table:
    return Table(
        "stats_paired", "Per-participant accuracy: participants vs each strategy",
        "Each participant's accuracy paired with the strategy's accuracy on the trials "
        "matched to that participant; paired t-test (pingouin.ttest, paired=True) and "
        "Wilcoxon signed-rank test (pingouin.wilcoxon); – when every difference is 0.", pp,
        pd.DataFrame({
            "Participants": titles(pp["versus"]),
            "Strategy": titles(pp["group"]), "n": pp["n"],
            "Participant mean": [fmt_percent(v) for v in pp["mean_human"]],
            "Robot": [fmt_percent(v) for v in pp["mean_robot"]],
            "t": [fmt_number(v, 3) for v in pp["T"]],
            "dof": [fmt_number(v, 0) for v in pp["dof"]],
            "t-test p": [fmt_p(p) for p in pp["p_t"]],
            "Cohen's d": [fmt_number(v, 3) for v in pp["cohen_d"]],
            "W": [fmt_number(v, 1) for v in pp["W"]],
            "Wilcoxon p": [fmt_p(p) for p in pp["p_w"]]}))
