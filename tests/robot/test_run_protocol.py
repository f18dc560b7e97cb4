"""robot-run protocol files: the shipped ones load, bad ones fail with located one-line errors."""

from __future__ import annotations

import pytest

from protocols import ProtocolError, packaged_protocol
from robot.runs.run_protocol import load_robot_protocol
from tart.cli import main


def test_the_paper_protocol_is_the_paper_configuration():
    p = load_robot_protocol(packaged_protocol("robot-paper"))
    # the paper, section IV-B/C: Inception-S, dropout 0.25, all layers trained at the
    # sensor's 320 x 240, 10 rotations, 10 epochs + 10 per round, 20 rounds, 4 strategies
    assert p.model.name == "inception-s" and p.model.train_layers == "all"
    assert p.model.input_size == (240, 320) and p.model.dropout == 0.25
    assert (p.model.rotations, p.model.epochs_initial, p.model.epochs_per_round) == (10, 10, 10)
    assert max(p.budgets) == 25
    assert sorted(p.strategies) == ["entropy", "random", "variance", "yoto"]


@pytest.mark.parametrize("tag,augment,dropout", [
    ("noda", False, 0.25), ("dr005", True, 0.05), ("dr015", True, 0.15),
    ("dr025", True, 0.25), ("dr05", True, 0.5)])
def test_ablation_protocols(tag, augment, dropout):
    p = load_robot_protocol(packaged_protocol(f"robot-ablation-{tag}"))
    assert (p.model.augment, p.model.dropout) == (augment, dropout)


def test_bad_protocol_is_one_located_line(tmp_path, capsys):
    path = tmp_path / "run.yaml"
    path.write_text("kind: robot-run\nname: x\nlayouts: {random: {trials: 2}}\nbudgets: [3]\n")
    assert main(["robot", "run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"tart: error: {path}: line 4: budgets: Value error, budget 3 is under 5 "
                   "(the initial touches of all five objects)"]
    assert not (tmp_path / "out").exists()
    path.write_text("kind: robot-run\nname: x\nlayouts: {random: {trials: 2}}\n"
                    "strategies: [variance, greedy]\n")
    with pytest.raises(ProtocolError, match=r"line 4: strategies: .*unknown strategy 'greedy'"):
        load_robot_protocol(path)


def replay_dataset(root, fabrics=("A1", "B2", "C3", "D4"), n=3):
    """A tiny replay data set: each fabric a grating of its own frequency."""
    import numpy as np
    from PIL import Image

    rows, cols = np.mgrid[0:240, 0:320]
    for f, fabric in enumerate(fabrics):
        (root / fabric).mkdir(parents=True)
        for k in range(n):
            wave = np.sin((0.05 + 0.03 * f) * (cols + 7 * k) + 0.3 * k * rows / 240)
            grey = (127 + 100 * wave).astype(np.uint8)
            Image.fromarray(np.stack([grey] * 3, axis=-1)).save(root / fabric / f"{k:04d}.png")
    return root


TINY_SET = ["model.input_size=[48, 64]", "model.rotations=2", "model.reference_copies=2",
            "model.mc_samples=3", "model.epochs_initial=1", "model.epochs_per_round=1"]


def test_set_overrides_are_validated_like_the_file_and_recorded(tmp_path, capsys):
    from protocols import read_sidecar

    replay_dataset(tmp_path / "ds")
    path = tmp_path / "run.yaml"
    path.write_text("kind: robot-run\nname: x\nlayouts: {random: {trials: 1}}\n"
                    "strategies: [random]\nbudgets: [6]\nsensor: {kind: replay, path: ds}\n")
    sets = [a for s in [*TINY_SET, "model.dropout=0.15"] for a in ("--set", s)]
    assert main(["robot", "run", str(path), "--out", str(tmp_path / "out"), "--no-progress",
                 *sets]) == 0
    trials = tmp_path / "out" / "robot" / "random06s0" / "run-random06s0_task-fabric4afc_beh.tsv"
    provenance = read_sidecar(trials)["Provenance"]
    assert provenance["model"]["dropout"] == 0.15
    assert "model.dropout=0.15" in provenance["overrides"]
    capsys.readouterr()
    # a refused value and an unknown key: one line each, naming the --set
    assert main(["robot", "run", str(path), "--set", "model.dropout=1.5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "(--set model.dropout=1.5): model.dropout:" in err[0]
    assert "dropout rate must be in [0, 1)" in err[0]
    assert main(["robot", "run", str(path), "--set", "model.dropuot=0.1"]) == 2
    assert "(--set model.dropuot=0.1): model.dropuot: unknown key" in capsys.readouterr().err
    assert main(["robot", "run", str(path), "--set", "model.dropout"]) == 2
    assert "expected KEY=VALUE" in capsys.readouterr().err


def test_device_defaults_to_the_cpu_and_cuda_without_a_gpu_is_a_clear_error():
    import torch

    from robot.model.inception import ModelError
    from robot.model.learner import Learner, LearnerSettings

    assert LearnerSettings().device == "cpu"
    assert Learner(LearnerSettings(device="auto", weights=None), seed=0).device.type == (
        "cuda" if torch.cuda.is_available() else "cpu")
    if not torch.cuda.is_available():
        with pytest.raises(ModelError, match="sees no CUDA device"):
            Learner(LearnerSettings(device="cuda", weights=None), seed=0)


def test_the_dry_run_checks_the_poses_the_trial_loop_sends_to_the_arm(tmp_path):
    from robot.arm.calibration import calibrate_from_poses, write_calibration
    from robot.arm.interface import NoArm
    from robot.cli.hardware import dry_run_plan
    from robot.execution.driver import execute_plan, make_protocol_sensor
    from robot.runs.plan import plan_protocol

    class RecordingArm(NoArm):
        def __init__(self):
            self.sent = []

        def touch(self, platform, pose, capture):
            self.sent.append(pose)
            return super().touch(platform, pose, capture)

    down = (1.0, 0.0, 0.0, 0.0)
    write_calibration(tmp_path / "cal.yaml", calibrate_from_poses(
        [((0.5, -0.16 + 0.08 * i, 0.1), down) for i in range(5)], hover_height=0.02))
    replay_dataset(tmp_path / "ds")
    path = tmp_path / "hw.yaml"
    path.write_text("kind: robot-run\nname: hw\nseed: 3\nseeds: 2\n"
                    "layouts: {random: {trials: 3}}\nstrategies: [variance, yoto]\n"
                    "budgets: [6]\nsensor: {kind: replay, path: ds}\n"
                    "arm: {kind: franka, calibration: cal.yaml}\n")
    planned = dry_run_plan(path, echo=lambda line: None)
    assert len(planned) == 2 * 2 * 3 * 5  # repetitions x strategies x trials x initial touches
    # the same protocol run through an arm that records what it is sent
    spec = load_robot_protocol(path, TINY_SET)
    arm = RecordingArm()
    sensor = make_protocol_sensor(spec, tmp_path)
    plan = plan_protocol(spec, tmp_path, fabrics=sensor.fabrics)
    execute_plan(plan, spec.model, sensor, tmp_path / "out", arm=arm, progress=False)
    per_trial = []
    i = 0
    for trial in plan.trials:  # each trial: 5 initial touches, then one per round
        n = max(trial.budgets)
        per_trial.append(arm.sent[i:i + 5])
        i += n
    assert i == len(arm.sent)
    expected = [pose for trial_poses in per_trial for pose in trial_poses]
    assert [pose for _, pose in planned] == expected
    assert [t.layout for t, _ in planned] == [t.layout for t in plan.trials for _ in range(5)]


def test_a_protocol_names_a_packaged_catalogue(tmp_path):
    from robot.execution.driver import make_protocol_sensor

    path = tmp_path / "run.yaml"
    path.write_text("kind: robot-run\nname: x\nlayouts: {random: {trials: 1}}\n"
                    "strategies: [random]\nbudgets: [6]\n"
                    "sensor: {kind: synthetic, catalogue: families}\n")
    sensor = make_protocol_sensor(load_robot_protocol(path), tmp_path)
    assert sensor.catalogue.name == "tart-families" and sensor.fabrics[0] == "K01"
