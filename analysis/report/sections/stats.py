"""Statistics: participants against each strategy, the participant the unit; strategies together.

The mixed model comes first (the primary test), then the per-participant paired
tests, then McNemar's test for clustered pairs; Friedman's test across
strategies last. Every one counts a participant once (see :mod:`analysis.stats`).
"""

from __future__ import annotations

from collections.abc import Iterator

import pandas as pd

from analysis.groups import is_participant
from analysis.report.items import Context, Table, section, titles
from analysis.report.tables import fmt_number, fmt_p, fmt_percent
from analysis.stats import (
    clustered_mcnemar,
    friedman_strategies,
    mixed_vs_participants,
    paired_participants,
)


@section(90, "Statistics")
def stats_section(ctx: Context) -> Iterator[Table]:
    """The mixed model, the paired tests and clustered McNemar per strategy; Friedman across."""
    comp = ctx.comparison
    matched = comp[(comp["agent_kind"] == "robot") & comp["matched_to"].notna()]
    if comp[is_participant(comp)].empty or matched.empty:
        ctx.notes.append("No participant trials with matched robot trials: the mixed model, "
                         "the paired per-participant tests and McNemar's test are left out.")
    else:
        mixed = mixed_vs_participants(comp, order=ctx.order)
        if mixed.empty:
            ctx.notes.append("Fewer than two participants with matched robot trials: the "
                             "mixed model is left out (its interval needs participants − 1 "
                             "≥ 1 degrees of freedom).")
        else:
            yield _mixed(mixed)
        yield _paired(paired_participants(comp, order=ctx.order))
        yield _mcnemar(clustered_mcnemar(comp, order=ctx.order))
    fq = friedman_strategies(comp, order=ctx.order)
    if fq.empty:
        ctx.notes.append("Fewer than two robot strategies matched to two or more participants "
                         "on shared trials: Friedman's test across strategies is left out.")
        return
    yield Table(
        "stats_friedman", "Across strategies (Friedman, blocks = participants)",
        "Each strategy's accuracy on the trials every strategy did for a participant, one "
        "block per participant the runs were matched to (their budgets); Friedman's test "
        "(pingouin.friedman), the clustered form of Cochran's Q: the participant, not the "
        "trial, is the unit. A claim about these layouts; runs not matched to a "
        "participant are left out.", fq,
        pd.DataFrame({"Strategies": fq["n_strategies"], "Participants": fq["n_units"],
                      "Trials each": fq["n_trials"],
                      "Q": [fmt_number(v, 3) for v in fq["Q"]], "dof": fq["dof"],
                      "p": [fmt_p(p) for p in fq["p_val"]]}))


def _points(value: float) -> str:
    return "–" if pd.isna(value) else f"{100 * value:+.1f}"


def _mixed(mx: pd.DataFrame) -> Table:
    return Table(
        "stats_mixed", "Participants vs each strategy: mixed model (primary test)",
        "Logistic mixed model of the matched trials (lme4: correct ~ robot + (0 + participant "
        "| id) + (0 + robot | id) + (1 | layout)), fitted by the Laplace approximation as "
        "glmer fits it: an intercept per participant on their trials (ability), one per "
        "participant on the runs matched to them (their budgets), one per layout (design "
        "trial), crossed. Accuracies are the model's, averaged over people (runs) and "
        "layouts like these; the difference is the strategy's minus the participants' in "
        "points, its 95 % interval and p from t with participants − 1 df (delta-method SE "
        "including the spread's uncertainty). Odds ratio: the strategy against a typical "
        "participant. The participant is the unit: a difference that holds for people, not "
        "only for these.", mx,
        pd.DataFrame({
            "Participants": titles(mx["versus"]), "Strategy": titles(mx["group"]),
            "n": mx["n_units"],
            "Participant accuracy": [fmt_percent(v) for v in mx["accuracy_versus"]],
            "Robot accuracy": [fmt_percent(v) for v in mx["accuracy_group"]],
            "Difference (points)": [_points(v) for v in mx["difference"]],
            "95 % CI": [f"{_points(a)} – {_points(b)}"
                        for a, b in zip(mx["ci_low"], mx["ci_high"], strict=True)],
            "t": [fmt_number(v, 3) for v in mx["T"]],
            "dof": [fmt_number(v, 0) for v in mx["dof"]],
            "p": [fmt_p(p) for p in mx["p_val"]],
            "Odds ratio [95 % CI]": [
                f"{fmt_number(o, 2)} [{fmt_number(a, 2)}, {fmt_number(b, 2)}]"
                for o, a, b in zip(mx["odds_ratio"], mx["or_ci_low"], mx["or_ci_high"],
                                   strict=True)],
            "SD participants / runs (log-odds)": [
                f"{fmt_number(a, 2)} / {fmt_number(b, 2)}"
                for a, b in zip(mx["sd_units_versus"], mx["sd_units_group"], strict=True)]}))


def _mcnemar(mc: pd.DataFrame) -> Table:
    return Table(
        "stats_mcnemar", "Participants vs each strategy on the same trials (clustered McNemar)",
        "Each matched robot trial paired with its participant's trial of the same design "
        "trial; the pairs are clustered in participants (Durkalski et al. 2003): with d_k "
        "the participant's share of pairs only they got right minus the share only the "
        "robot got right, X² = (Σ d_k)² / Σ d_k², χ² with 1 df. It uses the discordant "
        "pairs and counts each participant once, whatever the correlation of their trials; "
        "conservative with few participants (X² ≤ their number). The counts pool the "
        "pairs, for reading only.", mc,
        pd.DataFrame({
            "Participants": titles(mc["versus"]),
            "Strategy": titles(mc["group"]), "n": mc["n_units"], "Pairs": mc["n_pairs"],
            "Both correct": mc["both_correct"], "Participant only": mc["human_only"],
            "Robot only": mc["robot_only"], "Both wrong": mc["both_wrong"],
            "X²": [fmt_number(v, 3) for v in mc["chi2"]],
            "p": [fmt_p(p) for p in mc["p_val"]]}))


def _paired(pp: pd.DataFrame) -> Table:
    return Table(
        "stats_paired", "Per-participant accuracy: participants vs each strategy",
        "Each participant's accuracy paired with the strategy's accuracy on the trials "
        "matched to that participant; paired t-test (pingouin.ttest, paired=True) and "
        "Wilcoxon signed-rank test (pingouin.wilcoxon); – when every difference is 0. One "
        "value per participant: the participant is the unit.", pp,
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
