"""Parameter recovery: simulated participants of known parameters, fitted (Wilson & Collins 2019).

The field's check of a behavioural model (R. C. Wilson and A. G. E. Collins, "Ten simple
rules for the computational modeling of behavioral data", *eLife* 8:e49547, 2019, rule 6):
simulate participants whose parameters are known, fit them as real ones are fitted, and
see how far the estimates fall from the truth — bias, RMSE, and how often the 95 %
intervals cover it.

Each simulated participant (:func:`study.simulate.simulate_participant`, the function
behind ``tart simulate participants``) gets its own model, its parameters drawn uniformly
from :data:`RANGES` (``ranges=None``: the paper's defaults for everyone), on one order of
an 8-fabric, 32-trial design (the paper's session), with a seeded fabric-similarity matrix
for the layouts' difficulty. The participant's own draws (sweep direction, positional
preference ``~ Dirichlet(1.5)``, mean touches ``~ Normal(m, 0.45)``) are the truth of
those parameters (:func:`study.simulate.simulated_exploration`). Everything is seeded:
participant ``i`` of seed ``s`` is the same whatever ``n``.

Examples
--------
>>> frame = recover(3, trials=16, seed=1)
>>> sorted(frame["parameter"].unique())[:3]
['other_opening', 'preference_1', 'preference_2']
>>> summary = recovery_table(frame)
>>> int(summary.loc[summary["parameter"] == "revisit_chosen", "participants"].iloc[0])
3
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from study.design import canonical_design, participant_order
from study.exploration.fit import fit_visits
from study.exploration.sequences import trial_visits
from study.simulate import SimulationModel, simulate_participant, simulated_exploration

__all__ = ["FABRICS", "RANGES", "recover", "recovery_table", "simulated_sample"]

FABRICS = ["F01", "F02", "F03", "F04", "F05", "F06", "F07", "F08"]

RANGES: dict[str, tuple[float, float]] = {
    "revisit_reference": (0.05, 0.45),
    "revisit_chosen": (0.3, 0.95),
    "touches_mean": (5.5, 8.5),
    "touches_slope": (0.0, 1.2),
    "touches_noise_sd": (0.5, 1.5),
}
"""Where each participant's model parameters are drawn (uniformly); around the paper's
defaults (0.2, 0.82, 6.9, 0.6, 1.0: :class:`study.simulate.SimulationModel`)."""


def _similarity(seed: int) -> pd.DataFrame:
    rng = np.random.default_rng([int(seed), 0x5111])
    values = rng.uniform(0.05, 0.4, (len(FABRICS), len(FABRICS)))
    return pd.DataFrame(values, index=FABRICS, columns=FABRICS)


def simulated_sample(n: int, trials: int = 32, seed: int = 0,
                     ranges: dict[str, tuple[float, float]] | None = RANGES,
                     video_share: float = 0.0
                     ) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """``n`` simulated participants' records, their true parameters and the similarity.

    Parameters
    ----------
    n : int
        Participants.
    trials : int
        Trials each (the first of their order; 32 = the paper's session).
    seed : int
        Seed of everything.
    ranges : dict, optional
        Parameter → (low, high) drawn per participant (:data:`RANGES`); ``None``: every
        participant has the paper's model.
    video_share : float
        Share of trials that also carry video-coded touches (the fit then uses those).

    Returns
    -------
    (trials, touches, truth, similarity)
        The records, one row per participant and parameter of truth (``agent``,
        ``parameter``, ``truth``), and the similarity matrix used.
    """
    similarity = _similarity(seed)
    canonical = canonical_design(FABRICS, seed=seed)
    orders = [participant_order(canonical, i, f"{i:02d}", seed=seed) for i in range(8)]
    all_trials, all_touches, truth = [], [], []
    for i in range(n):
        rng = np.random.default_rng([int(seed), 0x7E57, i])
        drawn = {k: float(rng.uniform(*v)) for k, v in (ranges or {}).items()}
        model = SimulationModel(video_share=video_share, **drawn)
        design = orders[i % len(orders)].head(trials)
        agent = f"rec{i:04d}"
        t, e, _ = simulate_participant(design, agent, i, seed, model, similarity)
        all_trials.append(t)
        all_touches.append(e)
        values = simulated_exploration(design, i, seed, model, similarity)
        truth += [{"agent": agent, "parameter": k, "truth": v} for k, v in values.items()]
    return (pd.concat(all_trials, ignore_index=True), pd.concat(all_touches, ignore_index=True),
            pd.DataFrame(truth), similarity)


def recover(n: int, trials: int = 32, seed: int = 0,
            ranges: dict[str, tuple[float, float]] | None = RANGES,
            video_share: float = 0.0) -> pd.DataFrame:
    """Simulate ``n`` participants (:func:`simulated_sample`) and fit each.

    Returns
    -------
    pandas.DataFrame
        One row per participant and parameter: ``agent``, ``parameter``, ``truth``,
        ``estimate``, ``ci_low``, ``ci_high``, ``identified`` and ``covered`` (the
        interval holds the truth).
    """
    records, touches, truth, similarity = simulated_sample(n, trials, seed, ranges,
                                                           video_share)
    visits = trial_visits(records, touches)
    parameters, _ = fit_visits(records, visits, similarity, compare=False)
    frame = truth.merge(parameters, on=["agent", "parameter"], how="left")
    frame["covered"] = (frame["ci_low"] <= frame["truth"] + 1e-9) & (
        frame["truth"] - 1e-9 <= frame["ci_high"])
    return frame[["agent", "parameter", "truth", "estimate", "ci_low", "ci_high",
                  "identified", "covered"]]


def recovery_table(frame: pd.DataFrame) -> pd.DataFrame:
    """Bias, RMSE and 95 % coverage per parameter (the participants with an estimate).

    Parameters
    ----------
    frame : pandas.DataFrame
        :func:`recover`'s output.

    Returns
    -------
    pandas.DataFrame
        One row per parameter: ``participants``, ``truth_mean``, ``bias`` (mean of
        estimate − truth), ``rmse``, ``coverage`` (share of intervals holding the truth),
        ``coverage_se`` (its binomial standard error), ``width`` (mean interval width),
        ``identified`` (share of participants whose interval is narrower than the range)
        and ``truth_estimate_r`` (the correlation of truth and estimate).
    """
    rows = []
    for parameter, cell in frame.groupby("parameter", sort=False):
        cell = cell[cell["estimate"].notna() & cell["truth"].notna()]
        if cell.empty:
            continue
        error = cell["estimate"] - cell["truth"]
        coverage = float(cell["covered"].mean())
        spread = cell["truth"].std() > 1e-9 and cell["estimate"].std() > 1e-9  # else n/a
        rows.append({
            "parameter": parameter, "participants": len(cell),
            "truth_mean": float(cell["truth"].mean()), "bias": float(error.mean()),
            "rmse": float(np.sqrt((error ** 2).mean())), "coverage": coverage,
            "coverage_se": float(np.sqrt(coverage * (1 - coverage) / len(cell))),
            "width": float((cell["ci_high"] - cell["ci_low"]).mean()),
            "identified": float(cell["identified"].mean()),
            "truth_estimate_r": float(np.corrcoef(cell["truth"], cell["estimate"])[0, 1])
            if spread else float("nan")})
    return pd.DataFrame(rows)
