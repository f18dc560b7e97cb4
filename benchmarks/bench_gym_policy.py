"""A learned exploration policy (PPO on the Gymnasium environment) against the strategies.

Run:  PYTHONPATH=. python benchmarks/bench_gym_policy.py train [--minutes 12]
      PYTHONPATH=. python benchmarks/bench_gym_policy.py evaluate [--trials 100]
          [--families pile,nonwoven] [--workers 2]
      PYTHONPATH=. python benchmarks/bench_gym_policy.py table
      PYTHONPATH=. python benchmarks/bench_gym_policy.py js [--participants 3]

1. ``train``: a replay data set of 10 synthetic fabrics of the woven, knit and mesh
   structures (``woven, jersey, rib, interlock, leno``, two each, seed 0, 24 touches each)
   is rendered once; PPO (``MultiInputPolicy``, two 64-unit layers) trains on
   ``tart/FabricMatch-v0`` over it with ``observation="posterior"``, ``answers=False``
   (a strategy's setting: it only chooses touches), budgets drawn from 6-15, and the
   potential-based shaping of the match posterior, until ``--minutes`` of wall time;
   the model is saved to ``WORK/policy-ppo.zip`` (and the training log
   ``benchmarks/results/gym-policy-training.tsv``).
2. ``evaluate``: for each held-out family (the policy never saw its structures: pile and
   nonwoven), the leave-one-family-out replay set of ``bench_lofo_active.py`` (8 fabrics,
   seed 2, 24 touches) is played by ``tart robot run`` (``robot.execution.driver.run_protocol``)
   with ``strategies: [policy, variance, random, yoto]`` at budgets 9 and 15 on the
   same ``--trials`` random layouts (paired: every strategy meets the same trial seeds).
   Records go to ``WORK/eval-<family>/derivatives/tart-robot/``, resumable (a rerun skips
   finished trials);
   ``WORK`` is ``$TART_GYM_WORK`` or ``.tart-cache/gym-policy``.
3. ``table``: accuracy per family, strategy and budget from those records
   (``benchmarks/results/gym-policy-accuracy.tsv``), with n per cell and the paired
   difference to Variance (McNemar exact p).

The learner in both phases is the suite's fast default (``tactile-v1`` trunk, head
trained) with cheaper MC settings (``MODEL`` below) so that training and 100 paired
layouts fit in the time this machine had; strategies and policy share them.
"""

from __future__ import annotations

import argparse
import csv
import os
import time
from pathlib import Path

WORK = Path(os.environ.get("TART_GYM_WORK", ".tart-cache/gym-policy"))
RESULTS = Path("benchmarks/results")
MODEL = {"weights": "tactile-v1", "mc_samples": 20, "rotations": 5, "reference_copies": 5,
         "epochs_initial": 10, "epochs_per_round": 5}
TRAIN_STRUCTURES = ("woven", "jersey", "rib", "interlock", "leno")
HELD_OUT = ("pile", "nonwoven")


def train_set() -> Path:
    """The training fabrics' replay data set (rendered once)."""
    from robot.fabrics.sampler import random_catalogue
    from robot.sensors.replay_export import write_synthetic_dataset

    folder = WORK / "train-set"
    if not folder.exists():
        catalogue = random_catalogue(list(TRAIN_STRUCTURES), 2, 0)
        write_synthetic_dataset(catalogue, folder, touches_per_fabric=24, seed=0)
    return folder


def held_out(family: str) -> Path:
    """The leave-one-family-out replay set of ``family`` (bench_lofo_active's, seed 2)."""
    from benchmarks.bench_lofo_active import held_out_set

    return held_out_set(WORK, family, 8, 24, 2)


def make_env(folder: Path, seed: int):
    """The training environment over ``folder`` (a replay data set)."""
    import gymnasium

    import robot.gym  # noqa: F401 - registers tart/FabricMatch-v0

    return gymnasium.make("tart/FabricMatch-v0", sensor={"kind": "replay", "path": str(folder)},
                          model=MODEL, layouts={"random": {"trials": 500}}, seed=seed,
                          budget=(6, 15), observation="posterior", answers=False, shaped=True)


def train(minutes: float, seed: int) -> None:
    """PPO on the training set until ``minutes`` of wall time; saves the model."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    folder = train_set()
    WORK.mkdir(parents=True, exist_ok=True)
    log = RESULTS / "gym-policy-training.tsv"
    env = DummyVecEnv([lambda: Monitor(make_env(folder, seed))])
    model = PPO("MultiInputPolicy", env, n_steps=128, batch_size=64, n_epochs=10,
                gamma=1.0, gae_lambda=0.95, ent_coef=0.01, learning_rate=3e-4,
                policy_kwargs={"net_arch": [64, 64]}, seed=seed, device="cpu", verbose=0)
    model.set_logger(Logger(folder=None, output_formats=[]))  # no SB3-<date> folder in /tmp
    started = time.perf_counter()
    rows: list[dict] = []

    class Stop(BaseCallback):
        def _on_step(self) -> bool:
            for info in self.locals.get("infos", []):
                if "episode" in info:
                    rows.append({"seconds": round(time.perf_counter() - started, 1),
                                 "timesteps": self.num_timesteps,
                                 "return": round(float(info["episode"]["r"]), 4),
                                 "length": int(info["episode"]["l"]),
                                 "correct": int(info.get("correct", 0))})
            return time.perf_counter() - started < minutes * 60

        def _on_rollout_end(self) -> None:
            model.save(WORK / "policy-ppo.zip")
            with log.open("w", newline="", encoding="utf-8") as f:
                writer = csv.DictWriter(f, list(rows[0]) if rows else ["seconds"],
                                        delimiter="\t")
                writer.writeheader()
                writer.writerows(rows)

    model.learn(total_timesteps=10**7, callback=Stop())
    model.save(WORK / "policy-ppo.zip")
    with log.open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, list(rows[0]), delimiter="\t")
        writer.writeheader()
        writer.writerows(rows)
    elapsed = time.perf_counter() - started
    (WORK / "training.txt").write_text(
        f"seconds\t{elapsed:.0f}\ntimesteps\t{model.num_timesteps}\nepisodes\t{len(rows)}\n",
        encoding="utf-8")
    print(f"trained {model.num_timesteps} steps, {len(rows)} episodes in {elapsed:.0f} s",
          flush=True)


def evaluate(families: list[str], trials: int, workers: int,
             strategies: list[str]) -> None:
    """Play every held-out family with the policy and the strategies via run_protocol.

    The strategies share the trial seeds whatever the list, so the baselines may run
    before the policy is trained (a later run with the policy skips their finished trials).
    """
    import yaml

    from robot.execution.driver import run_protocol

    policy = (WORK / "policy-ppo.zip").resolve()
    for family in families:
        folder = held_out(family).resolve()
        protocol = WORK / f"eval-{family}.yaml"
        protocol.write_text(yaml.safe_dump({
            "kind": "robot-run", "name": f"gym-policy-{family}", "seed": 0,
            "layouts": {"random": {"trials": trials}},
            "strategies": [{"name": "policy", "path": str(policy)} if name == "policy"
                           else name for name in strategies],
            "budgets": [9, 15], "sensor": {"kind": "replay", "path": str(folder)},
            "model": MODEL}, sort_keys=False), encoding="utf-8")
        started = time.perf_counter()
        run_protocol(protocol, WORK / f"eval-{family}", progress=False, workers=workers)
        print(f"{family}: {trials} layouts in {time.perf_counter() - started:.0f} s", flush=True)


def table(families: list[str]) -> None:
    """Accuracy per family, strategy and budget (n per cell), paired against Variance."""
    import pandas as pd
    from scipy.stats import binomtest

    from protocols import TRIALS, find_records, read_table

    rows = []
    for family in families:
        paths = find_records(WORK / f"eval-{family}")["trials"]
        if not paths:
            continue
        frame = pd.concat([read_table(p, TRIALS) for p in paths], ignore_index=True)
        for (strategy, budget), cell in frame.groupby(["strategy", "n_touches"]):
            variance = frame[(frame.strategy == "variance") & (frame.n_touches == budget)]
            paired = cell.merge(variance, on="trial", suffixes=("", "_v"))
            b = int(((paired.correct == 1) & (paired.correct_v == 0)).sum())
            c = int(((paired.correct == 0) & (paired.correct_v == 1)).sum())
            p = binomtest(b, b + c).pvalue if b + c and strategy != "variance" else float("nan")
            rows.append({"family": family, "strategy": strategy, "budget": int(budget),
                         "n": len(cell), "accuracy": round(float(cell.correct.mean()), 3),
                         "vs_variance": round(float(paired.correct.mean()
                                                    - paired.correct_v.mean()), 3)
                         if len(paired) else float("nan"),
                         "paired_n": len(paired), "mcnemar_p": round(p, 3)})
    out = RESULTS / "gym-policy-accuracy.tsv"
    pd.DataFrame(rows).to_csv(out, sep="\t", index=False, na_rep="n/a")
    print(pd.DataFrame(rows).to_string(index=False))


def js(participants: int, trials: int, workers: int) -> None:
    """JS distance of the policy and the strategies to simulated participants.

    ``tart demo``'s recipe, smaller: a design on its 8 synthetic fabrics, ``participants``
    simulated participants (their first ``trials`` trials), every strategy matched to
    them (``tart robot run --matched-to``, the synthetic sensor, ``MODEL``), and
    ``tart analyze``'s dwell tables; the participant x strategy table is copied to
    ``benchmarks/results/gym-policy-js.csv``.
    """
    import shutil
    import subprocess
    import sys

    import yaml

    from robot.execution.driver import run_protocol
    from study.design_files import write_study_design
    from study.simulate import SimulationModel, simulate_participants
    from tart.pipeline import DEMO_FABRICS

    root = WORK / "js"
    write_study_design(fabrics=DEMO_FABRICS, participants=participants, seed=0,
                       out=root / "design", force=True, title="gym policy JS")
    if not (root / "data").exists():
        simulate_participants(root / "design", participants, 0, root / "data",
                              SimulationModel(), trials=trials)
    protocol = root / "robot-js.yaml"
    protocol.write_text(yaml.safe_dump({
        "kind": "robot-run", "name": "gym-policy-js", "seed": 0,
        "layouts": {"design": "design/task-fabric4afc_canonical_design.tsv"},
        "strategies": [{"name": "policy", "path": str((WORK / "policy-ppo.zip").resolve())},
                       "variance", "random", "yoto"],
        "model": MODEL}, sort_keys=False), encoding="utf-8")
    started = time.perf_counter()
    run_protocol(protocol, root / "data", matched_to=root / "data", progress=False,
                 workers=workers)
    print(f"matched runs in {time.perf_counter() - started:.0f} s", flush=True)
    subprocess.run([sys.executable, "-m", "tart", "analyze", str(root / "data"), "--out",
                    str(root / "report")], check=True)
    tables = sorted((root / "report").rglob("js_*strategy*"))
    print("\n".join(str(t) for t in tables))
    for table in tables:
        if "simulated" in table.name and table.suffix in (".csv", ".tsv"):
            shutil.copy(table, RESULTS / f"gym-policy-js{table.suffix}")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("phase", choices=["train", "evaluate", "table", "js"])
    parser.add_argument("--participants", type=int, default=3)
    parser.add_argument("--participant-trials", type=int, default=8)
    parser.add_argument("--minutes", type=float, default=12.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--families", default=",".join(HELD_OUT))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--strategies", default="policy,variance,random,yoto")
    args = parser.parse_args()
    families = args.families.split(",")
    if args.phase == "train":
        train(args.minutes, args.seed)
    elif args.phase == "evaluate":
        evaluate(families, args.trials, args.workers, args.strategies.split(","))
    elif args.phase == "js":
        js(args.participants, args.participant_trials, args.workers)
    else:
        table(families)


if __name__ == "__main__":
    main()
