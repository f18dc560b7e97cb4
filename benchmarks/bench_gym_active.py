"""The explore-and-predict baseline on the ap_gym face against the strategies, on held-out
families at matched budgets.

Run:  PYTHONPATH=. python benchmarks/bench_gym_active.py train [--minutes 20] [--envs 2]
      PYTHONPATH=. python benchmarks/bench_gym_active.py evaluate [--trials 100]
          [--families pile,nonwoven] [--workers 2] [--agents predictive-ppo,variance,...]
      PYTHONPATH=. python benchmarks/bench_gym_active.py table

1. ``train``: :class:`robot.gym.predictive_ppo.PredictivePPO` (APPLE-PPO's recipe at
   APPLE's defaults, an MLP over ``observation="posterior"``) on
   ``tart/ActiveFabricMatch-v0``'s vector version (``--envs`` copies, one process each)
   over ``bench_gym_policy.py``'s training set — 10 synthetic fabrics of the woven, knit
   and mesh structures (``woven, jersey, rib, interlock, leno``, two each, seed 0) —
   at budget 15 (every step's prediction is scored, so the longest episode teaches every
   budget), until ``--minutes`` of wall time. Nothing is tuned: the settings are fixed
   before any held-out trial is played. The agent goes to ``WORK/predictive-ppo.pt``, one
   row per update to ``benchmarks/results/gym-active-training.tsv``.
2. ``evaluate``: on each held-out family (structures the agent never met: pile and
   nonwoven; ``bench_gym_policy.py``'s leave-one-family-out replay sets, 8 fabrics,
   seed 2), every agent plays the same ``--trials`` layouts with ``tart robot run``'s
   seeds (``options={"trial": t}``, run seed 0: the layouts and trials of
   ``bench_gym_policy.py evaluate``) through ap_gym's log wrapper at budget 15: the
   agent with its own predictions, the strategies (:class:`~robot.gym.policies.PosteriorPrediction`)
   predicting the learner's posterior. Step ``k``'s prediction is the answer at ``4 + k``
   touches, so one episode gives every budget 5-15 (a smaller budget is the prefix of a
   larger one, as in ``tart robot run``), and the agents are matched budget by budget.
   One row per family, agent, trial and budget is appended (fsynced) to
   ``benchmarks/results/gym-active-trials.tsv``; a rerun skips finished episodes.
3. ``table``: the markdown tables of ``docs/robot-gym.md`` (between its
   ``bench_gym_active`` markers), rendered from the trials file alone:
   ``benchmarks/lofo_table.py``'s wide table (accuracy, jackknife SE over the family's
   fabrics) and paired tests against Random (exact McNemar pooled; the fabric-unit t
   test), and ap_gym's own metrics (mean loss and correct-label probability).

The learner is ``bench_gym_policy.py``'s (``MODEL``: the ``tactile-v1`` trunk, head
trained, cheaper MC settings); ``tactile-v1`` was pretrained on every family, so
"held out" is the agent's training, not the trunk's. ``WORK`` is ``$TART_GYM_WORK`` or
``.tart-cache/gym-policy`` (the data sets are ``bench_gym_policy.py``'s).
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks._tsv import append_rows, read_rows, write_rows  # noqa: E402
from benchmarks.bench_gym_policy import HELD_OUT, MODEL, WORK, held_out, train_set  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results"
TRIALS = RESULTS / "gym-active-trials.tsv"
TRAINING = RESULTS / "gym-active-training.tsv"
DOC = ROOT / "docs" / "robot-gym.md"
AGENT = "predictive-ppo"
STRATEGIES = ("variance", "entropy", "random")
REPRESENTATION = "tactile-v1"
BUDGET = 15
TABLE_BUDGETS = (5, 9, 15)
FIELDS = ["family", "representation", "strategy", "trial", "budget", "correct",
          "model_correct", "correct_label_prob", "loss", "reference_touches", "reference",
          "comparisons", "seconds"]
"""``correct``: the agent's answer (its prediction's argmax) at that budget;
``model_correct``: the learner's own answer (its posterior's argmax) after the same
touches, which is the strategies' answer, and for the agent separates how it explored
from how it predicted."""
TRAINING_FIELDS = ["update", "timesteps", "seconds", "episodes", "final_accuracy",
                   "mean_reward", "policy_loss", "value_loss", "prediction_loss", "entropy",
                   "load_1min"]
SETTINGS = {"n_steps": 32, "batch_size": 32, "learning_rate": 1e-3}
"""PredictivePPO's settings here: APPLE's defaults but for the data. APPLE trains on
millions of steps; this machine gives the benchmark a few thousand (two shared cores, a
trial step costing ~0.06 s of CPU), so updates come every 64 steps and Adam's rate is
1e-3 (at 3e-4 and 128-step updates the predictor's loss stayed at a uniform guess's
for the first 1,800 steps). Chosen on the training families' log, before any held-out
trial was played."""

MARKERS = ("<!-- bench_gym_active:table:start -->", "<!-- bench_gym_active:table:end -->")


def agent_path() -> Path:
    return WORK / "predictive-ppo.pt"


def env_kwargs(folder: Path, *, trials: int, seed: int) -> dict:
    return {"sensor": {"kind": "replay", "path": str(folder)}, "model": MODEL,
            "layouts": {"random": {"trials": trials}}, "seed": seed, "budget": BUDGET,
            "observation": "posterior"}


# ---------------------------------------------------------------- train

def train(minutes: float, envs: int, seed: int) -> None:
    """PredictivePPO on the training set for ``minutes`` of wall time."""
    import torch

    from robot.gym.active import make_active_vector_env
    from robot.gym.predictive_ppo import PredictivePPO

    torch.set_num_threads(1)
    folder = train_set()
    WORK.mkdir(parents=True, exist_ok=True)
    env = make_active_vector_env(envs, asynchronous=True,
                                 **env_kwargs(folder, trials=500, seed=seed))
    rows: list[dict] = []

    def log(row: dict) -> None:
        rows.append({"update": len(rows) + 1, **{k: row.get(k) for k in TRAINING_FIELDS[1:-1]},
                     "load_1min": round(os.getloadavg()[0], 2)})
        write_rows(TRAINING, TRAINING_FIELDS, rows)
        print(f"update {len(rows)}: {row['timesteps']} steps, {row['seconds']:.0f} s, "
              f"final accuracy {row['final_accuracy']}, load {rows[-1]['load_1min']}",
              flush=True)
        agent.save(agent_path())

    agent = PredictivePPO(seed=seed, **SETTINGS)
    started = time.perf_counter()
    agent.fit(env, total_steps=10**9, seconds=minutes * 60, callback=log)
    env.close()
    agent.save(agent_path())
    print(f"trained {agent.num_timesteps} steps in {time.perf_counter() - started:.0f} s "
          f"-> {agent_path()}", flush=True)


# ---------------------------------------------------------------- evaluate

_ENVS: dict = {}


def _env(family: str, trials: int):
    import ap_gym

    from robot.gym.active import FabricMatchActiveEnv

    if (family, trials) not in _ENVS:
        _ENVS[(family, trials)] = ap_gym.ActiveClassificationLogWrapper(FabricMatchActiveEnv(
            **env_kwargs(held_out(family), trials=trials, seed=0)))
    return _ENVS[(family, trials)]


def _policy(name: str):
    from robot.gym.policies import AgentPolicy, PosteriorPrediction, StrategyPolicy

    if name == AGENT:
        from robot.gym.predictive_ppo import PredictivePPO

        return AgentPolicy(PredictivePPO.load(agent_path()), AGENT)
    return PosteriorPrediction(StrategyPolicy(name))


def play(family: str, name: str, trial: int, trials: int) -> list[dict]:
    """One episode at budget 15: a row per budget 5-15."""
    import torch

    torch.set_num_threads(1)
    env, policy = _env(family, trials), _policy(name)
    started = time.perf_counter()
    obs, info = env.reset(options={"trial": trial})
    policy.reset(info)
    losses, models, done = [], [], False
    while not done:
        models.append(int(info["model_prediction"]))  # the learner's answer now
        obs, _, terminated, truncated, info = env.step(policy.act(obs, info))
        losses.append(float(info["prediction"]["loss"]))
        done = terminated or truncated
    seconds = time.perf_counter() - started
    vector = info["stats"]["vector"]
    layout = env.unwrapped.trial.layout
    touches = [t.platform for t in env.unwrapped.trial.touches]
    return [{"family": family, "representation": REPRESENTATION, "strategy": name,
             "trial": trial, "budget": 4 + k, "correct": int(vector["accuracy"][k - 1]),
             "model_correct": int(models[k - 1] == layout.match_position),
             "correct_label_prob": round(float(vector["correct_label_prob"][k - 1]), 5),
             "loss": round(losses[k - 1], 5),
             "reference_touches": touches[:4 + k].count(0), "reference": layout.reference,
             "comparisons": ",".join(layout.comparisons), "seconds": round(seconds, 2)}
            for k in range(1, len(losses) + 1)]


def evaluate(families: list[str], agents: list[str], trials: int, workers: int) -> None:
    """Every agent on every held-out family's ``trials`` layouts (resumable)."""
    if AGENT in agents and not agent_path().is_file():
        raise SystemExit(f"{agent_path()}: no trained agent (run `train` first)")
    for family in families:
        held_out(family)  # render once, before the workers read it
    done = {(r["family"], r["strategy"], int(r["trial"])) for r in read_rows(TRIALS)}
    jobs = [(f, a, t) for t in range(1, trials + 1) for f in families for a in agents
            if (f, a, t) not in done]
    print(f"{len(jobs)} episodes to play ({len(done)} done)", flush=True)
    started = time.perf_counter()
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(play, f, a, t, trials) for f, a, t in jobs]
        for n, future in enumerate(as_completed(futures), 1):
            rows = future.result()
            append_rows(TRIALS, FIELDS, rows)
            if n % 20 == 0 or n == len(jobs):
                print(f"{n}/{len(jobs)} episodes, {time.perf_counter() - started:.0f} s, "
                      f"load {os.getloadavg()[0]:.1f}", flush=True)


# ---------------------------------------------------------------- table

def read_trials(path: Path = TRIALS):
    import pandas as pd

    if not path.is_file():
        raise SystemExit(f"{path}: no such file (run `evaluate` first)")
    return pd.read_csv(path, sep="\t").drop_duplicates(
        ["family", "strategy", "trial", "budget"], keep="first")


EXPLORED = f"{AGENT} touches"
"""The agent's touches with the learner's answer (``model_correct``): how it explored,
apart from how it predicted."""


def _shown(trials):
    """The table's agents: the strategies' budget-5 rows once, as YOTO's (at 5 touches no
    strategy has chosen yet: their answers are one), and the agent twice, with its own
    answers and with the learner's answer on its touches (:data:`EXPLORED`)."""
    import pandas as pd

    strategies = trials["strategy"] != AGENT
    five = trials[strategies & (trials["budget"] == 5)].drop_duplicates(
        ["family", "trial"]).assign(strategy="yoto")
    explored = trials[~strategies & (trials["budget"] > 5)].assign(
        strategy=EXPLORED, correct=lambda t: t["model_correct"])
    return pd.concat([trials[~strategies | (trials["budget"] > 5)], five, explored],
                     ignore_index=True)


def training_summary(path: Path = TRAINING) -> str:
    """One sentence on the training run, from its log."""
    rows = read_rows(path)
    if not rows:
        raise SystemExit(f"{path}: no training log (run `train` first)")
    last = rows[-10:]
    accuracy = np.mean([float(r["final_accuracy"]) for r in last])
    loss = np.mean([float(r["prediction_loss"]) for r in last])
    loads = [float(r["load_1min"]) for r in rows]
    return (f"Training: {int(rows[-1]['timesteps']):,} steps "
            f"({sum(int(r['episodes']) for r in rows):,} episodes ended) in "
            f"{float(rows[-1]['seconds']):,.0f} s of wall time, {len(rows)} updates, this "
            f"machine's load average {min(loads):.0f}–{max(loads):.0f} on 2 cores; over the "
            f"last 10 updates the answer at 15 touches was right {accuracy:.2f} of the time "
            f"on the training families, at a prediction loss of {loss:.2f} (a uniform "
            "guess: 1).")


def render(path: Path = TRIALS, training: Path = TRAINING) -> str:
    """The markdown block of docs/robot-gym.md, from the results files alone."""
    from benchmarks.lofo_table import FAMILY_ORDER, cells, paired_tests

    trials = read_trials(path)
    shown = _shown(trials[trials["budget"].isin(TABLE_BUDGETS)])
    summary = cells(shown).set_index(["family", "strategy", "budget"])
    families = [f for f in FAMILY_ORDER if f in set(shown["family"])]
    order = ["yoto", AGENT, EXPLORED, *STRATEGIES]
    rows = sorted({(s, b) for s, b in zip(shown["strategy"], shown["budget"], strict=True)},
                  key=lambda c: (c[1], order.index(c[0]) if c[0] in order else 99, c[0]))
    lines = [training_summary(training), "",
             "| agent | budget | " + " | ".join(families) + " | mean of families (SE) |",
             "| --- | --- |" + " --- |" * (len(families) + 1)]
    for strategy, budget in rows:
        accuracies, row = [], []
        for family in families:
            c = summary.loc[(family, strategy, budget)]
            accuracies.append(c["accuracy"])
            row.append(f"{c['accuracy']:.2f} ({c['se']:.2f})")
        mean = np.mean(accuracies)
        se = np.std(accuracies, ddof=1) / np.sqrt(len(accuracies)) if len(accuracies) > 1 \
            else np.nan
        lines.append(f"| {strategy} | {budget} | " + " | ".join(row)
                     + f" | {mean:.2f} ({se:.2f}) |")
    counts = ", ".join(map(str, sorted(summary["trials"].unique())))
    lines += ["", f"Layouts per cell: {counts}; in brackets the jackknife SE over the "
              "family's 8 fabrics (the mean's: over the families)."]
    tests = paired_tests(shown[shown["budget"] > 5], cells(shown), "random")
    lines += ["", "| budget | agent | layouts | accuracy | random | difference (SE) | df | "
              "p (fabrics) | p Holm | wins / losses | p McNemar |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for t in tests.sort_values(["budget", "strategy"]).itertuples():
        lines.append(f"| {t.budget} | {t.strategy} | {t.layouts} | {t.accuracy:.3f} | "
                     f"{t.accuracy_against:.3f} | {t.difference:+.3f} ({t.se:.3f}) | "
                     f"{t.df:.1f} | {t.p_fabrics:.3g} | {t.p_fabrics_holm:.3g} | "
                     f"{t.wins} / {t.losses} | {t.p_mcnemar:.3g} |")
    lines += ["", "| agent | mean loss, budgets 5–15 | correct-label probability @9 | "
              "@15 | reference touches @15 |", "| --- | --- | --- | --- | --- |"]
    agents = [a for a in [AGENT, *STRATEGIES] if a in set(trials["strategy"])]
    for agent in agents:
        g = trials[trials["strategy"] == agent]
        prob = g.groupby("budget")["correct_label_prob"].mean()
        ref = g[g["budget"] == BUDGET]["reference_touches"].mean()
        lines.append(f"| {agent} | {g['loss'].mean():.3f} | {prob.get(9, np.nan):.3f} | "
                     f"{prob.get(BUDGET, np.nan):.3f} | {ref:.2f} |")
    return "\n".join(lines)


def rewrite_doc(block: str, doc: Path = DOC) -> None:
    from protocols import atomic_write_text

    text = doc.read_text(encoding="utf-8")
    start, end = MARKERS
    pattern = re.compile(re.escape(start) + r".*?" + re.escape(end), re.DOTALL)
    if not pattern.search(text):
        raise SystemExit(f"{doc}: no {start} ... {end} markers")
    atomic_write_text(doc, pattern.sub(lambda _: f"{start}\n{block}\n{end}", text))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("phase", choices=["train", "evaluate", "table"])
    parser.add_argument("--minutes", type=float, default=20.0)
    parser.add_argument("--envs", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--families", default=",".join(HELD_OUT))
    parser.add_argument("--agents", default=",".join([AGENT, *STRATEGIES]))
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    if args.phase == "train":
        train(args.minutes, args.envs, args.seed)
    elif args.phase == "evaluate":
        evaluate(args.families.split(","), args.agents.split(","), args.trials, args.workers)
    else:
        block = render()
        rewrite_doc(block)
        print(block)


if __name__ == "__main__":
    main()
