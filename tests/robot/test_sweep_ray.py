"""Sweeps on a local Ray: the same records as the cells run alone, a killed worker, a killed driver.

A tiny sweep (2 cells x 2 strategies x 3 trials, a 48x64 model on a replay of
grating images) on a local Ray with 2 CPUs, started once for the module with
no dashboard and ended by process id afterwards. Skipped where Ray is not
installed (CI installs the ``sweep`` extra, so they run there).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
import uuid
from pathlib import Path

import pytest

ray = pytest.importorskip("ray", reason='Ray is not installed (pip install -e ".[sweep]")')

from robot.execution.driver import run_protocol  # noqa: E402
from robot.execution.sweep import load_sweep, run_sweep  # noqa: E402
from tests.robot.sweep_helpers import (  # noqa: E402
    TAG,
    TWO_CELLS,
    end_tagged,
    process_title,
    record_files,
    tagged_pids,
    trial_keys,
    write_base,
    write_gratings,
    write_sweep,
)

pytestmark = [pytest.mark.ray, pytest.mark.slow]
ROOT = str(Path(__file__).resolve().parents[2])
WAIT_S = 300  # the longest wait for an event on a loaded machine


@pytest.fixture(scope="module")
def local_ray():
    tag = uuid.uuid4().hex
    saved = {k: os.environ.get(k) for k in (TAG, "PYTHONPATH")}
    os.environ[TAG] = tag
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (ROOT, saved["PYTHONPATH"]) if p)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    try:
        yield tag
    finally:
        ray.shutdown()
        end_tagged(tag)
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


@pytest.fixture(scope="module")
def sweep_folder(tmp_path_factory):
    """The sweep file and the records of its cells run alone (``tart robot run``), once."""
    folder = tmp_path_factory.mktemp("sweep")
    data = write_gratings(folder / "gratings")
    write_base(folder, data, trials=3, budgets="[7]", strategies="[variance, random]")
    path = write_sweep(folder, TWO_CELLS)
    for cell in load_sweep(path).cells:
        run_protocol(folder / "base.yaml", folder / "alone" / cell.label,
                     overrides=cell.overrides, progress=False)
    return folder, path, record_files(folder / "alone")


def test_a_sweep_on_local_ray_gives_the_records_of_the_cells_run_alone(local_ray, sweep_folder,
                                                                        tmp_path):
    _folder, path, alone = sweep_folder
    result = run_sweep(path, tmp_path / "out", workers=2, progress=False)
    assert [s.trials_run for s in result.summaries] == [6, 6]  # 2 strategies x 3 trials
    swept = record_files(tmp_path / "out")
    # cells x (strategies x tables x (tsv, json), and the dataset_description.json of the
    # cell's data folder and of its robot derivative)
    assert len(swept) == 2 * (2 * 3 * 2 + 2)
    assert swept == alone
    assert len(result.placements) == 12
    assert os.getpid() not in {p.pid for _, p in result.placements}  # ran in Ray's workers


def test_a_worker_killed_mid_trial_is_retried_and_nothing_is_lost_or_doubled(
        local_ray, sweep_folder, tmp_path):
    _folder, path, alone = sweep_folder
    killed: list[tuple[int, str]] = []
    done = threading.Event()

    def kill_a_busy_worker() -> None:
        # the event: a worker of this Ray shows a trial task as its title (Ray names a
        # busy worker ray::<function>); then SIGKILL it, by its id
        while not done.is_set() and not killed:
            for pid in tagged_pids(local_ray):
                title = process_title(pid)
                if title.startswith("ray::trial_task"):
                    os.kill(pid, signal.SIGKILL)
                    killed.append((pid, title))
                    return
            done.wait(0.01)

    killer = threading.Thread(target=kill_a_busy_worker, daemon=True)
    killer.start()
    try:
        result = run_sweep(path, tmp_path / "out", workers=2, progress=False)
    finally:
        done.set()
        killer.join()
    assert killed, "no worker was seen running a trial"
    assert [s.trials_run for s in result.summaries] == [6, 6]
    keys = trial_keys(tmp_path / "out")
    assert len(keys) == 12 and len(set(keys)) == 12
    assert record_files(tmp_path / "out") == alone


def test_a_killed_driver_loses_only_trials_in_flight_and_the_rerun_resumes(
        local_ray, sweep_folder, tmp_path):
    _folder, path, alone = sweep_folder
    out = tmp_path / "out"
    tag = uuid.uuid4().hex  # the killed driver's own local Ray, ended by id below
    env = {**os.environ, TAG: tag,
           "PYTHONPATH": os.pathsep.join(p for p in (ROOT, os.environ.get("PYTHONPATH")) if p)}
    log = (tmp_path / "driver.log").open("w")
    driver = subprocess.Popen(
        [sys.executable, "-m", "tart", "robot", "sweep", str(path), "--out", str(out),
         "--workers", "2", "--no-progress"], env=env, stdout=log, stderr=subprocess.STDOUT,
        start_new_session=True)
    try:
        deadline = time.monotonic() + WAIT_S
        while len(trial_keys(out)) < 3:  # the event: three trials committed
            assert driver.poll() is None, (tmp_path / "driver.log").read_text()[-2000:]
            assert time.monotonic() < deadline, "the driver committed no 3 trials in time"
            time.sleep(0.05)
        os.kill(driver.pid, signal.SIGKILL)
        driver.wait()
    finally:
        if driver.poll() is None:
            os.kill(driver.pid, signal.SIGKILL)
            driver.wait()
        end_tagged(tag, (driver.pid,))  # the driver's session: its Ray
        log.close()
    on_disk = trial_keys(out)
    assert 3 <= len(on_disk) < 12 and len(set(on_disk)) == len(on_disk)
    result = run_sweep(path, out, workers=2, progress=False)
    skipped = sum(s.trials_skipped for s in result.summaries)
    assert skipped == len(on_disk)
    assert sum(s.trials_run for s in result.summaries) == 12 - skipped
    keys = trial_keys(out)
    assert len(keys) == 12 and len(set(keys)) == 12
    assert record_files(out) == alone


def test_an_error_a_trial_raises_on_a_worker_is_one_line_and_not_retried(local_ray, tmp_path,
                                                                         capsys):
    from tart.cli import main

    # one image per fabric: the initial touches meet the reference's fabric twice (the
    # reference and its match), so every trial's sensor refuses that second touch
    data = write_gratings(tmp_path / "gratings", samples=1)
    write_base(tmp_path, data, trials=2, budgets="[7]", strategies="[random]")
    path = write_sweep(tmp_path, "cells: [{name: only, label: only}]\n")
    assert main(["robot", "sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "2",
                 "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "has 1 sample(s) but this trial touched it 2 times" in err[0]
    assert trial_keys(tmp_path / "out") == []
