"""The paper reproduced: docs/reproduction.md and the README's paragraph, from committed results.

Two steps, run from the repository root::

    # 1. records -> benchmarks/results/repro-*.tsv (the committed evidence)
    PYTHONPATH=. python benchmarks/reproduction.py collect \\
        --table1 ablation --matched matched
    # 2. benchmarks/results/repro-*.tsv (+ classify-*.tsv) -> docs/reproduction.md, README block
    PYTHONPATH=. python benchmarks/reproduction.py
    PYTHONPATH=. python benchmarks/reproduction.py --check   # exit 1 if either is stale

``collect`` reads the records of ``tart robot sweep benchmarks/repro-sweep-table1.yaml``
(``--table1``: Table I's DA rows and the rounds behind Fig. 4) and of the matched design
(``--matched``: ``tart design`` of the human study, ``tart simulate participants`` and
``tart robot run robot-default --matched-to``, Table II's robot side and Figs. 5–6),
through the suite's own analysis functions, and writes small TSVs. The page is rendered
from those TSVs alone (:func:`render_page`), so ``tests/test_reproduction_page.py`` can
check that the committed page is what the committed results give.

Numbering: the suite calls the paper's human-vs-robot table (``table:experiment_acc``,
participants 66.88 % ± 16.93 %) "Table II" and its ablation on the Active Clothing
Perception data set (``table:experiment_acc_newdata``) "Table I", although the paper's
LaTeX source has them in the other order. The page names each by its content and label.

Power: every comparison row gives the smallest difference its n detects with 80 % power
at two-sided α = 0.05. For two independent proportions, the normal-approximation sample
size formula without continuity correction (Fleiss, Levin & Paik 2003, *Statistical
Methods for Rates and Proportions*, 3rd ed., eq. 4.14), solved for the difference from
the observed baseline; for a difference of two means, ``(z_0.975 + z_0.8) *
sqrt(s_a^2 / n_a + s_b^2 / n_b)`` (the same normal approximation, with the observed SDs).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from scipy import stats  # noqa: E402

from benchmarks._tsv import read_rows, write_rows  # noqa: E402
from protocols import atomic_write_text  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results"
PAGE = ROOT / "docs" / "reproduction.md"
README = ROOT / "README.md"
README_SECTION = "reproduction"
"""The README block's name: between ``<!-- readme_figures:reproduction:start -->`` and
``...:end -->`` (the markers of benchmarks/readme_figures.py, whose helpers write it)."""

FILES = {
    "table1": "repro-table1-trials.tsv",
    "table1_hard": "repro-table1-hard-trials.tsv",
    "hard_selection": "hard-fabrics-selection.tsv",
    "entropy_rounds": "repro-entropy-rounds.tsv",
    "entropy_trials": "repro-entropy-trials.tsv",
    "matched": "repro-matched-accuracy.tsv",
    "js": "repro-js.tsv",
    "most_touched": "repro-most-touched.tsv",
    "classify": "repro-classify.tsv",
    "models_cost": "models-trial-cost.tsv",
    "runs": "repro-runs.tsv",
}
"""The results files the page reads (under benchmarks/results/); ``runs`` says how each
set of records was made (command, n, CPU conditions)."""

Z_ALPHA = float(stats.norm.ppf(0.975))
Z_POWER = float(stats.norm.ppf(0.80))
STRATEGIES = ("variance", "entropy", "random", "yoto")
TITLE = {"inception-s": "Inception-S", "inception-ri": "Inception-RI",
         "variance": "Variance", "entropy": "Entropy", "random": "Random", "yoto": "YOTO",
         "simulated": "Simulated participants"}
TABLE1_CELLS = {"da025": "DA, DR=0.25", "noda": "No DA", "dr05": "DR=0.5", "dr015": "DR=0.15",
                "dr005": "DR=0.05"}
PAPER_TABLE1 = {  # table:experiment_acc_newdata (the suite's "Table I"), percentages
    "da025": {"variance": 68.13, "entropy": 78.44, "random": 81.87, "yoto": 46.88},
    "noda": {"variance": 50.0, "entropy": 59.22, "random": 62.66, "yoto": 49.22},
    "dr05": {"variance": 55.94, "entropy": 80.94, "random": 79.06, "yoto": 49.06},
    "dr015": {"variance": 70.94, "entropy": 80.31, "random": 79.69, "yoto": 47.19},
    "dr005": {"variance": 68.75, "entropy": 84.38, "random": 86.56, "yoto": 50.0},
}
PAPER_TABLE1_SD = {  # its ±: SDs over single trials
    "da025": {"variance": 46.8, "entropy": 40.81, "random": 37.02, "yoto": 50.7},
    "noda": {"variance": 50.8, "entropy": 48.33, "random": 47.38, "yoto": 50.19},
    "dr05": {"variance": 50.15, "entropy": 37.01, "random": 39.54, "yoto": 50.12},
    "dr015": {"variance": 45.25, "entropy": 39.55, "random": 36.23, "yoto": 50.43},
    "dr005": {"variance": 47.09, "entropy": 36.89, "random": 33.47, "yoto": 49.25},
}
PAPER_TABLE2 = {"variance": (90.00, 15.24), "entropy": (88.13, 14.24), "random": (89.38, 14.35),
                "yoto": (80.63, 22.42)}  # table:experiment_acc (the suite's "Table II")
PAPER_JS = {("variance", "entropy"): 0.14, ("entropy", "random"): 0.12,
            ("variance", "random"): 0.16}
PAPER_JS_PARTICIPANT = {"variance": 0.219, "entropy": 0.218, "random": 0.231}
PAPER_MOST_TOUCHED = {"simulated": 63.75, "variance": 56.25, "entropy": 32.5}
PAPER_FIG2 = {"inception-pt": 95.2, "inception-ri": 94.2, "inception-s": 92.6}

NOT_RUN = "not run here (CPU time)"
FULL_TABLE1 = "tart robot sweep robot-sweep-ablation --out ablation --set seeds=4"
FULL_MODELS = ("tart robot sweep robot-sweep-models --out models --set seeds=4 "
               "--set model.weights=/path/to/inception_v3_google-0cc3c7bd.pth")
FULL_FIG2 = ("tart robot classify --out fig2 --models inception-s,inception-ri,inception-pt "
             "--runs 5 --until-plateau 10 --eval-every 25 --steps 3000 "
             "--imagenet-weights /path/to/inception_v3_google-0cc3c7bd.pth")
FULL_MATCHED = ("tart design --protocol protocols/paper-human-study.yaml --out design && "
                "tart simulate participants --design design --out matched && "
                "tart robot run robot-default --out matched --matched-to matched "
                "--set 'strategies=[variance,entropy,random,yoto]'")


# --- small statistics ---------------------------------------------------------------------

def wilson(k: float, n: int) -> tuple[float, float]:
    """Wilson 95 % interval of ``k`` successes in ``n`` (``k`` may be fractional credit).

    Examples
    --------
    >>> [round(v, 4) for v in wilson(8, 10)]
    [0.4902, 0.9433]
    """
    if n == 0:
        return math.nan, math.nan
    p, z = k / n, Z_ALPHA
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return float(centre - half), float(centre + half)


def newcombe(k1: float, n1: int, k2: float, n2: int) -> tuple[float, float, float]:
    """Difference ``k1/n1 - k2/n2`` and its Newcombe (hybrid Wilson) 95 % interval.

    Newcombe (1998), *Statistics in Medicine* 17, 873–890, method 10.

    Examples
    --------
    >>> [round(v, 4) for v in newcombe(8, 10, 4, 10)]   # Wilson 0.4902-0.9433, 0.1682-0.6873
    [0.4, -0.0226, 0.6725]
    """
    p1, p2 = k1 / n1, k2 / n2
    l1, u1 = wilson(k1, n1)
    l2, u2 = wilson(k2, n2)
    d = p1 - p2
    low = d - math.sqrt((p1 - l1) ** 2 + (u2 - p2) ** 2)
    high = d + math.sqrt((u1 - p1) ** 2 + (p2 - l2) ** 2)
    return d, low, high


def mde_proportions(p0: float, n0: int, n1: int | None = None) -> float:
    """Smallest rise over ``p0`` that groups of ``n0`` (at ``p0``) and ``n1`` detect.

    80 % power, two-sided α = 0.05: the normal-approximation formula without
    continuity correction (Fleiss, Levin & Paik 2003, eq. 4.14) for unequal groups,
    solved for ``p1 - p0`` by bisection; NaN when no rise up to 100 % is detectable.
    A very large ``n0`` makes ``p0`` a fixed reference value.

    Examples
    --------
    >>> round(mde_proportions(0.5, 100), 3)   # 100 a group from 50 %: about 19 points
    0.193
    """
    n1 = n0 if n1 is None else n1

    def power(p1: float) -> float:
        q = (p0 * n0 + p1 * n1) / (n0 + n1)
        se0 = math.sqrt(q * (1 - q) * (1 / n0 + 1 / n1))
        se1 = math.sqrt(p1 * (1 - p1) / n1 + p0 * (1 - p0) / n0)
        return float(stats.norm.cdf((p1 - p0 - Z_ALPHA * se0) / se1))

    low, high = p0, 1.0 - 1e-9
    if power(high) < 0.8:
        return math.nan
    for _ in range(80):
        mid = (low + high) / 2
        low, high = (mid, high) if power(mid) < 0.8 else (low, mid)
    return high - p0


def mde_means(sd_a: float, n_a: int, sd_b: float, n_b: int) -> float:
    """Smallest difference of two means the samples detect (80 %, two-sided 0.05, normal).

    Examples
    --------
    >>> round(mde_means(1.0, 16, 1.0, 16), 3)   # 2.8016 * sqrt(2 / 16)
    0.991
    """
    return float((Z_ALPHA + Z_POWER) * math.sqrt(sd_a ** 2 / n_a + sd_b ** 2 / n_b))


def t_ci(mean: float, sd: float, n: int) -> tuple[float, float]:
    """The 95 % t interval of a mean from its SD and n (NaN for n < 2)."""
    if n < 2 or math.isnan(sd):
        return math.nan, math.nan
    half = stats.t.ppf(0.975, n - 1) * sd / math.sqrt(n)
    return mean - half, mean + half


def welch(m_a: float, s_a: float, n_a: int, m_b: float, s_b: float, n_b: int
          ) -> tuple[float, float, float]:
    """Difference of two means and its Welch 95 % interval."""
    va, vb = s_a ** 2 / n_a, s_b ** 2 / n_b
    se = math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va ** 2 / (n_a - 1) + vb ** 2 / (n_b - 1)) if se > 0 else 1.0
    half = stats.t.ppf(0.975, df) * se
    d = m_a - m_b
    return d, d - half, d + half


# --- results files ------------------------------------------------------------------------

write_tsv = write_rows
"""Write a results file whole (atomically)."""


def read_tsv(path: Path) -> list[dict[str, str]]:
    """The rows of a results file; one clear line when it is missing."""
    if not path.exists():
        raise SystemExit(f"{path}: no results file; run benchmarks/reproduction.py collect")
    return read_rows(path)


def _g(value: float, digits: int = 4) -> str:
    return "n/a" if value is None or (isinstance(value, float) and math.isnan(value)) else (
        f"{value:.{digits}f}")


def complete_participants(comp) -> list[str]:
    """Participants every one of whose trials each matched strategy has run (a run cut short
    by the deadline leaves its last participant out, so every strategy has the same trials)."""
    own = comp[comp["agent_kind"] != "robot"].groupby("participant").size()
    robot = comp[comp["agent_kind"] == "robot"]
    if robot.empty:
        return []
    done = robot.groupby(["participant", "group"]).size().unstack(fill_value=0)
    strategies = list(done.columns)
    return sorted(p for p in done.index
                  if all(done.loc[p, g] == own.get(p, -1) for g in strategies))


FIG2_FABRICS = ["F01", "F02", "F03", "F04", "F05", "F06", "F08", "F09"]
FIG2_SETTINGS = {"steps": 3000, "eval_every": 25, "patience": 10, "input_size": [96, 128],
                 "train_per_fabric": 10, "val_per_fabric": 20}
"""The supervised experiment the page reports (``collect --classify`` refuses others): every
run trained to its plateau (no gain over 10 evaluations 25 steps apart), at most 3,000
steps."""
FIG2_CONDITIONS = ("8 synthetic fabrics (F01–F06, F08, F09), 96×128 input, each run to its "
                   "plateau")
FIG2_COMMAND = ("tart robot classify --out fig2-MODEL --models MODEL --fabrics "
                f"{','.join(FIG2_FABRICS)} --runs 5 --steps 3000 --eval-every 25 "
                "--until-plateau 10 --threads 1 --input-size 96x128")

TABLE1_COMMAND = ("tart robot sweep benchmarks/repro-sweep-table1.yaml --out ablation "
                  "--workers 1")
TABLE1_HARD_COMMAND = ("tart robot sweep robot-sweep-ablation-hard --out ablation-hard "
                       "--workers 1")
SELECT_COMMAND = "PYTHONPATH=. python benchmarks/select_hard_fabrics.py"
MATCHED_COMMAND = FULL_MATCHED


def _sweep_trials(folder: Path) -> tuple[list[dict], object]:
    """A Table I sweep's trials (``configuration`` = the cell's label) and its records."""
    from analysis.load import load_records, sweep_set

    rec = load_records(folder)
    sweep = sweep_set(rec.trials)
    label = {name: cell for cell, name in TABLE1_CELLS.items()}
    sweep = sweep.assign(configuration=sweep["configuration"].astype(str).map(
        lambda c: label.get(c, c)))
    rows = [{"configuration": r.configuration, "strategy": r.group, "trial": int(r.trial),
             "correct": int(r.correct)}
            for r in sweep.sort_values(["configuration", "group", "trial"]).itertuples()]
    return rows, (rec, sweep)


def _sweep_n(sweep) -> str:
    cells = sweep.groupby(["configuration", "group"]).size()
    return f"{len(sweep)} trials; " + (f"{cells.min()}" if cells.min() == cells.max()
                                       else f"{cells.min()}–{cells.max()}") + \
        " per cell and strategy"


def collect(table1: Path | None, matched: Path | None, results: Path = RESULTS,
            where: str = "", classify: list[Path] | None = None,
            table1_hard: Path | None = None) -> list[Path]:
    """Read the records and write the repro-*.tsv results files; return the paths written.

    Parameters
    ----------
    table1 : path, optional
        Data folder of the Table I sweep (cells ``da025``, ``noda``, ... under it).
    matched : path, optional
        Data folder of the matched design (simulated participants and the robot runs
        matched to them).
    results : path
        Where the results files go.
    where : str
        How and where the records were made (machine, code, wall time), for the page.
    classify : list of path, optional
        Data folders of ``tart robot classify`` runs of the page's supervised experiment
        (:data:`FIG2_SETTINGS` on :data:`FIG2_FABRICS`; a folder per model is fine).
    table1_hard : path, optional
        Data folder of ``tart robot sweep robot-sweep-ablation-hard`` (Table I on the hard
        fabric set).

    Returns
    -------
    list of pathlib.Path
    """
    from analysis.dwell import (
        dwell_distributions,
        js_inter_participant,
        js_participant_strategy,
        js_strategy_strategy,
    )
    from analysis.load import comparison_set, load_records
    from analysis.most_touched import most_touched
    from analysis.rounds.entropy import entropy_by_round, trial_entropy_areas

    written: list[Path] = []
    runs = {r["set"]: r for r in (read_tsv(results / FILES["runs"])
                                  if (results / FILES["runs"]).exists() else [])}
    if table1_hard is not None:
        rows, (_, sweep) = _sweep_trials(table1_hard)
        path = results / FILES["table1_hard"]
        write_tsv(path, ["configuration", "strategy", "trial", "correct"], rows)
        written.append(path)
        runs["table1-hard"] = {"set": "table1-hard", "command": TABLE1_HARD_COMMAND,
                               "n": _sweep_n(sweep), "where": where}
    if table1 is not None:
        rows, (rec, sweep) = _sweep_trials(table1)
        path = results / FILES["table1"]
        write_tsv(path, ["configuration", "strategy", "trial", "correct"], rows)
        written.append(path)
        summary = entropy_by_round(rec.rounds, sweep, order=rec.strategies)
        summary = summary.rename(columns={"group": "strategy"})
        path = results / FILES["entropy_rounds"]
        write_tsv(path, list(summary.columns), [
            {k: (_g(v) if isinstance(v, float) else v) for k, v in row.items()}
            for row in summary.to_dict("records")])
        written.append(path)
        areas = trial_entropy_areas(rec.rounds, sweep)
        path = results / FILES["entropy_trials"]
        write_tsv(path, list(areas.columns), [
            {k: (_g(v, 6) if isinstance(v, float) else v) for k, v in row.items()}
            for row in areas.to_dict("records")])
        written.append(path)
        runs["table1"] = {"set": "table1", "command": TABLE1_COMMAND, "n": _sweep_n(sweep),
                          "where": where}
    if matched is not None:
        rec = load_records(matched)
        comp, _ = comparison_set(rec.trials)
        participants = comp.loc[comp["agent_kind"] == "simulated", "participant"].nunique()
        robot_parts = complete_participants(comp)
        comp = comp[comp["participant"].isin(robot_parts)]
        runs["matched"] = {"set": "matched", "command": MATCHED_COMMAND,
                           "n": f"{len(robot_parts)} of {participants} simulated participants "
                                f"run ({(comp['agent_kind'] != 'robot').sum()} participant "
                                f"trials, {(comp['agent_kind'] == 'robot').sum()} robot trials "
                                f"matched to them)", "where": where,
                           "n_participants": str(len(robot_parts))}
        rows = []
        for group, part in comp.groupby("group", sort=False):
            per_unit = part.groupby("unit")["correct"].mean()
            rows.append({"group": group, "n_units": per_unit.size, "n_trials": len(part),
                         "n_correct": int(part["correct"].sum()),
                         "mean_units": _g(float(per_unit.mean())),
                         "sd_units": _g(float(per_unit.std(ddof=1))),
                         "mean_touches": _g(float(part["n_touches"].mean()), 3)})
        path = results / FILES["matched"]
        write_tsv(path, ["group", "n_units", "n_trials", "n_correct", "mean_units", "sd_units",
                         "mean_touches"], rows)
        written.append(path)
        dwell = dwell_distributions(comp, rec.touches)
        dwell = dwell[dwell["group"].astype(str) != "yoto"]  # the paper leaves YOTO out
        js_rows = []
        for kind, table in (("strategy-strategy", js_strategy_strategy(dwell)),
                            ("participant-strategy", js_participant_strategy(dwell)),
                            ("inter-participant", js_inter_participant(dwell))):
            for r in table.itertuples():
                js_rows.append({"kind": kind, "row": r.row, "col": r.col,
                                "n_pairs": int(r.n_pairs), "mean": _g(float(r.mean)),
                                "sd": _g(float(r.sd))})
        path = results / FILES["js"]
        write_tsv(path, ["kind", "row", "col", "n_pairs", "mean", "sd"], js_rows)
        written.append(path)
        touched = most_touched(comp, rec.touches, order=rec.strategies)
        path = results / FILES["most_touched"]
        write_tsv(path, ["group", "n_trials", "n_tied", "credit", "share"], [
            {"group": r.group, "n_trials": int(r.n_trials), "n_tied": int(r.n_tied),
             "credit": _g(float(r.credit)), "share": _g(float(r.share))}
            for r in touched.itertuples()])
        written.append(path)
    if classify:
        rows, models, made_with, first = [], {}, None, None
        for folder in classify:
            key, found = _classify_records(folder)
            if made_with is None:
                made_with, first = key, folder
            elif key != made_with:
                raise SystemExit(f"{folder}: made with other settings than {first}; a run "
                                 "of one cannot stand beside the runs of the other")
            for model, run in dict.fromkeys((r["model"], r["run"]) for r in found):
                if run in models.setdefault(model, set()):
                    raise SystemExit(f"{folder}: {model} run {run} is in another folder too; "
                                     "one run counted twice is not two runs")
                models[model].add(run)
            rows += found
        path = results / FILES["classify"]
        write_tsv(path, ["model", "run", "step", "split", "accuracy"], rows)
        written.append(path)
        at = {m: sum(r["plateau"] for r in curves) for m, curves in fig2_runs(rows).items()}
        runs["classify"] = {"set": "classify", "command": FIG2_COMMAND, "where": where,
                            "n": ", ".join(f"{m}: {len(r)} run{'s' * (len(r) != 1)} "
                                          f"({at.get(m, 0)} at the plateau)"
                                          for m, r in models.items())}
    if runs:
        path = results / FILES["runs"]
        write_tsv(path, ["set", "command", "n", "where", "n_participants"],
                  [{"n_participants": "", **r} for r in runs.values()])
        written.append(path)
    return written


def _classify_records(folder: Path) -> tuple[dict, list[dict[str, str]]]:
    """The settings key and the rows of one classify data folder, checked to be the page's
    experiment."""
    import json

    record = folder / "derivatives" / "tart-robot" / "classify" / "fig2_classify.tsv"
    if not record.with_suffix(".json").exists():  # written by an earlier version of tart
        record = folder / "robot" / "classify" / "fig2_classify.tsv"
    try:
        key = json.loads(record.with_suffix(".json").read_text(encoding="utf-8"))
        # no record yet: every run is still training (its rows are in its checkpoint)
        rows = read_tsv(record) if record.exists() else []
    except (OSError, ValueError) as err:
        raise SystemExit(f"{record}: no readable classify record ({err})") from None
    settings = key.get("settings", {})
    wrong = [f"{k} {settings.get(k)!r} (the page's: {v!r})" for k, v in FIG2_SETTINGS.items()
             if settings.get(k) != v]
    if key.get("fabrics") != FIG2_FABRICS:
        wrong.append(f"fabrics {key.get('fabrics')!r} (the page's: {FIG2_FABRICS!r})")
    if key.get("touches") != "synthetic:wovens":
        wrong.append(f"touches {key.get('touches')!r} (the page's: the synthetic wovens)")
    if wrong:
        raise SystemExit(f"{record}: not the page's supervised experiment: {'; '.join(wrong)}")
    return key, rows + _unfinished_runs(record.parent / "checkpoints", settings, rows)


def _unfinished_runs(folder: Path, settings: dict, finished: list[dict[str, str]]
                     ) -> list[dict[str, str]]:
    """The evaluations so far of the runs still training: the rows their checkpoints hold
    (``tart robot classify`` saves them at most every 5 minutes), so that the page shows
    how far a run that has not reached its plateau went. A checkpoint of other settings, or
    of a run the record already holds, is not read."""
    import torch

    done = {(r["model"], int(r["run"])) for r in finished}
    rows: list[dict[str, str]] = []
    for path in sorted(folder.glob("*.pt")) if folder.is_dir() else []:
        try:
            state = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as err:  # a damaged checkpoint: the run restarts, not read here
            print(f"{path}: not read ({str(err).splitlines()[0]})", file=sys.stderr)
            continue
        key = state.get("key", {}) if isinstance(state, dict) else {}
        if key.get("settings") != settings or (key.get("model"), key.get("run")) in done:
            continue
        rows += [{k: str(r[k]) for k in ("model", "run", "step", "split", "accuracy")}
                 for r in state.get("rows", [])]
    return rows


# --- the page -----------------------------------------------------------------------------

def _f(text: str) -> float:
    """A results-file number; NaN for ``n/a``."""
    return math.nan if text in ("n/a", "") else float(text)


def _pct(x: float, digits: int = 1) -> str:
    return "n/a" if math.isnan(x) else f"{100 * x:.{digits}f} %"


def _pts(x: float, digits: int = 1) -> str:
    return "n/a" if math.isnan(x) else f"{100 * x:+.{digits}f}"


def _mde_pts(mde: float) -> str:
    if math.isnan(mde):
        return "none: no rise to 100 % is detectable from this baseline at this n"
    return f"{100 * mde:.1f} points"


def _interval_pct(low: float, high: float) -> str:
    """An interval of a share, clipped to 0–100 % (a t interval over 2 runs can pass them)."""
    return f"[{_pct(max(low, 0.0))}, {_pct(min(high, 1.0))}]"


def _verdict_greater(low: float, high: float) -> str:
    """A claim 'A > B' (an effect) from the interval of A − B.

    Examples
    --------
    >>> [_verdict_greater(*ci)[:8] for ci in ((0.01, 0.2), (-0.2, -0.01), (-0.1, 0.1))]
    ['reproduc', 'reversed', 'not show']
    """
    if math.isnan(low):
        return "not testable here (too few samples)"
    if low > 0:
        return "reproduced"
    if high < 0:
        return "reversed (the interval lies below 0)"
    return "not shown at this n (the interval includes 0)"


class Page:
    """The rows of the page, grouped by the paper's result; rendered to Markdown."""

    def __init__(self) -> None:
        self.groups: list[tuple[str, str, list[list[str]]]] = []
        self.prefaces: dict[int, str] = {}

    def group(self, title: str, note: str, preface: str = "") -> list[list[str]]:
        """A new group's rows (append to them); ``preface``: Markdown shown before its table."""
        rows: list[list[str]] = []
        self.groups.append((title, note, rows))
        self.prefaces[len(self.groups) - 1] = preface
        return rows

    def markdown(self) -> str:
        head = ("| Result | Paper | Suite [95 % CI] (n) | Conditions | Paper's conclusion holds? "
                "| Smallest detectable difference (80 %, α 0.05) |")
        out = []
        for i, (title, note, rows) in enumerate(self.groups):
            out += [f"### {title}", "", note, ""]
            if self.prefaces.get(i):
                out += [self.prefaces[i], ""]
            out += [head, "| --- | --- | --- | --- | --- | --- |"]
            out += ["| " + " | ".join(r) + " |" for r in rows]
            out.append("")
        return "\n".join(out)


def _load(results: Path) -> dict[str, list[dict[str, str]] | None]:
    return {key: (read_tsv(results / name) if (results / name).exists() else None)
            for key, name in FILES.items()}


def _runs(data: dict) -> dict[str, dict[str, str]]:
    return {r["set"]: r for r in (data["runs"] or [])}


SWEEP_CONDITIONS = ("synthetic fabrics (random layouts over F01–F06, F08, F09); fast default "
                    "model (frozen tactile-v1 trunk, MC-dropout head, 72×96 input); budget 25")


HARD_CONDITIONS = ("the hard fabric set (random layouts over H01–H08, the packaged catalogue "
                   "`ablation-hard`); the same model, pinned (frozen tactile-v1 trunk, MC-dropout "
                   "head, 72×96 input); budget 25")
PAPER_CEILING = max(v for cells in PAPER_TABLE1.values() for v in cells.values()) / 100
"""The paper's highest Table I cell (86.56 %): a level above it is "at the ceiling" for a
no-effect claim, which the paper made on levels of 47–87 %."""


def _verdict_no_effect(low: float, high: float, levels: list[float], mde: float,
                       paper_largest: float, ceiling: float | None = PAPER_CEILING) -> str:
    """A claim "no effect" (or "minor") from the interval of the difference, the two cells'
    levels and the row's smallest detectable difference.

    Reproduced only if the interval includes 0, both levels lie off the ceiling (at or
    below the paper's highest Table I cell) and the smallest detectable difference is below
    the largest cell difference the paper's own row shows; otherwise "no difference
    detected" is said, and not counted as reproduced. ``ceiling`` ``None``: no ceiling
    rule (a claim the paper made on levels near this suite's).

    Examples
    --------
    >>> _verdict_no_effect(-0.05, 0.04, [0.6, 0.62], 0.04, 0.0594)[:10]
    'reproduced'
    >>> _verdict_no_effect(-0.05, 0.04, [0.95, 0.96], 0.04, 0.0594)[:22]
    'no difference detected'
    """
    if math.isnan(low):
        return "not testable here (too few samples)"
    if not low <= 0 <= high:
        return "not reproduced (an effect: the interval excludes 0)"
    why = []
    top = max(levels)
    if ceiling is not None and top > ceiling:
        why.append(f"at the ceiling: a level of {_pct(top)}, above the paper's highest cell "
                   f"{_pct(ceiling, 2)}")
    if math.isnan(mde) or mde >= paper_largest:
        why.append(f"smallest detectable difference {_mde_pts(mde)} is not below the paper's "
                   f"largest cell difference here, {100 * paper_largest:.2f} points")
    if why:
        return "no difference detected, not counted as reproduced (" + "; ".join(why) + ")"
    return (f"reproduced (no difference detected{', off the ceiling' * (ceiling is not None)}"
            f", smallest detectable difference below the paper's {100 * paper_largest:.2f} "
            "points)")


def _table1_counts(trials: list[dict[str, str]]) -> tuple[dict, dict]:
    counts: dict[tuple[str, str], list[int]] = {}
    outcome: dict[tuple[str, str], dict[int, int]] = {}  # (cell, strategy) -> trial -> correct
    for r in trials:
        c = counts.setdefault((r["configuration"], r["strategy"]), [0, 0])
        c[0] += int(r["correct"])
        c[1] += 1
        outcome.setdefault((r["configuration"], r["strategy"]), {})[int(r["trial"])] = int(
            r["correct"])
    return counts, outcome


TABLE1_NOTE = (
    "The paper ran it on the Active Clothing Perception data set (yuan2018active), 8 random "
    "fabrics, 32 trials, budget 25; the suite on its synthetic fabrics (no replay of that data "
    "set is available here). The paper's ± are SDs over single trials (46–51 points), so "
    "its percentages carry no interval; the suite's interval is Wilson's over the cell's "
    "trials. Effects are one cell minus another over the trials both ran (trial t is the "
    "same layout and seeds in every cell), with Newcombe's interval, which ignores that "
    "pairing (with positively correlated outcomes it errs wide, not narrow). What is "
    "independent: every trial of a cell is its own random layout with its own seeds (the "
    "paper's 320 are 32 layouts played ten times), so trials are independent given the "
    "set's 8 fabrics; all trials share those fabrics, so no interval here says how another "
    "set of fabrics would do. A row whose paper claim is an effect is reproduced when its "
    "interval excludes 0 in the paper's direction and reversed when it excludes 0 the other "
    "way; a row whose claim is no effect (YOTO and DA, the DR values ≤ 0.25) is reproduced "
    "only when its interval includes 0, both levels lie off the ceiling (at or below the "
    "paper's highest cell, 86.56 %) and its smallest detectable difference is below the "
    "largest cell difference of the paper's own row.")


def _table1_rows(page: Page, data: dict, key: str = "table1", suffix: str = "",
                 title: str = "The ablation (the paper's `table:experiment_acc_newdata`, the "
                              "suite's \"Table I\")",
                 note: str = TABLE1_NOTE, conditions: str = SWEEP_CONDITIONS,
                 command: str = "", preface: str = "") -> tuple[dict, dict]:
    """Table I's levels and effects from the trials file ``key``; row names end in
    ``suffix`` (so two fabric sets' rows stay apart in the summary)."""
    counts, outcome = _table1_counts(data[key] or [])
    command = command or FULL_TABLE1
    rows = page.group(title, note, preface)
    for cell, label in TABLE1_CELLS.items():
        for s in STRATEGIES:
            paper = f"{PAPER_TABLE1[cell][s]:.2f} %"
            what = f"{label}, {TITLE[s]}{suffix}"
            if (cell, s) not in counts:
                rows.append([what, paper + f" ± {PAPER_TABLE1_SD[cell][s]:.2f} %", NOT_RUN,
                             f"`{command}`", "—", "—"])
                continue
            k, n = counts[cell, s]
            lo, hi = wilson(k, n)
            sd = math.sqrt(k / n * (1 - k / n) * n / (n - 1)) if n > 1 else math.nan
            rows.append([what, paper + f" ± {PAPER_TABLE1_SD[cell][s]:.2f} % (SD over trials)",
                         f"{_pct(k / n)} ± {_pct(sd)} (SD over trials) {_interval_pct(lo, hi)} "
                         f"(n = {n})",
                         conditions, "— (a level, not a comparison: the data sets differ)",
                         "—"])
    effects: dict[str, tuple[float, float, float, int, int]] = {}
    paper_da = {s: PAPER_TABLE1["da025"][s] - PAPER_TABLE1["noda"][s] for s in STRATEGIES}

    def effect_row(what: str, paper: str, names: tuple[str, ...], claim: str,
                   cells: tuple[str, str] = ("da025", "noda"), missing: str = "—") -> None:
        """Cell ``cells[0]`` minus cell ``cells[1]``, the strategies ``names`` pooled;
        ``claim`` "up" (the paper: an effect, ``cells[0]`` higher) or "none"."""
        what += suffix
        have = all((c, s) in counts for c in cells for s in names)
        if not have:
            rows.append([what, paper, NOT_RUN, f"`{command}`", missing, "—"])
            return
        # the trials both cells ran, strategy by strategy: trial t is the same layout and
        # seeds in every cell, so a cell that has run more of its trials weighs no more
        common = {s: sorted(outcome[cells[0], s].keys() & outcome[cells[1], s].keys())
                  for s in names}
        k1 = sum(outcome[cells[0], s][t] for s in names for t in common[s])
        k2 = sum(outcome[cells[1], s][t] for s in names for t in common[s])
        n1 = n2 = sum(len(common[s]) for s in names)
        d, lo, hi = newcombe(k1, n1, k2, n2)
        effects[what] = (d, lo, hi, n1, n2)
        mde = mde_proportions(k2 / n2, n2, n1)
        if claim == "up":
            verdict = _verdict_greater(lo, hi)
        else:
            largest = max(abs(PAPER_TABLE1[cells[0]][s] - PAPER_TABLE1[cells[1]][s])
                          for s in names) / 100
            verdict = _verdict_no_effect(lo, hi, [k1 / n1, k2 / n2], mde, largest)
        rows.append([what, paper, f"{_pts(d)} points [{_pts(lo)}, {_pts(hi)}] "
                     f"(n = {n1} vs {n2}; levels {_pct(k1 / n1)} and {_pct(k2 / n2)})",
                     conditions, verdict, _mde_pts(mde)])

    for s in ("variance", "entropy", "random"):
        effect_row(f"DA effect, {TITLE[s]}", f"{paper_da[s]:+.2f} points", (s,), "up")
    effect_row("DA effect, the three active strategies pooled",
               f"{sum(paper_da[s] for s in ('variance', 'entropy', 'random')) / 3:+.2f} points "
               "(mean; \"about 20 %\")", ("variance", "entropy", "random"), "up")
    effect_row("DA effect, YOTO", f"{paper_da['yoto']:+.2f} points (none: \"for all methods "
               "except YOTO\")", ("yoto",), "none")
    # The paper on DR: "the smaller DR results in a higher average accuracy, though the
    # improvement is minor in the range DR <= 0.25". So DR=0.15 and DR=0.05 against DR=0.25
    # are "minor" (claim: no effect), DR=0.25 against DR=0.5 and the trend's two ends
    # (DR=0.05 against DR=0.5) are the trend (claim: the smaller DR higher); the three
    # active strategies pooled.
    active = ("variance", "entropy", "random")
    not_run = "not testable here (the DR cells were not run)"

    def paper_gap(a: str, b: str) -> str:
        gaps = [PAPER_TABLE1[a][s] - PAPER_TABLE1[b][s] for s in active]
        each = "; ".join(f"{TITLE[s]} {g:+.2f}" for s, g in zip(active, gaps, strict=True))
        return f"{each} points (mean {sum(gaps) / len(gaps):+.2f})"

    effect_row("DR trend, DR=0.25 above DR=0.5, the three active strategies pooled",
               paper_gap("da025", "dr05") + "; \"the smaller DR results in a higher average "
               "accuracy\"", active, "up", cells=("da025", "dr05"), missing=not_run)
    for cell, label in {"dr015": "DR=0.15", "dr005": "DR=0.05"}.items():
        effect_row(f"DR effect, {label} vs DR=0.25, the three active strategies pooled",
                   paper_gap(cell, "da025") + "; \"minor in the range DR ≤ 0.25\"", active,
                   "none", cells=(cell, "da025"), missing=not_run)
    effect_row("DR trend, DR=0.05 above DR=0.5, the three active strategies pooled",
               paper_gap("dr005", "dr05") + "; \"the smaller DR results in a higher average "
               "accuracy\"", active, "up", cells=("dr005", "dr05"), missing=not_run)
    return counts, effects


def _entropy_rows(page: Page, data: dict, counts: dict) -> None:
    rows = page.group(
        "Fig. 4: the strategies over 20 rounds (the paper's `fig:active_perf`)",
        "From the DA, DR=0.25 cell of the Table I sweep (its rounds records): the paper's Fig. 4 "
        "is on its own fabrics with every layer of Inception-S trained; here the synthetic "
        "fabrics and the fast default model. The entropy's speed is each trial's mean entropy "
        "over rounds 1–20 (lower after the same round-0 start = faster), compared with Welch's "
        "interval; `tart analyze` shows the whole curve (section \"Entropy over rounds\").")
    cond = SWEEP_CONDITIONS
    if ("da025", "variance") in counts:
        ks = {s: counts["da025", s] for s in STRATEGIES if ("da025", s) in counts}
        best = max(ks, key=lambda s: ks[s][0] / ks[s][1])
        for other in ("entropy", "random"):
            if other not in ks:
                continue
            d, lo, hi = newcombe(ks["variance"][0], ks["variance"][1], ks[other][0],
                                 ks[other][1])
            mde = mde_proportions(ks[other][0] / ks[other][1], ks[other][1], ks["variance"][1])
            rows.append([f"Variance's accuracy above {TITLE[other]}'s at round 20",
                         "Variance highest, \"closely followed\" (no figure)",
                         f"{_pts(d)} points [{_pts(lo)}, {_pts(hi)}] (n = {ks['variance'][1]} "
                         f"vs {ks[other][1]}; highest here: {TITLE[best]})", cond,
                         _verdict_greater(lo, hi), _mde_pts(mde)])
        if "yoto" in ks:
            k, n = ks["yoto"]
            lo, hi = wilson(k, n)
            rows.append(["YOTO's accuracy", "\"only 80 % on average\"",
                         f"{_pct(k / n)} {_interval_pct(lo, hi)} (n = {n})", cond,
                         "— (a level; its own fabrics)", "—"])
    else:
        rows.append(["Accuracy per strategy at round 20", "Variance highest", NOT_RUN,
                     "`tart robot sweep benchmarks/repro-sweep-table1.yaml --out ablation`",
                     "—", "—"])
    areas = data["entropy_trials"] or []
    per: dict[str, list[float]] = {}
    for r in areas:
        if r["configuration"] == "da025":
            per.setdefault(r["strategy"], []).append(float(r["area"]))
    if "variance" not in per:
        rows.append(["Variance lowers the entropy fastest", "yes (no figure)", NOT_RUN,
                     "`tart robot sweep benchmarks/repro-sweep-table1.yaml --out ablation`",
                     "—", "—"])
        return

    def ms(xs: list[float]) -> tuple[float, float, int]:
        n = len(xs)
        m = sum(xs) / n
        s = math.sqrt(sum((x - m) ** 2 for x in xs) / (n - 1)) if n > 1 else math.nan
        return m, s, n

    mv, sv, nv = ms(per["variance"])
    for other in ("entropy", "random"):
        if other not in per:
            continue
        mo, so, no = ms(per[other])
        d, lo, hi = welch(mv, sv, nv, mo, so, no)
        verdict = _verdict_greater(-hi, -lo)  # faster = lower mean entropy
        rows.append([f"Variance lowers the entropy faster than {TITLE[other]}",
                     "yes (\"faster entropy decrease even than Entropy\"; no figure)",
                     f"mean entropy over rounds 1–20: {mv:.3f} vs {mo:.3f} nats, difference "
                     f"{d:+.3f} [{lo:+.3f}, {hi:+.3f}] (n = {nv} vs {no} trials)", cond, verdict,
                     f"{mde_means(sv, nv, so, no):.3f} nats"])


def _matched_rows(page: Page, data: dict, runs: dict) -> None:
    rows = page.group(
        "The human–robot comparison (the paper's `table:experiment_acc`, the suite's "
        "\"Table II\"), Figs. 5–6",
        "The paper's design: 8 fabrics, each the reference four times (32 trials), ten "
        "participants, each strategy matched to every participant trial with that trial's "
        "number of touches. The participants here are simulated (`tart simulate participants`, "
        "drawn at the paper's 66.88 % ± 16.93 %, touches from the behavioural model), so no "
        "human finding can be tested; the robot side can. The unit of the robot rows is the "
        "participant a run was matched to, not the trial: the runs matched to one "
        "participant replay that participant's budgets, and every participant's 32 trials "
        "are the design's 32 layouts, so a layout recurs ten times; the interval is t over "
        "those ten (mean ± t(9) · SD / √10 of the runs' accuracies: a claim about these 32 "
        "layouts, which every run met), and a difference of "
        "strategies is Welch's over them (it ignores that both strategies replayed the same "
        "participants' budgets: with positively correlated runs it errs wide). The "
        "robot-vs-participants comparison is against the paper's human mean (a fixed "
        "number); the suite's mixed model (`tart analyze`, stats_mixed) needs the trial "
        "records, which the results files do not keep.")
    info = runs.get("matched", {})
    n_part = info.get("n_participants", "?")
    cond = (f"synthetic fabrics F01–F08, the human-study design, {n_part} of 10 simulated "
            "participants run; fast default model; budget = each participant trial's touches")
    acc = {r["group"]: r for r in (data["matched"] or [])}
    rows.append(["Participants' accuracy", "66.88 % ± 16.93 % (SD over participants)",
                 (f"{_pct(_f(acc['simulated']['mean_units']), 2)} ± "
                  f"{_pct(_f(acc['simulated']['sd_units']), 2)} (n = "
                  f"{acc['simulated']['n_units']} simulated)") if "simulated" in acc else NOT_RUN,
                 cond, "not testable here (the participants are simulated at this figure)", "—"])
    if "simulated" in acc:
        rows.append(["Participants' touches per trial (the paper's `fig:nb_touches`)",
                     "5–9 (1–5 rounds)", f"{_f(acc['simulated']['mean_touches']):.2f} on average "
                     f"(n = {acc['simulated']['n_trials']} simulated trials)", cond,
                     "not testable here (the behavioural model draws them)", "—"])
    if not acc:
        for s in STRATEGIES:
            rows.append([f"{TITLE[s]}, matched", f"{PAPER_TABLE2[s][0]:.2f} %", NOT_RUN,
                         f"`{FULL_MATCHED}`", "—", "—"])
        return
    for s in STRATEGIES:
        paper = f"{PAPER_TABLE2[s][0]:.2f} % ± {PAPER_TABLE2[s][1]:.2f} %"
        if s not in acc:
            rows.append([f"{TITLE[s]}, matched", paper, NOT_RUN, f"`{FULL_MATCHED}`", "—", "—"])
            continue
        r = acc[s]
        n = int(r["n_trials"])
        units, mean, sd = int(r["n_units"]), _f(r["mean_units"]), _f(r["sd_units"])
        lo, hi = t_ci(mean, sd, units)
        verdict = ("reproduced (above the paper's 66.88 %)" if lo > 0.6688 else
                   "reversed (below the paper's 66.88 %)" if hi < 0.6688 else
                   "not shown at this n (the interval includes 66.88 %)")
        mde = (Z_ALPHA + Z_POWER) * sd / math.sqrt(units)  # one mean against a fixed 66.88 %
        rows.append([f"{TITLE[s]} matched, above the participants", paper,
                     f"{_pct(mean, 2)} ± {_pct(sd, 2)} over {units} participants "
                     f"{_interval_pct(lo, hi)} (t over participants; n = {units} "
                     f"participants, {n} trials, {_f(r['mean_touches']):.2f} touches a trial)",
                     cond, verdict, _mde_pts(mde) + " above 66.88 %"])
    active = [s for s in ("variance", "entropy", "random") if s in acc]
    if len(active) == 3:
        pairs = [(a, b) for i, a in enumerate(active) for b in active[i + 1:]]
        unit = {g: (_f(acc[g]["mean_units"]), _f(acc[g]["sd_units"]), int(acc[g]["n_units"]))
                for g in active}
        worst = max(pairs, key=lambda p: abs(unit[p[0]][0] - unit[p[1]][0]))
        a, b = worst
        d, lo, hi = welch(*unit[a], *unit[b])
        mde = mde_means(unit[a][1], unit[a][2], unit[b][1], unit[b][2])
        rows.append(["The strategy plays a minor role (Variance ≈ Entropy ≈ Random)",
                     "90.00 / 88.13 / 89.38 % (largest gap 1.87 points)",
                     f"largest gap {TITLE[a]} − {TITLE[b]}: {_pts(d)} points "
                     f"[{_pts(lo)}, {_pts(hi)}] (Welch over participants; n = "
                     f"{unit[a][2]} vs {unit[b][2]} participants)", cond,
                     _verdict_no_effect(lo, hi, [unit[a][0], unit[b][0]], mde, 0.0187,
                                        ceiling=None), _mde_pts(mde)])
    js = data["js"] or []
    ss = {(r["row"], r["col"]): r for r in js if r["kind"] == "strategy-strategy"}
    for (a, b), paper in PAPER_JS.items():
        r = ss.get((a, b)) or ss.get((b, a))
        if r is None:
            rows.append([f"JS distance {TITLE[a]}–{TITLE[b]}", f"{paper:.2f}", NOT_RUN,
                         f"`{FULL_MATCHED}`", "—", "—"])
            continue
        m, s, n = _f(r["mean"]), _f(r["sd"]), int(r["n_pairs"])
        lo, hi = t_ci(m, s, n)
        rows.append([f"JS distance {TITLE[a]}–{TITLE[b]} (Fig. 5)",
                     f"{paper:.2f} (range 0.12–0.16)",
                     f"{m:.3f} [{lo:.3f}, {hi:.3f}] (n = {n} trial pairs)", cond,
                     "— (a level: the paper's conclusion is the order below)",
                     f"{mde_means(s, n, s, n):.3f} between two such distances"])
    er = ss.get(("entropy", "random")) or ss.get(("random", "entropy"))
    ve = ss.get(("variance", "entropy")) or ss.get(("entropy", "variance"))
    if er is not None and ve is not None:
        n_er, n_ve = int(er["n_pairs"]), int(ve["n_pairs"])
        d, lo, hi = welch(_f(ve["mean"]), _f(ve["sd"]), int(ve["n_pairs"]),
                          _f(er["mean"]), _f(er["sd"]), int(er["n_pairs"]))
        rows.append(["Entropy nearer Random than Variance (Fig. 5)", "0.12 < 0.14",
                     f"JS(V, E) − JS(E, R) = {d:+.3f} [{lo:+.3f}, {hi:+.3f}] "
                     f"(n = {n_ve} vs {n_er} trial pairs; Welch's interval, which ignores "
                     f"that both distances come from the same trials)", cond,
                     _verdict_greater(lo, hi),
                     f"{mde_means(_f(ve['sd']), n_ve, _f(er['sd']), n_er):.3f}"])
    ps = [r for r in js if r["kind"] == "participant-strategy"]
    for s, paper in PAPER_JS_PARTICIPANT.items():
        vals = [float(r["mean"]) for r in ps if r["col"] == s]
        if not vals:
            continue
        n = len(vals)
        m = sum(vals) / n
        sd = math.sqrt(sum((v - m) ** 2 for v in vals) / (n - 1)) if n > 1 else math.nan
        lo, hi = t_ci(m, sd, n)
        rows.append([f"JS distance participants–{TITLE[s]} (Fig. 5)", f"{paper:.3f}",
                     f"{m:.3f} [{_g(lo, 3)}, {_g(hi, 3)}] (n = {n} participant(s))", cond,
                     "not testable here (simulated participants' touches)", "—"])
    ip = [float(r["mean"]) for r in js if r["kind"] == "inter-participant"]
    if ip:
        n = len(ip)
        m = sum(ip) / n
        rows.append(["JS distance between participants (Fig. 5)", "around 0.2 and higher",
                     f"{m:.3f} (mean of {n} ordered participant pairs)", cond,
                     "not testable here (simulated participants' touches)", "—"])
    mt = {r["group"]: r for r in (data["most_touched"] or [])}
    for g, paper in PAPER_MOST_TOUCHED.items():
        if g not in mt:
            continue
        r = mt[g]
        n, credit = int(r["n_trials"]), float(r["credit"])
        lo, hi = wilson(credit, n)
        rows.append([f"Most-touched comparison = the chosen one, {TITLE[g]} (Fig. 6)",
                     f"{paper:.2f} %", f"{_pct(credit / n)} {_interval_pct(lo, hi)} (n = {n}; "
                     f"{r['n_tied']} ties, fractional credit)", cond,
                     "not testable here (simulated participants)" if g == "simulated" else
                     "— (a level)", "—"])
    if "variance" in mt and "entropy" in mt:
        v, e = mt["variance"], mt["entropy"]
        mde_vt = mde_proportions(float(e["share"]), int(e["n_trials"]), int(v["n_trials"]))
        d, lo, hi = newcombe(float(v["credit"]), int(v["n_trials"]), float(e["credit"]),
                             int(e["n_trials"]))
        rows.append(["Variance's most-touched = chosen above Entropy's (Fig. 6)",
                     "56.25 % vs 32.5 % (+23.75 points)", f"{_pts(d)} points [{_pts(lo)}, "
                     f"{_pts(hi)}] (n = {v['n_trials']} vs {e['n_trials']})", cond,
                     _verdict_greater(lo, hi), _mde_pts(mde_vt)])


def fig2_runs(record: list[dict[str, str]], patience: int = FIG2_SETTINGS["patience"]
              ) -> dict[str, list[dict]]:
    """Per model, each run's validation curve, where it stopped and whether the plateau
    rule (:func:`robot.training.plateau.plateau_reached`) stopped it; its accuracy at the
    plateau is the mean of its last ``patience`` evaluations (none rose above the best)."""
    from robot.training.plateau import plateau_reached

    curves: dict[tuple[str, int], dict[int, float]] = {}
    for r in record:
        if r["split"] == "val":
            curves.setdefault((r["model"], int(r["run"])), {})[int(r["step"])] = float(
                r["accuracy"])
    out: dict[str, list[dict]] = {}
    for (model, run), curve in sorted(curves.items()):
        steps = sorted(curve)
        values = [curve[t] for t in steps]
        stop = plateau_reached(values, patience)
        out.setdefault(model, []).append({
            "run": run, "steps": steps, "values": values, "last": steps[-1],
            "plateau": stop is not None and stop == len(values) - 1,
            "accuracy": sum(values[-patience:]) / len(values[-patience:])})
    return out


def _learning_curves(runs: dict[str, list[dict]], every: int = 100) -> str:
    """The validation curves, mean ± SD over the runs that reached each step (every
    ``every`` steps and each run's last), as a Markdown table."""
    models = [m for m in ("inception-s", "inception-ri") if m in runs]
    if not models:
        return ""
    steps = sorted({t for m in models for r in runs[m] for t in r["steps"]
                    if t % every == 0} | {r["last"] for m in models for r in runs[m]})
    out = ["Validation accuracy during training (mean ± SD over the runs still training at "
           "that step; a run stops at its plateau):", "",
           "| Step | " + " | ".join(TITLE[m] for m in models) + " |",
           "| --- |" + " --- |" * len(models)]
    for t in steps:
        cells = []
        for m in models:
            vals = [r["values"][r["steps"].index(t)] for r in runs[m] if t in r["steps"]]
            if not vals:
                cells.append("—")
                continue
            mean = sum(vals) / len(vals)
            sd = (math.sqrt(sum((v - mean) ** 2 for v in vals) / (len(vals) - 1))
                  if len(vals) > 1 else math.nan)
            cells.append(f"{_pct(mean)}" + ("" if math.isnan(sd) else f" ± {100 * sd:.1f}")
                         + f" ({len(vals)} run{'s' * (len(vals) != 1)})")
        out.append(f"| {t} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def _classify_rows(page: Page, results: Path) -> None:
    path = results / FILES["classify"]
    record = read_tsv(path) if path.exists() else []
    runs = fig2_runs(record)
    rule = (f"a run stops at the first evaluation that ends {FIG2_SETTINGS['patience']} "
            f"evaluations in a row ({FIG2_SETTINGS['eval_every']} steps apart) none of which "
            "rose above its best so far, at most "
            f"{FIG2_SETTINGS['steps']:,} steps")
    rows = page.group(
        "The supervised experiment (the paper's Fig. 2, `fig:imgclass_perf`) and the models in "
        "the active task (Fig. 3, `fig:active_perf_models`)",
        "The paper: 25 fabrics, 10 training and 20 validation images each, dropout 0, five runs, "
        "\"each model is trained until the validation accuracy converges\"; final validation "
        "accuracy. The suite: 8 synthetic fabrics, 10 training and 20 validation touches each, "
        "every layer trained, five runs a model (benchmarks/results/repro-classify.tsv), each "
        f"trained to its plateau by a stated rule: {rule}. A run's accuracy at its plateau is "
        f"the mean of its last {FIG2_SETTINGS['patience']} evaluations; a run that reaches "
        "the step limit, or has not finished, has none, and a model without runs at their "
        "plateau gets its learning curve instead of a verdict. (The 25-fabric record of "
        "docs/robot-pretraining.md trained a fixed 300 steps and is not used here.) "
        "Inception-PT needs ImageNet weights as a local file, which this machine does not "
        "have. Intervals: t over runs; the runs of one model differ in their initial weights "
        "and batches and share one set of touches (pose seed 0), as the paper's five runs "
        "share one data set, so an interval says how far the figure moves with training, "
        "not with other touches of the fabrics.",
        _learning_curves(runs))
    at_plateau: dict[str, list[float]] = {}
    for model, paper in PAPER_FIG2.items():
        if model not in runs:
            rows.append([f"{model} final validation accuracy", f"{paper:.1f} %", NOT_RUN,
                         f"`{FULL_FIG2}`", "—", "—"])
            continue
        done = [r for r in runs[model] if r["plateau"]]
        at_plateau[model] = [r["accuracy"] for r in done]
        others = [r for r in runs[model] if not r["plateau"]]
        stops = (f"; stopped at steps {min(r['last'] for r in done)}–"
                 f"{max(r['last'] for r in done)}" if done else "")
        left = (f"; {len(others)} run{'s' * (len(others) != 1)} not at a plateau (last "
                f"evaluation at step {', '.join(str(r['last']) for r in others)})"
                if others else "")
        if done:
            vals = at_plateau[model]
            n = len(vals)
            m = sum(vals) / n
            sd = math.sqrt(sum((v - m) ** 2 for v in vals) / (n - 1)) if n > 1 else math.nan
            lo, hi = t_ci(m, sd, n)
            suite = (f"{_pct(m)} " + (_interval_pct(lo, hi) if n > 1 else "[n/a]")
                     + f" (n = {n} run{'s' * (n != 1)} at the plateau{stops}{left})")
        else:
            suite = (f"no run at its plateau (n = 0 of {len(runs[model])}{left}): see the "
                     "learning curve above")
        rows.append([f"{model} final validation accuracy", f"{paper:.1f} % (5 runs)", suite,
                     FIG2_CONDITIONS, "— (a level; other fabrics and input)", "—"])
    ri, sm = at_plateau.get("inception-ri", []), at_plateau.get("inception-s", [])
    if len(ri) >= 2 and len(sm) >= 2:
        mr, ms_ = sum(ri) / len(ri), sum(sm) / len(sm)
        sr = math.sqrt(sum((v - mr) ** 2 for v in ri) / (len(ri) - 1))
        ss_ = math.sqrt(sum((v - ms_) ** 2 for v in sm) / (len(sm) - 1))
        d, lo, hi = welch(mr, sr, len(ri), ms_, ss_, len(sm))
        rows.append(["Inception-RI above Inception-S (supervised)", "94.2 % vs 92.6 % (+1.6)",
                     f"{_pts(d)} points [{_pts(lo)}, {_pts(hi)}] (n = {len(ri)} vs {len(sm)} "
                     "runs at their plateau)", FIG2_CONDITIONS, _verdict_greater(lo, hi),
                     f"{100 * mde_means(sr, len(ri), ss_, len(sm)):.1f} points (normal "
                     f"approximation; with {min(len(ri), len(sm))} runs a t-based one is "
                     "larger)"])
    else:
        short = [TITLE[m] for m, v in (("inception-ri", ri), ("inception-s", sm)) if len(v) < 2]
        rows.append(["Inception-RI above Inception-S (supervised)", "94.2 % vs 92.6 % (+1.6)",
                     f"{NOT_RUN}: {' and '.join(short)} with fewer than 2 runs at their "
                     "plateau; the learning curves above show how far they went",
                     f"`{FIG2_COMMAND}` (resumes a run from its last checkpoint)",
                     "not judged (no plateau to judge from)", "—"])
    rows.append(["Inception-PT learns fastest (supervised)", "yes", NOT_RUN + "; no ImageNet "
                 "weights file here", f"`{FULL_FIG2}`", "not testable here", "—"])
    rows.append(["The three models perform alike in the active task (Fig. 3)",
                 "PT ≈ RI ≈ S (no figure)", NOT_RUN + _models_cost(results),
                 f"`{FULL_MODELS}` (PT needs the weights file)", "not testable here", "—"])


def _models_cost(results: Path) -> str:
    """What the models sweep would cost here, from benchmarks/bench_models_cost.py's file."""
    path = results / FILES["models_cost"]
    if not path.exists():
        return ""
    rows = read_tsv(path)
    per_trial = ", ".join(f"{TITLE.get(r['model'], r['model'])} "
                          f"{float(r['trial_s']) / 60:.0f} min" for r in rows)
    trials = 100 * len(STRATEGIES)
    core_days = sum(float(r["trial_s"]) for r in rows) * trials / 86400
    first = rows[0]
    return (f": one trial to budget 25 (every layer trained, {first['input'].replace('x', '×')}, "
            f"{first['threads']} thread) takes {per_trial} here (extrapolated from measured "
            f"training steps, benchmarks/bench_models_cost.py; load {first['load']}), so 100 "
            f"trials × {len(STRATEGIES)} strategies × {len(rows)} models would take "
            f"{core_days:.0f} core-days")


def _runs_table(runs: dict) -> str:
    if not runs:
        return ""
    out = ["| Records | Command | n | Where and how long |", "| --- | --- | --- | --- |"]
    for r in runs.values():
        out.append(f"| {r['set']} | `{r['command']}` | {r['n']} | {r['where']} |")
    return "\n".join(out)


def _selection_preface(data: dict) -> str:
    """How the hard set was chosen: the rule and every rung's figures, from the selection
    results of benchmarks/select_hard_fabrics.py."""
    rows = data["hard_selection"] or []
    if not rows:
        return ""
    out = ["The rungs of the selection (`" + SELECT_COMMAND + "`, written to "
           "`benchmarks/results/hard-fabrics-selection.tsv`); accuracy of the nearest-centroid "
           "observer on fresh touches (12 a fabric, 2,000 random layouts; ± its SE, a jackknife "
           "over the set's fabrics), chance 25 %:", "",
           "| Rung | Pool (fabrics) | The hardest 8 | Structures | 1 touch a comparison "
           "(learner-free YOTO) | 6 touches a comparison | Chosen |",
           "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        one = f"{_pct(_f(r['shots1']))} ± {100 * _f(r['shots1_se']):.1f}"
        six = f"{_pct(_f(r['shots6']))} ± {100 * _f(r['shots6_se']):.1f}"
        name = ("the default set (F01–F06, F08, F09)" if r["rung"] == "easy"
                else r["rung"])
        out.append(f"| {name} | {r['pool_fabrics']} | {r['fabrics'].replace(',', ' ')} | "
                   f"{r['structures'].replace(',', ', ')} | {one} | {six} | "
                   f"{'**yes**' if r['chosen'] == 'yes' else ''} |")
    chosen = next((r for r in rows if r["chosen"] == "yes"), None)
    easy = next((r for r in rows if r["rung"] == "easy"), None)
    if chosen is not None and easy is not None and chosen["texture_afc"]:
        out += ["", f"With the texture features of `tart robot difficulty` (LBP and Gabor "
                f"energies, no learning) the one-touch 4AFC accuracy is "
                f"{_pct(_f(chosen['texture_afc']))} on the chosen set and "
                f"{_pct(_f(easy['texture_afc']))} on the default one (1-NN over all touches: "
                f"{_pct(_f(chosen['texture_nn']))} and {_pct(_f(easy['texture_nn']))})."]
    return "\n".join(out)


def _levels_side_by_side(data: dict) -> str:
    """Table I's levels, the paper's beside the two fabric sets' (n under each)."""
    easy, _ = _table1_counts(data["table1"] or [])
    hard, _ = _table1_counts(data["table1_hard"] or [])
    if not hard:
        return ""
    out = ["Table I's levels side by side (accuracy at budget 25; n trials a cell):", "",
           "| Cell | Strategy | Paper | Default set (F01–F06, F08, F09) | Hard set (H01–H08) |",
           "| --- | --- | --- | --- | --- |"]

    def level(counts: dict, key: tuple[str, str]) -> str:
        if key not in counts:
            return "not run"
        k, n = counts[key]
        return f"{_pct(k / n)} (n = {n})"

    for cell, label in TABLE1_CELLS.items():
        for st in STRATEGIES:
            out.append(f"| {label} | {TITLE[st]} | {PAPER_TABLE1[cell][st]:.2f} % | "
                       f"{level(easy, (cell, st))} | {level(hard, (cell, st))} |")

    def spread(counts: dict, yoto: bool) -> str:
        got = [k / n for (_, st), (k, n) in counts.items() if (st == "yoto") == yoto]
        return f"{_pct(min(got))}–{_pct(max(got))}" if got else "not run"

    paper = {yoto: [v for cells in PAPER_TABLE1.values() for st, v in cells.items()
                    if (st == "yoto") == yoto] for yoto in (True, False)}
    out += ["", "Where the levels lie: the active strategies (Variance, Entropy, Random) "
            f"{min(paper[False]):.2f}–{max(paper[False]):.2f} % in the paper, "
            f"{spread(easy, False)} on the default set, {spread(hard, False)} on the hard set; "
            f"YOTO {min(paper[True]):.2f}–{max(paper[True]):.2f} %, {spread(easy, True)} and "
            f"{spread(hard, True)}. The hard set's cells have the fewest trials (their "
            "Wilson intervals are in the table below)."]
    return "\n".join(out)


HARD_NOTE = (
    "The same grid on fabrics as hard as the paper's ablation data "
    "(`protocols/robot-sweep-ablation-hard.yaml`, the packaged catalogue `ablation-hard`). "
    "The set was chosen before any of its trials ran, by a rule blind to them "
    "(`benchmarks/select_hard_fabrics.py`, `robot/survey/hard_set.py`): a ladder of pools of "
    "random fabrics (rung p: the first p random fabrics of each of the 9 structures, "
    "`random_catalogue(seed 3)`, a seed no earlier measurement used); on each pool, the "
    "greedy hardest 8 by pairwise 2AFC confusion of the trial learner's own frozen trunk "
    "features (tactile-v1, the mean of 5 rotated copies, on 8 selection touches a fabric); "
    "each rung's set measured on fresh touches by a nearest-centroid observer with one touch "
    "of each comparison and of the reference (the learner-free YOTO) and with six touches of "
    "each comparison (about what Random gives a comparison at budget 25); the rung whose "
    "one-touch accuracy is nearest the paper's YOTO level (the mean of its YOTO column, "
    "48.47 %), among the rungs whose six-touch accuracy lies in the paper's active range "
    "(50.00–86.56 %). The learner is pinned in the protocol (the MC-dropout Inception-S head "
    "on the frozen tactile-v1 trunk), so a new default learner does not move these cells. "
    "Intervals, effects and verdicts as above.")


HARD_TRIALS = 100
"""Trials a cell and strategy of ``robot-sweep-ablation-hard``."""


def _short_of(trials: list[dict[str, str]]) -> str:
    """Where the hard sweep stopped short of its trials: how far it went, how to go on."""
    counts, _ = _table1_counts(trials)
    if not counts:
        return ""
    cells = len(TABLE1_CELLS) * len(STRATEGIES)
    ns = [n for _, n in counts.values()] + [0] * (cells - len(counts))
    if min(ns) >= HARD_TRIALS:
        return ""
    reached = f"{min(ns)}" if min(ns) == max(ns) else f"{min(ns)}–{max(ns)}"
    return (f" **This sweep stopped at {reached} trials a cell and strategy**, short of the "
            f"protocol's {HARD_TRIALS} (the CPU time of this session ran out; "
            f"`{TABLE1_HARD_COMMAND}` resumes it where it stopped): every interval, "
            "smallest detectable difference and verdict below is at that n, and an effect "
            "\"not shown at this n\" is not evidence against the paper.")


def render(results: Path = RESULTS) -> tuple[str, str]:
    """The page and the README paragraph, from the results files alone.

    Returns
    -------
    tuple of str
        ``(page, readme_block)``.
    """
    data = _load(results)
    runs = _runs(data)
    page = Page()
    counts, effects = _table1_rows(page, data)
    if data["table1_hard"] or data["hard_selection"]:
        preface = "\n\n".join(x for x in (_selection_preface(data), _levels_side_by_side(data))
                               if x)
        _, hard_effects = _table1_rows(
            page, data, key="table1_hard", suffix=" (hard set)",
            title="The ablation on the hard fabric set (Table I, "
                  "`table:experiment_acc_newdata`)",
            note=HARD_NOTE + _short_of(data["table1_hard"] or []),
            conditions=HARD_CONDITIONS, command=TABLE1_HARD_COMMAND, preface=preface)
        effects.update(hard_effects)
    _entropy_rows(page, data, counts)
    _matched_rows(page, data, runs)
    _classify_rows(page, results)
    verdicts = [(title, r[0], r[4]) for title, _, rows in page.groups for r in rows]
    yes = [w for _, w, v in verdicts if v.startswith(("yes", "reproduced"))]
    no = [w for _, w, v in verdicts
          if v == "no" or v.startswith(("no (", "reversed", "not reproduced"))]
    unshown = [w for _, w, v in verdicts if v.startswith("not shown")]
    undetected = [w for _, w, v in verdicts if v.startswith("no difference detected")]
    not_run = sorted({title.split(" (")[0] for title, _, rows in page.groups for r in rows
                      if r[2].startswith(NOT_RUN)})
    text = [
        "# The paper reproduced",
        "",
        "<!-- generated by benchmarks/reproduction.py from benchmarks/results/repro-*.tsv and "
        "classify-*.tsv; do not edit: run `PYTHONPATH=. python benchmarks/reproduction.py` -->",
        "",
        "Every quantitative result of \"What Matters for Active Texture Recognition With "
        "Vision-Based Tactile Sensors\" (arXiv:2403.13701; `reference/`), the suite's figure "
        "for it with its 95 % interval and n, the conditions it was measured under, and whether "
        "the paper's conclusion holds here. Nothing was tuned to match the paper.",
        "",
        "Numbering: the suite calls the paper's human-vs-robot table (`table:experiment_acc`, "
        "participants 66.88 % ± 16.93 %) **Table II** and its ablation (`table:experiment_acc_"
        "newdata`, DA/DR, on the Active Clothing Perception data set) **Table I**, although the "
        "paper's source prints them in the other order; the headings below name both.",
        "",
        "\"Smallest detectable difference\": the difference the row's n detects with 80 % power "
        "at two-sided α = 0.05 — for proportions, the normal-approximation two-proportion "
        "formula without continuity correction (Fleiss, Levin & Paik 2003, *Statistical Methods "
        "for Rates and Proportions*, eq. 4.14) from the observed baseline; for means, "
        "(z₀.₉₇₅ + z₀.₈) · √(s²_a/n_a + s²_b/n_b). Differences of proportions carry Newcombe's "
        "hybrid Wilson interval (Newcombe 1998, method 10), means Welch's. \"Not shown at this "
        "n\": the interval includes 0, and a true difference smaller than the detectable one "
        "would usually look like this too.",
        "",
        "## How the records were made",
        "",
        "On the development machine (2 CPU cores shared with other work): every n is stated, "
        "and rows marked \"" + NOT_RUN + "\" give the command that would run them (or "
        "resume them: the sweeps and the supervised runs resume where they stopped).",
        "",
        _runs_table(runs),
        "",
        "## Results",
        "",
        page.markdown(),
        "## Summary",
        "",
        readme_paragraph(yes, no, unshown, not_run, effects, undetected=undetected),
        "",
    ]
    page_text = "\n".join(text)
    return page_text, readme_paragraph(yes, no, unshown, not_run, effects, link=True,
                                       undetected=undetected)


def readme_paragraph(yes: list[str], no: list[str], unshown: list[str], not_run: list[str],
                     effects: dict, link: bool = False,
                     undetected: list[str] | None = None) -> str:
    """One paragraph: what the suite reproduces, what it does not, what it could not test."""
    def join(items: list[str]) -> str:
        return "; ".join(items) if items else "none"

    def da(name: str, where: str) -> str:
        got = effects.get(name)
        if got is None:
            return ""
        return (f" {where}: {_pts(got[0])} points [{_pts(got[1])}, {_pts(got[2])}] "
                f"(n = {got[3]} vs {got[4]} trials).")

    da_text = da("DA effect, the three active strategies pooled", "Data augmentation's gain "
                 "for the active strategies (the paper: about +19 points) on the default "
                 "fabrics")
    da_text += da("DA effect, the three active strategies pooled (hard set)",
                  "On the hard fabric set")
    where = ("[docs/reproduction.md](docs/reproduction.md)" if link else "the table above")
    return (f"On the synthetic fabrics with the fast default model, at the sample sizes of "
            f"{where}: **reproduced** — {join(yes)}. **Not reproduced** — {join(no)}. "
            f"**Not shown at this n** (intervals include no difference) — {join(unshown)}. "
            f"**No difference detected, too coarse or at the ceiling to count as "
            f"reproduced** — {join(undetected or [])}."
            f"{da_text} Not run here for CPU time: {join(not_run)}; the human side is not "
            f"testable with simulated participants.")


def _readme_helpers():
    """benchmarks/readme_figures.py, whose marker helpers write the README's paragraph."""
    from benchmarks import readme_figures

    return readme_figures


def main(argv: list[str] | None = None) -> int:
    """``collect`` records into results, or render (``--check``: compare) the page and README."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command")
    c = sub.add_parser("collect", help="records -> benchmarks/results/repro-*.tsv")
    c.add_argument("--table1", type=Path, help="data folder of the Table I sweep")
    c.add_argument("--table1-hard", type=Path,
                   help="data folder of the Table I sweep on the hard fabric set")
    c.add_argument("--matched", type=Path, help="data folder of the matched design")
    c.add_argument("--classify", type=Path, action="append", default=[], metavar="DIR",
                   help="data folder of tart robot classify runs (repeat for each)")
    c.add_argument("--where", default="", help="how and where the records were made")
    parser.add_argument("--check", action="store_true",
                        help="exit 1 when docs/reproduction.md or the README block is stale")
    args = parser.parse_args(argv)
    if args.command == "collect":
        for folder in (args.table1, args.matched, args.table1_hard, *args.classify):
            if folder is not None and not folder.is_dir():
                print(f"{folder}: no such data folder", file=sys.stderr)
                return 2
        for path in collect(args.table1, args.matched, where=args.where,
                            classify=args.classify, table1_hard=args.table1_hard):
            print(f"wrote {path.relative_to(ROOT)}")
        return 0
    page, block = render()
    helpers = _readme_helpers()
    if args.check:
        stale = []
        if not PAGE.exists() or PAGE.read_text(encoding="utf-8") != page:
            stale.append(str(PAGE.relative_to(ROOT)))
        if helpers.readme_block(README_SECTION) != block.strip("\n"):
            stale.append("README.md (reproduction block)")
        for name in stale:
            print(f"{name}: stale; run PYTHONPATH=. python benchmarks/reproduction.py",
                  file=sys.stderr)
        return 1 if stale else 0
    atomic_write_text(PAGE, page)
    print(f"wrote {PAGE.relative_to(ROOT)}")
    if helpers.rewrite_readme(README_SECTION, block):
        print("rewrote README.md's reproduction block")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
