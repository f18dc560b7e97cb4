"""The exploration model: parameter recovery, and a robot that explores as a participant does.

Run:  PYTHONPATH=. python benchmarks/bench_exploration.py recovery [--participants 240]
      PYTHONPATH=. python benchmarks/bench_exploration.py play [--families demo,woven,...]
          [--participants 10] [--trials 32] [--workers 2] [--trunks DIR]
      PYTHONPATH=. python benchmarks/bench_exploration.py table [--write]

1. ``recovery`` (Wilson & Collins 2019, rule 6): ``--participants`` simulated participants
   at the paper's 32 trials (:mod:`study.exploration.recovery`), in two scenarios —
   ``drawn`` (each participant's revisit probabilities, mean touches, slope and noise drawn
   from :data:`study.exploration.recovery.RANGES`) and ``paper`` (everyone the paper's
   model) — fitted as ``tart fit exploration`` fits (intervals and the held-out model
   comparison). Writes ``benchmarks/results/exploration-recovery.tsv`` (one row per
   participant and parameter: truth, estimate, interval) and
   ``exploration-model-recovery.tsv`` (each participant's held-out log-likelihood per
   visit under each next-visit model), and prints bias, RMSE and coverage.
2. ``play``: for each family — ``demo`` (``tart demo``'s 8 synthetic fabrics, the synthetic
   sensor) and the leave-one-family-out families (``bench_lofo_active.py``'s held-out
   replay sets: 8 fabrics of the family, seed 2, 24 touches each) — a design for
   ``--participants`` participants, ``tart simulate participants`` for ``--trials`` trials
   each (video-coded touches in 10 % of trials, the similarity of the fabrics measured as
   ``tart demo`` does; once simulated, a family's work folder keeps its participants and
   trials: the committed results have 32 on the demo, 16 on the LOFO families), and the
   robot matched to every participant trial (its budget) with ``human`` (the participant's
   own fit), Variance, Entropy, Random and YOTO, the fast default model
   (``tactile-v1``; ``--trunks DIR``: the LOFO trunk without the family,
   ``simclr-bg-without-<family>-300-s0.pt``). The fit the robot plays is **cross-fitted**:
   a participant's first half of trials is played with the fit of their second half and
   the other way round, so the robot is never compared on the trials its rule was fitted
   to. Every trial's dwell distribution and correctness go to
   ``benchmarks/results/human-policy-trials.tsv``. Resumable (``tart robot run`` skips
   finished trials); work under ``$TART_EXPLORATION_WORK`` or ``.tart-cache/exploration``.
3. ``table``: the tables of ``docs/exploration.md`` from those results files (``--write``
   puts them between the page's markers; ``tests/test_exploration_docs.py`` keeps the page
   equal to them).

Participants are the units of every test (a participant's trials are not independent
people): per participant, the accuracy and the mean Jensen–Shannon distance over their
trials; then paired Wilcoxon signed-rank (exact) and paired t-tests over participants.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
import pandas as pd

WORK = Path(os.environ.get("TART_EXPLORATION_WORK", ".tart-cache/exploration"))
RESULTS = Path("benchmarks/results")
RECOVERY = RESULTS / "exploration-recovery.tsv"
MODEL_RECOVERY = RESULTS / "exploration-model-recovery.tsv"
PLAY = RESULTS / "human-policy-trials.tsv"
STRATEGIES = ("human", "variance", "entropy", "random", "yoto")
FAMILIES = ("demo", "woven", "knit", "pile", "nonwoven", "mesh")
DWELL = [f"dwell_{i}" for i in range(5)]
PLAY_FIELDS = ["family", "fold", "group", "participant", "trial", "design_trial", "n_touches",
               "correct", *DWELL]


def _load() -> str:
    one, five, _ = os.getloadavg()
    return f"load average {one:.2f} (1 min), {five:.2f} (5 min)"


# --------------------------------------------------------------------------- 1. recovery

def recovery(participants: int, trials: int, seed: int) -> None:
    """Simulate, fit and write the recovery results of both scenarios."""
    from threadpoolctl import threadpool_limits

    from benchmarks._tsv import write_rows
    from study.exploration.fit import fit_visits
    from study.exploration.recovery import RANGES, recovery_table, simulated_sample
    from study.exploration.sequences import trial_visits

    rows, model_rows = [], []
    print(f"before: {_load()}", flush=True)
    for scenario, ranges in (("drawn", RANGES), ("paper", None)):
        started, cpu = time.perf_counter(), time.process_time()
        records, touches, truth, similarity = simulated_sample(participants, trials, seed,
                                                               ranges, video_share=0.1)
        with threadpool_limits(1):
            parameters, models = fit_visits(records, trial_visits(records, touches),
                                            similarity)
        frame = truth.merge(parameters, on=["agent", "parameter"], how="left")
        frame["covered"] = ((frame["ci_low"] <= frame["truth"] + 1e-9)
                            & (frame["truth"] - 1e-9 <= frame["ci_high"])).astype(int)
        print(f"{scenario}: {participants} participants x {trials} trials fitted in "
              f"{time.perf_counter() - started:.0f} s wall, {time.process_time() - cpu:.0f} s "
              f"CPU; {_load()}", flush=True)
        print(recovery_table(frame).round(3).to_string(index=False), flush=True)
        for r in frame.itertuples(index=False):
            rows.append({"scenario": scenario, "agent": r.agent, "parameter": r.parameter,
                         **{k: _text(getattr(r, k)) for k in
                            ("truth", "estimate", "ci_low", "ci_high")},
                         "identified": int(r.identified), "covered": int(r.covered)})
        for r in models.itertuples(index=False):
            model_rows.append({"scenario": scenario, "agent": r.agent, "model": r.model,
                               "n_touches": int(r.n_touches),
                               "loglik_per_touch": _text(r.loglik_per_touch),
                               "best": int(r.best)})
    write_rows(RECOVERY, ["scenario", "agent", "parameter", "truth", "estimate", "ci_low",
                          "ci_high", "identified", "covered"], rows)
    write_rows(MODEL_RECOVERY, ["scenario", "agent", "model", "n_touches", "loglik_per_touch",
                                "best"], model_rows)
    print(f"wrote {RECOVERY} and {MODEL_RECOVERY}; after: {_load()}")


def _text(value: float) -> str:
    return "n/a" if value is None or not np.isfinite(value) else repr(round(float(value), 6))


# --------------------------------------------------------------------------- 2. play

def _family_setup(family: str, participants: int, trials: int, seed: int, trunks: Path | None
                  ) -> tuple[Path, dict, dict, pd.DataFrame]:
    """The family's design, similarity and simulated participants (made once)."""
    from study.design_files import write_study_design
    from study.fabric_selection import read_confusion
    from study.simulate import SimulationModel, simulate_participants
    from tart.pipeline import DEMO_FABRICS, SIMILARITY_NAME, _write_similarity

    root = WORK / family
    if family == "demo":
        fabrics, sensor = list(DEMO_FABRICS), {"kind": "synthetic"}
    else:
        from benchmarks.bench_lofo_active import held_out_set
        from robot.sensors.replay import ReplaySensor

        folder = held_out_set(WORK, family, 8, 24, 2).resolve()
        fabrics, sensor = sorted(ReplaySensor(folder).fabrics), {"kind": "replay",
                                                                 "path": str(folder)}
    model: dict = {"weights": "tactile-v1"}
    if trunks is not None and family != "demo":
        model = {"weights": str((trunks / f"simclr-bg-without-{family}-300-s0.pt").resolve())}
    similarity_path = root / "design" / SIMILARITY_NAME
    if not similarity_path.exists():
        from robot.sensors.interface import make_sensor
        from robot.survey.difficulty import measure_difficulty

        write_study_design(fabrics=fabrics, participants=participants, seed=seed,
                           out=root / "design", force=True, title=f"exploration {family}")
        if sensor["kind"] == "replay":
            from robot.sensors.replay import ReplaySensor

            made = ReplaySensor(sensor["path"])
        else:
            made = make_sensor("synthetic")
        try:
            difficulty = measure_difficulty(made, fabrics, touches=12, seed=seed)
        finally:
            made.close()
        _write_similarity(similarity_path, fabrics, difficulty.pair_confusion)
    similarity = read_confusion(similarity_path)
    if not (root / "data").exists():
        simulate_participants(root / "design", participants, seed, root / "data",
                              SimulationModel(video_share=0.1), similarity, trials=trials,
                              provenance={"similarity": str(similarity_path)})
    return root, sensor, model, similarity


def _write_fold(root: Path, fold: int, trials: pd.DataFrame, touches: pd.DataFrame) -> Path:
    """The participants' records of one fold's trials, as a data folder of their own."""
    from protocols import TOUCHES, TRIALS, human_path, write_table

    folder = root / f"fold{fold}"
    for (agent, session), rows in trials.groupby(["agent", "session"]):
        keep = touches[(touches["agent"] == agent) & (touches["session"] == session)
                       & touches["trial"].isin(rows["trial"])]
        write_table(human_path(folder, agent, session, "events"), keep, TOUCHES,
                    {"fold": fold})
        write_table(human_path(folder, agent, session, "beh"), rows, TRIALS, {"fold": fold})
    return folder


def play(families: list[str], participants: int, trials: int, seed: int, workers: int,
         trunks: Path | None) -> None:
    """Simulate, cross-fit and run the matched robots of every family; write the trials."""
    import yaml

    from benchmarks._tsv import read_rows, write_rows
    from robot.execution.driver import run_protocol
    from study.exploration.fit import fit_visits, write_fit
    from study.exploration.sequences import read_participant_records, trial_visits

    print(f"before: {_load()}", flush=True)
    kept = [r for r in read_rows(PLAY) if r["family"] not in families or r["group"] == "replay"]
    out_rows = list(kept)
    for family in families:
        started = time.perf_counter()
        root, sensor, model, similarity = _family_setup(family, participants, trials, seed,
                                                        trunks)
        records, touches = read_participant_records(root / "data")
        half = int(records.groupby("agent")["trial"].max().max()) // 2  # as simulated
        folds = {1: records[records["trial"] <= half], 2: records[records["trial"] > half]}
        for fold, own in folds.items():
            other = folds[3 - fold]
            other_touches = touches.merge(other[["agent", "session", "trial"]])
            fit_file = root / f"fit-for-fold{fold}_exploration.tsv"
            if not fit_file.exists():
                parameters, comparison = fit_visits(other, trial_visits(other, other_touches),
                                                    similarity, compare=False)
                write_fit(fit_file, parameters, comparison, {"fitted_on": f"fold {3 - fold}"})
            folder = root / f"fold{fold}"
            if not folder.exists():
                _write_fold(root, fold, own, touches)
            protocol = root / f"fold{fold}.yaml"
            protocol.write_text(yaml.safe_dump({
                "kind": "robot-run", "name": f"exploration-{family}-fold{fold}", "seed": seed,
                "layouts": {"design": str((root / "design" /
                                           "task-fabric4afc_canonical_design.tsv").resolve())},
                "strategies": [{"name": "human", "fit": str(fit_file.resolve())},
                               *STRATEGIES[1:]],
                "sensor": sensor, "model": model}, sort_keys=False), encoding="utf-8")
            summary = run_protocol(protocol, folder, matched_to=folder, progress=False,
                                   workers=workers)
            print(f"{family} fold {fold}: {summary.trials_run} robot trials run, "
                  f"{summary.trials_skipped} already done", flush=True)
            out_rows += _trial_rows(family, fold, folder)
        write_rows(PLAY, PLAY_FIELDS, out_rows)
        print(f"{family}: {time.perf_counter() - started:.0f} s; {_load()}", flush=True)
    print(f"wrote {PLAY}")


def _trial_rows(family: str, fold: int, folder: Path) -> list[dict]:
    """Every trial of a fold folder: who, its correctness and its dwell distribution."""
    from analysis.dwell import dwell_distributions
    from analysis.load import load_records

    records = load_records(folder)
    dwell = dwell_distributions(records.trials, records.touches)
    rows = []
    for r in dwell.itertuples(index=False):
        rows.append({"family": family, "fold": fold, "group": r.group,
                     "participant": r.participant, "trial": int(r.trial),
                     "design_trial": int(r.design_trial), "n_touches": int(r.n_touches),
                     "correct": int(r.correct),
                     **{d: _text(getattr(r, d)) for d in DWELL}})
    return rows


def replay(families: list[str], seed: int) -> None:
    """The floor: each participant's trials replayed by their *true* rule, their own answer
    as the chosen comparison and their own touch count (group ``replay``, 1 s a touch).

    The closest any robot that samples a participant's rule could come: two independent
    draws of the same person's later visits. Read from the ``play`` work folder (the
    simulated participants' records and their true parameters); rows of group ``replay``
    are replaced in the results file.
    """
    from benchmarks._tsv import read_rows, write_rows
    from protocols.exploration import draw_next_visit, opening
    from study.design_files import read_designs
    from study.exploration.sequences import read_participant_records, trial_visits
    from study.fabric_selection import read_confusion
    from study.simulate import SimulationModel, simulated_exploration
    from tart.pipeline import SIMILARITY_NAME

    rows = [r for r in read_rows(PLAY)
            if not (r["group"] == "replay" and r["family"] in families)]
    for family in families:
        root = WORK / family
        similarity = read_confusion(root / "design" / SIMILARITY_NAME)
        design = read_designs([root / "design"])
        records, touches = read_participant_records(root / "data")
        visits = trial_visits(records, touches)
        labels = sorted(design["participant"].astype(str).unique())
        trials_per = int(records.groupby("agent").size().max())
        half = trials_per // 2
        for index, label in enumerate(labels):
            agent = f"sim{label}"
            own = visits[visits["agent"] == agent]
            if own.empty:
                continue
            rows_design = design[design["participant"].astype(str) == label].sort_values(
                "trial").head(trials_per)
            truth = simulated_exploration(rows_design, index, seed,
                                          SimulationModel(video_share=0.1), similarity)
            rng = np.random.default_rng([seed, 0xF100, index])
            w = [truth[f"preference_{i}"] for i in range(1, 5)]
            for r in own.itertuples(index=False):
                sequence = list(opening(bool(truth["right_to_left"])))
                while len(sequence) < int(r.n_recorded):
                    sequence.append(draw_next_visit(rng, truth["revisit_reference"],
                                                    truth["revisit_chosen"], w,
                                                    int(r.response), sequence[-1]))
                counts = np.bincount(sequence, minlength=5) / len(sequence)
                rows.append({"family": family, "fold": 1 if int(r.trial) <= half else 2,
                             "group": "replay", "participant": agent, "trial": int(r.trial),
                             "design_trial": int(r.design_trial),
                             "n_touches": len(sequence), "correct": int(r.correct),
                             **{d: _text(v) for d, v in zip(DWELL, counts, strict=True)}})
    write_rows(PLAY, PLAY_FIELDS, rows)
    print(f"wrote the replays of {', '.join(families)} into {PLAY}")


# --------------------------------------------------------------------------- 3. tables

def read_play(path: Path = PLAY) -> pd.DataFrame:
    """The ``play`` results, typed, the families in :data:`FAMILIES` order."""
    frame = pd.read_csv(path, sep="\t", na_values=["n/a"], keep_default_na=False,
                        dtype={"participant": str})
    rank = {f: i for i, f in enumerate(FAMILIES)}
    order = frame["family"].map(lambda f: rank.get(f, len(rank)))
    return frame.iloc[np.argsort(order.to_numpy(), kind="stable")].reset_index(drop=True)


def js_by_answer(frame: pd.DataFrame) -> pd.DataFrame:
    """Per family, group and the participant's answer (right or wrong): the mean JS of a
    trial to its own participant's trial of the same design trial, over trials.

    Where the participant answered wrong, "the comparison finally chosen" (their answer)
    and the robot's prediction (mostly right) differ, so the human policy's revisits go
    where the participant's did not; this splits the distance by it.
    """
    from analysis.dwell import jensenshannon

    people = frame[frame["group"] == "simulated"]
    robots = frame[frame["group"] != "simulated"].merge(
        people[["family", "participant", "design_trial", "correct", *DWELL]],
        on=["family", "participant", "design_trial"], suffixes=("", "_own"))
    robots = robots.dropna(subset=[*DWELL, *(f"{d}_own" for d in DWELL)])
    robots["js"] = jensenshannon(robots[DWELL].to_numpy(float),
                                 robots[[f"{d}_own" for d in DWELL]].to_numpy(float))
    robots["answer"] = np.where(robots["correct_own"] == 1, "right", "wrong")
    return (robots.groupby(["family", "answer", "group"], sort=False)["js"]
            .agg(["mean", "size"]).reset_index())


def per_participant(frame: pd.DataFrame) -> pd.DataFrame:
    """Per family, participant and group: accuracy and mean JS to the participant's trials.

    ``js_own``: a robot trial against its own participant's trial of the same design trial
    (for a participant: n/a); ``js_others``: against every *other* participant's trial of
    that design trial (for a participant: the inter-participant distance), averaged over
    those pairs and then over the trials.
    """
    from analysis.dwell import jensenshannon

    rows = []
    for family, fam in frame.groupby("family", sort=False):
        people = fam[fam["group"] == "simulated"]
        lookup = {(p, d): v for p, d, v in zip(people["participant"], people["design_trial"],
                                                people[DWELL].to_numpy(float), strict=True)}
        by_design: dict[int, list[tuple[str, np.ndarray]]] = {}
        for p, d, v in zip(people["participant"], people["design_trial"],
                           people[DWELL].to_numpy(float), strict=True):
            by_design.setdefault(int(d), []).append((p, v))
        for (group, participant), cell in fam.groupby(["group", "participant"], sort=False):
            own, others = [], []
            for d, v in zip(cell["design_trial"], cell[DWELL].to_numpy(float), strict=True):
                if not np.all(np.isfinite(v)):
                    continue
                if group != "simulated" and (participant, d) in lookup:
                    own.append(float(jensenshannon(v, lookup[(participant, d)])))
                rest = [q for p, q in by_design.get(int(d), []) if p != participant]
                if rest:
                    others.append(float(np.mean(jensenshannon(np.array(rest), v[None, :]))))
            rows.append({"family": family, "group": group, "participant": participant,
                         "trials": len(cell), "accuracy": float(cell["correct"].mean()),
                         "js_own": float(np.mean(own)) if own else np.nan,
                         "js_others": float(np.mean(others)) if others else np.nan})
    return pd.DataFrame(rows)


def paired(a: pd.Series, b: pd.Series) -> dict:
    """Mean difference a − b over participants, its SD, wins, Wilcoxon (exact) and t p."""
    from scipy.stats import ttest_rel, wilcoxon

    pair = pd.concat([a, b], axis=1, keys=["a", "b"]).dropna()
    d = (pair["a"] - pair["b"]).to_numpy(float)
    n = len(d)
    out = {"n": n, "difference": float(d.mean()) if n else np.nan,
           "sd": float(d.std(ddof=1)) if n > 1 else np.nan, "below": int((d < 0).sum()),
           "above": int((d > 0).sum()), "wilcoxon_p": np.nan, "t_p": np.nan}
    if n >= 2 and np.any(d != 0):
        out["wilcoxon_p"] = float(wilcoxon(d, method="exact").pvalue)
        out["t_p"] = float(ttest_rel(pair["a"], pair["b"]).pvalue) if np.std(d) > 0 else 0.0
    return out


def _mean_sd(values: pd.Series, percent: bool = False) -> str:
    scale, digits = (100.0, 1) if percent else (1.0, 3)
    unit = " %" if percent else ""
    return f"{scale * values.mean():.{digits}f} ± {scale * values.std(ddof=1):.{digits}f}{unit}"


def _p(value: float) -> str:
    return "n/a" if not np.isfinite(value) else f"{value:.2g}" if value < 0.001 \
        else f"{value:.3f}"


def _title(group: str) -> str:
    return "human policy" if group == "human" else group


def accuracy_table(summary: pd.DataFrame) -> str:
    """Markdown: each family's accuracy of the human policy beside the strategies, paired."""
    others = STRATEGIES[1:]
    lines = ["| family | participants | simulated participants | "
             + " | ".join(_title(g) for g in STRATEGIES) + " | "
             + " | ".join(f"human − {g} (p W / t)" for g in others) + " |",
             "|" + " --- |" * (3 + len(STRATEGIES) + len(others))]
    for family, fam in summary.groupby("family", sort=False):
        by = fam.set_index(["group", "participant"])["accuracy"]
        groups = set(fam["group"])
        cells = [family, str(fam["participant"].nunique())]
        for group in ("simulated", *STRATEGIES):
            cells.append(_mean_sd(by.loc[group], percent=True) if group in groups else "n/a")
        for other in others:
            if other not in groups:
                cells.append("n/a")
                continue
            t = paired(by.loc["human"], by.loc[other])
            cells.append(f"{100 * t['difference']:+.1f} pts ({_p(t['wilcoxon_p'])} / "
                         f"{_p(t['t_p'])})")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def js_table(summary: pd.DataFrame) -> str:
    """Markdown: JS to the robot's own participant, the human policy beside the strategies."""
    others = STRATEGIES[1:]
    lines = ["| family | " + " | ".join(f"{_title(g)} → own" for g in STRATEGIES)
             + " | replay → own | human policy → others | participant → others | "
             + " | ".join(f"human below {g} (p W)" for g in others)
             + " | own below others (p W) |",
             "|" + " --- |" * (5 + len(STRATEGIES) + len(others))]
    for family, fam in summary.groupby("family", sort=False):
        own = fam.set_index(["group", "participant"])["js_own"]
        away = fam.set_index(["group", "participant"])["js_others"]
        groups = set(fam["group"])
        cells = [family]
        cells += [_mean_sd(own.loc[g]) if g in groups else "n/a" for g in STRATEGIES]
        cells.append(_mean_sd(own.loc["replay"]) if "replay" in groups else "n/a")
        cells += [_mean_sd(away.loc["human"]), _mean_sd(away.loc["simulated"])]
        for g in others:
            if g not in groups:
                cells.append("n/a")
                continue
            t = paired(own.loc["human"], own.loc[g])
            cells.append(f"{t['below']}/{t['n']} ({_p(t['wilcoxon_p'])})")
        t = paired(own.loc["human"], away.loc["human"])
        cells.append(f"{t['below']}/{t['n']} ({_p(t['wilcoxon_p'])})")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def js_by_answer_table(frame: pd.DataFrame) -> str:
    """Markdown: JS to the own participant's trial, split by the participant's answer."""
    split = js_by_answer(frame)
    groups = [g for g in (*STRATEGIES, "replay") if g in set(split["group"])]
    lines = ["| family | participant's answer | trials | "
             + " | ".join(f"{_title(g)} → own" for g in groups) + " |",
             "|" + " --- |" * (3 + len(groups))]
    for family, cells_of in split.groupby("family", sort=False):
        for answer, cell in cells_of.groupby("answer"):  # right, then wrong
            lines.append(_answer_row(family, answer, cell.set_index("group"), groups))
    return "\n".join(lines)


def _answer_row(family: str, answer: str, by: pd.DataFrame, groups: list[str]) -> str:
    n = int(by.loc["human", "size"]) if "human" in by.index else int(by["size"].max())
    cells = [family, answer, str(n)]
    cells += [f"{by.loc[g, 'mean']:.3f}" if g in by.index else "n/a" for g in groups]
    return "| " + " | ".join(cells) + " |"


def recovery_markdown(path: Path = RECOVERY, scenario: str = "drawn") -> str:
    """Markdown: bias, RMSE and coverage per parameter of one recovery scenario."""
    from study.exploration.recovery import recovery_table

    frame = pd.read_csv(path, sep="\t", na_values=["n/a"], keep_default_na=False)
    frame = frame[frame["scenario"] == scenario]
    table = recovery_table(frame.assign(covered=frame["covered"].astype(bool)))
    lines = ["| parameter | participants | mean truth | bias | RMSE | 95 % coverage (SE) | "
             "mean width | identified | r(truth, estimate) |", "|" + " --- |" * 9]
    for r in table.itertuples(index=False):
        lines.append(f"| {r.parameter} | {r.participants} | {r.truth_mean:.3f} | "
                     f"{r.bias:+.3f} | {r.rmse:.3f} | {100 * r.coverage:.1f} % "
                     f"({100 * r.coverage_se:.1f}) | {r.width:.3f} | "
                     f"{100 * r.identified:.0f} % | "
                     + ("n/a" if not np.isfinite(r.truth_estimate_r)
                        else f"{r.truth_estimate_r:.2f}") + " |")
    return "\n".join(lines)


def tradeoff_markdown(path: Path = RECOVERY, scenario: str = "drawn",
                      threshold: float = 0.3) -> str:
    """Markdown: pairs of parameters whose estimation errors move together (trade-offs).

    The correlation over participants of (estimate − truth) of two parameters; pairs with
    ``|r| >= threshold`` are listed (the preference weights sum to 1, so their errors are
    negatively correlated by construction and left out among themselves).
    """
    frame = pd.read_csv(path, sep="\t", na_values=["n/a"], keep_default_na=False)
    frame = frame[frame["scenario"] == scenario]
    errors = (frame.assign(error=frame["estimate"] - frame["truth"])
              .pivot(index="agent", columns="parameter", values="error"))
    names = [c for c in errors.columns if errors[c].notna().sum() > 2 and errors[c].std() > 0]
    lines = ["| parameters | r(errors) | participants |", "| --- | --- | --- |"]
    found = []
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            if a.startswith("preference") and b.startswith("preference"):
                continue
            pair = errors[[a, b]].dropna()
            r = float(np.corrcoef(pair[a], pair[b])[0, 1])
            if abs(r) >= threshold:
                found.append((abs(r), f"| {a} – {b} | {r:+.2f} | {len(pair)} |"))
    lines += [line for _, line in sorted(found, reverse=True)] or ["| none | | |"]
    return "\n".join(lines)


def model_recovery_markdown(path: Path = MODEL_RECOVERY) -> str:
    """Markdown: how often each next-visit model predicts simulated participants best."""
    frame = pd.read_csv(path, sep="\t", na_values=["n/a"], keep_default_na=False)
    lines = ["| scenario | participants | uniform | position | leader | full | full best |",
             "|" + " --- |" * 7]
    for scenario, cell in frame.groupby("scenario", sort=False):
        wide = cell.pivot(index="agent", columns="model", values="loglik_per_touch")
        best = cell[cell["best"] == 1]["model"].value_counts()
        means = [f"{wide[m].mean():.3f}" for m in ("uniform", "position", "leader", "full")]
        lines.append(f"| {scenario} | {len(wide)} | " + " | ".join(means)
                     + f" | {int(best.get('full', 0))} / {len(wide)} |")
    return "\n".join(lines)


DOC = Path("docs/exploration.md")


def tables() -> dict[str, str]:
    """Every table of docs/exploration.md by its marker, as the page prints them."""
    out = {"recovery-drawn": recovery_markdown(scenario="drawn"),
           "recovery-paper": recovery_markdown(scenario="paper"),
           "recovery-tradeoffs": tradeoff_markdown(),
           "model-recovery": model_recovery_markdown()}
    if PLAY.exists():
        summary = per_participant(read_play())
        out["accuracy"] = accuracy_table(summary)
        out["js"] = js_table(summary)
        out["js-by-answer"] = js_by_answer_table(read_play())
    return out


def page_tables(text: str) -> dict[str, str]:
    """The tables between ``<!-- exploration:NAME:start -->`` and ``...:end -->`` markers."""
    import re

    return {m.group(1): m.group(2).strip() for m in re.finditer(
        r"<!-- exploration:([a-z-]+):start -->\n(.*?)<!-- exploration:\1:end -->", text,
        flags=re.S)}


def write_page(path: Path = DOC) -> None:
    """Replace every marked table of the page by the one the results files give."""
    import re

    from protocols import atomic_write_text

    text = path.read_text(encoding="utf-8")
    for name, table in tables().items():
        text, n = re.subn(rf"(<!-- exploration:{name}:start -->\n).*?"
                          rf"(<!-- exploration:{name}:end -->)",
                          lambda m, t=table: f"{m.group(1)}{t}\n{m.group(2)}", text,
                          flags=re.S)
        if n != 1:
            raise SystemExit(f"{path}: no marker pair for table {name!r}")
    atomic_write_text(path, text)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("phase", choices=["recovery", "play", "replay", "table"])
    parser.add_argument("--participants", type=int, default=None,
                        help="recovery: 240; play: 10 per family")
    parser.add_argument("--trials", type=int, default=32)
    parser.add_argument("--seed", type=int, default=None,
                        help="recovery: 0; play: 7 (the demo's)")
    parser.add_argument("--families", default=",".join(FAMILIES))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--trunks", type=Path, default=None)
    parser.add_argument("--write", action="store_true",
                        help="table: write the tables into docs/exploration.md")
    args = parser.parse_args()
    if args.phase == "recovery":
        recovery(args.participants or 240, args.trials,
                 0 if args.seed is None else args.seed)
    elif args.phase == "play":
        play(args.families.split(","), args.participants or 10, args.trials,
             7 if args.seed is None else args.seed, args.workers, args.trunks)
    elif args.phase == "replay":
        replay(args.families.split(","), 7 if args.seed is None else args.seed)
    elif args.write:
        write_page()
        print(f"wrote the tables of {DOC}")
    else:
        print("\n\n".join(tables().values()))


if __name__ == "__main__":
    main()
