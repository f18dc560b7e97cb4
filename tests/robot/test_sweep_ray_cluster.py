"""A sweep on a two-node Ray cluster on this machine: tasks on both nodes, the same records.

``ray start --head`` (1 CPU) plus a second ``ray start --address`` node (1
CPU), both on loopback, both in their own process session and ended by
process id (never ``ray stop``, which would end any Ray on the machine).
The sweep joins the cluster with ``address`` as ``--address HOST:PORT`` does.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import uuid
from collections import Counter
from pathlib import Path

import pytest

ray = pytest.importorskip("ray", reason='Ray is not installed (pip install -e ".[sweep]")')

from robot.execution.driver import run_protocol  # noqa: E402
from robot.execution.sweep import load_sweep, run_sweep  # noqa: E402
from tests.robot.sweep_helpers import (  # noqa: E402
    TAG,
    TWO_CELLS,
    end_tagged,
    record_files,
    trial_keys,
    write_base,
    write_gratings,
    write_sweep,
)

pytestmark = [pytest.mark.ray, pytest.mark.slow]
ROOT = str(Path(__file__).resolve().parents[2])
WAIT_S = 300


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def two_nodes(tmp_path):
    if ray.is_initialized():
        ray.shutdown()
    tag = uuid.uuid4().hex
    port = _free_port()
    env = {**os.environ, TAG: tag, "RAY_USAGE_STATS_ENABLED": "0",
           "PYTHONPATH": os.pathsep.join(p for p in (ROOT, os.environ.get("PYTHONPATH")) if p)}
    ray_cli = str(Path(sys.executable).parent / "ray")
    common = ["--num-cpus=1", "--node-ip-address=127.0.0.1", "--block"]
    logs = [(tmp_path / f"node{i}.log").open("w") for i in (1, 2)]
    started = []
    try:
        started.append(subprocess.Popen(
            [ray_cli, "start", "--head", f"--port={port}", "--include-dashboard=false",
             *common], env=env, stdout=logs[0], stderr=subprocess.STDOUT,
            start_new_session=True))
        address = f"127.0.0.1:{port}"
        # the event: the head answers; then the second node joins it
        deadline = time.monotonic() + WAIT_S
        while True:
            probe = subprocess.run([ray_cli, "status", f"--address={address}"], env=env,
                                   capture_output=True, text=True)
            if probe.returncode == 0:
                break
            assert started[0].poll() is None, (tmp_path / "node1.log").read_text()[-2000:]
            assert time.monotonic() < deadline, "the head node did not come up"
            time.sleep(0.5)
        started.append(subprocess.Popen(
            [ray_cli, "start", f"--address={address}", *common], env=env, stdout=logs[1],
            stderr=subprocess.STDOUT, start_new_session=True))
        ray.init(address=address, include_dashboard=False, log_to_driver=False,
                 configure_logging=False)
        try:
            while sum(1 for n in ray.nodes() if n["Alive"]) < 2:  # the event: two live nodes
                assert started[1].poll() is None, (tmp_path / "node2.log").read_text()[-2000:]
                assert time.monotonic() < deadline, "the second node did not join"
                time.sleep(0.5)
            nodes = {n["NodeID"] for n in ray.nodes() if n["Alive"]}
        finally:
            ray.shutdown()  # the sweep connects by itself, as the CLI does
        yield address, nodes
    finally:
        for process in started:
            if process.poll() is None:
                process.kill()
                process.wait()
        end_tagged(tag, tuple(process.pid for process in started))
        for log in logs:
            log.close()
        # `ray start --head` left the address of this (now ended) cluster for ray.init() to
        # find; remove it when it is ours, so no later ray.init() on the machine tries it
        current = Path("/tmp/ray/ray_current_cluster")
        try:
            if current.read_text().strip().endswith(f":{port}"):
                current.unlink()
        except OSError:
            pass


def test_a_sweep_on_two_nodes_runs_tasks_on_both_and_writes_the_same_records(two_nodes,
                                                                             tmp_path):
    address, nodes = two_nodes
    data = write_gratings(tmp_path / "gratings")
    write_base(tmp_path, data, trials=3, budgets="[7]", strategies="[variance, random]")
    path = write_sweep(tmp_path, TWO_CELLS)
    result = run_sweep(path, tmp_path / "out", address=address, progress=False)
    assert not ray.is_initialized()  # the sweep disconnected from the cluster it joined
    ran_on = Counter(p.node for _, p in result.placements)
    assert set(ran_on) == nodes and len(nodes) == 2, ran_on
    assert sum(ran_on.values()) == 12
    for cell in load_sweep(path).cells:
        run_protocol(tmp_path / "base.yaml", tmp_path / "alone" / cell.label,
                     overrides=cell.overrides, progress=False)
    keys = trial_keys(tmp_path / "out")
    assert len(keys) == 12 and len(set(keys)) == 12
    assert record_files(tmp_path / "out") == record_files(tmp_path / "alone")
