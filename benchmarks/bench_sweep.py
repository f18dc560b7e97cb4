"""Sweeps on Ray against the same cells run one after another, Ray's overhead, two nodes, kills.

Run:  PYTHONPATH=. python benchmarks/bench_sweep.py [--trials 3] [--budget 9] [--workers 2]

Workload: the shipped ablation sweep (``robot-sweep-ablation``: 5 cells x 4
strategies) on the synthetic fabrics, reduced with ``--set`` to ``--trials``
random layouts, one repetition and budget ``--budget`` (YOTO: 5), fast default
model. In one run it measures and prints:

1. *sequential*: each cell run on its own with ``tart robot run``'s code
   (:func:`robot.execution.driver.run_protocol`), one after another, in this process;
2. *sweep on local Ray* with ``--workers`` CPUs: wall time (Ray start and stop
   included) and the ratio to (1); the records are compared with (1) (timing
   columns and the command line aside);
3. Ray's per-task overhead: the round trip of a no-op task (one at a time, and
   200 at once), and (sweep wall x CPUs - summed task wall) / tasks;
4. a two-node cluster on loopback (``ray start --head`` + ``ray start
   --address``, 1 CPU each): trials per node, wall time, records compared;
5. a worker SIGKILLed mid-trial, and the driver SIGKILLed after 10 committed
   trials then rerun: completion, duplicates, records compared.

The touch cache (a private folder) is warmed by a first in-process pass so
every timed run reads the same cached touches. Clusters this script starts are
ended by process id / process group, never with ``ray stop``.
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import uuid
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from robot.execution.driver import run_protocol  # noqa: E402
from robot.execution.sweep import load_sweep, run_sweep  # noqa: E402
from tests.robot.sweep_helpers import (  # noqa: E402
    TAG,
    end_tagged,
    process_title,
    record_files,
    tagged_pids,
    trial_keys,
)


def uptime() -> str:
    return Path("/proc/loadavg").read_text().split(" ", 3)[:3].__str__()


def timed(fn, *args, **kwargs):
    started = time.perf_counter()
    value = fn(*args, **kwargs)
    return value, time.perf_counter() - started


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def noop() -> int:
    return os.getpid()


def ray_overhead(cpus: int) -> dict[str, float]:
    import ray

    _, start_s = timed(ray.init, address="local", num_cpus=cpus, include_dashboard=False,
                       log_to_driver=False, configure_logging=False)
    try:
        task = ray.remote(noop).options(num_cpus=1)
        ray.get([task.remote() for _ in range(cpus * 2)])  # workers up
        trips = []
        for _ in range(100):
            started = time.perf_counter()
            ray.get(task.remote())
            trips.append(time.perf_counter() - started)
        _, batch_s = timed(lambda: ray.get([task.remote() for _ in range(200)]))
    finally:
        ray.shutdown()
    return {"start_s": start_s, "round_trip_ms": 1000 * statistics.median(trips),
            "batch_ms_per_task": 1000 * batch_s / 200}


def two_nodes(env: dict[str, str], work: Path) -> tuple[str, list[subprocess.Popen], int]:
    import ray

    port = free_port()
    ray_cli = str(Path(sys.executable).parent / "ray")
    common = ["--num-cpus=1", "--node-ip-address=127.0.0.1", "--block"]
    procs = [subprocess.Popen([ray_cli, "start", "--head", f"--port={port}",
                               "--include-dashboard=false", *common], env=env,
                              stdout=(work / "head.log").open("w"), stderr=subprocess.STDOUT,
                              start_new_session=True)]
    address = f"127.0.0.1:{port}"
    while subprocess.run([ray_cli, "status", f"--address={address}"], env=env,
                         capture_output=True).returncode != 0:
        time.sleep(0.5)
    procs.append(subprocess.Popen([ray_cli, "start", f"--address={address}", *common], env=env,
                                  stdout=(work / "node2.log").open("w"),
                                  stderr=subprocess.STDOUT, start_new_session=True))
    ray.init(address=address, include_dashboard=False, log_to_driver=False,
             configure_logging=False)
    while sum(1 for n in ray.nodes() if n["Alive"]) < 2:
        time.sleep(0.5)
    ray.shutdown()
    return address, procs, port


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=3)
    parser.add_argument("--budget", type=int, default=9)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    tag = uuid.uuid4().hex
    os.environ[TAG] = tag
    os.environ["TART_CACHE_DIR"] = str(work / "cache")
    os.environ["PYTHONPATH"] = os.pathsep.join(
        p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p)
    overrides = ["seeds=1", f"layouts.random.trials={args.trials}", f"budgets=[{args.budget}]"]
    sweep = load_sweep("robot-sweep-ablation", overrides)
    n_trials = len(sweep.cells) * 4 * args.trials
    print(f"workload: robot-sweep-ablation, {len(sweep.cells)} cells x 4 strategies x "
          f"{args.trials} trials = {n_trials} trials, budget {args.budget}; load {uptime()}")

    _, warm_s = timed(run_sweep, "robot-sweep-ablation", work / "warm", workers=1,
                      overrides=overrides, progress=False)
    print(f"warm-up (in-process sweep, cache cold): {warm_s:.1f} s")

    def sequential() -> None:
        for cell in sweep.cells:
            run_protocol(cell.protocol_path, work / "seq" / cell.label,
                         overrides=cell.overrides, progress=False)

    _, seq_s = timed(sequential)
    reference = record_files(work / "seq")
    print(f"1. sequential (each cell alone, one after another): {seq_s:.1f} s; load {uptime()}")

    result, ray_s = timed(run_sweep, "robot-sweep-ablation", work / "ray",
                          workers=args.workers, overrides=overrides, progress=False)
    same = record_files(work / "ray") == reference
    task_wall = sum(p.wall_s for _, p in result.placements)
    compute = sum(sum(s.compute_s) for s in result.summaries)
    print(f"2. sweep on local Ray, {args.workers} CPUs: {ray_s:.1f} s (Ray start/stop "
          f"included); sequential / sweep = {seq_s / ray_s:.2f}; records identical to (1): "
          f"{same}; load {uptime()}")
    print(f"   summed task wall {task_wall:.1f} s, summed round compute {compute:.1f} s over "
          f"{len(result.placements)} tasks; (sweep wall x CPUs - task wall) / tasks = "
          f"{(ray_s * args.workers - task_wall) / len(result.placements) * 1000:.0f} ms")
    overhead = ray_overhead(args.workers)
    print(f"3. Ray alone: start {overhead['start_s']:.1f} s; no-op task round trip "
          f"{overhead['round_trip_ms']:.1f} ms (median of 100, one at a time); "
          f"{overhead['batch_ms_per_task']:.2f} ms per task for 200 at once")

    env = dict(os.environ)
    address, procs, port = two_nodes(env, work)
    try:
        result, two_s = timed(run_sweep, "robot-sweep-ablation", work / "two",
                              address=address, overrides=overrides, progress=False)
    finally:
        end_tagged(tag, tuple(p.pid for p in procs))
        current = Path("/tmp/ray/ray_current_cluster")
        if current.exists() and current.read_text().strip().endswith(f":{port}"):
            current.unlink()
    per_node = Counter(p.node[:8] for _, p in result.placements)
    keys = trial_keys(work / "two")
    print(f"4. two nodes (1 CPU each, loopback): {two_s:.1f} s; trials per node "
          f"{dict(per_node)}; {len(keys)} trial rows, {len(set(keys))} distinct; records "
          f"identical to (1): {record_files(work / 'two') == reference}")

    killed: list[int] = []
    done = threading.Event()

    def killer() -> None:
        while not done.is_set() and not killed:
            for pid in tagged_pids(tag):
                if process_title(pid).startswith("ray::trial_task"):
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
                    return
            done.wait(0.01)

    thread = threading.Thread(target=killer, daemon=True)
    thread.start()
    try:
        result, kill_s = timed(run_sweep, "robot-sweep-ablation", work / "killw",
                               workers=args.workers, overrides=overrides, progress=False)
    finally:
        done.set()
        thread.join()
    keys = trial_keys(work / "killw")
    print(f"5a. worker SIGKILLed mid-trial (pid {killed[0] if killed else 'none'}): sweep "
          f"finished in {kill_s:.1f} s, {sum(s.trials_run for s in result.summaries)} trials "
          f"run, {len(keys)} rows / {len(set(keys))} distinct; records identical to (1): "
          f"{record_files(work / 'killw') == reference}")

    out = work / "killd"
    driver = subprocess.Popen(
        [sys.executable, "-m", "tart", "robot", "sweep", "robot-sweep-ablation", "--out",
         str(out), "--workers", str(args.workers), "--no-progress",
         *[x for o in overrides for x in ("--set", o)]],
        env=env, stdout=(work / "driver.log").open("w"), stderr=subprocess.STDOUT,
        start_new_session=True)
    try:
        while len(trial_keys(out)) < 10 and driver.poll() is None:
            time.sleep(0.05)
        os.kill(driver.pid, signal.SIGKILL)
        driver.wait()
    finally:
        end_tagged(tag, (driver.pid,))
    on_disk = len(trial_keys(out))
    result, rerun_s = timed(run_sweep, "robot-sweep-ablation", out, workers=args.workers,
                            overrides=overrides, progress=False)
    keys = trial_keys(out)
    print(f"5b. driver SIGKILLed with {on_disk} trials committed; rerun: "
          f"{sum(s.trials_skipped for s in result.summaries)} skipped, "
          f"{sum(s.trials_run for s in result.summaries)} run in {rerun_s:.1f} s; "
          f"{len(keys)} rows / {len(set(keys))} distinct; records identical to (1): "
          f"{record_files(out) == reference}")
    print(f"load at the end {uptime()}; scratch folder {work}")


if __name__ == "__main__":
    main()
