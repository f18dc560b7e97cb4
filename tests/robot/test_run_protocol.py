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


def test_a_model_that_cannot_take_the_input_is_refused_at_load(tmp_path, capsys):
    # Inception-v3 (inception-ri) needs 75x75; at 48x64 the run stops before any trial
    path = tmp_path / "run.yaml"
    path.write_text("kind: robot-run\nname: x\nlayouts: {random: {trials: 2}}\n"
                    "model: {name: inception-ri, input_size: [48, 64]}\n")
    assert main(["robot", "run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{path}: line 4: model: " in err[0], err
    assert "input_size 48x64: inception-ri (Inception-v3) needs at least 75x75" in err[0]
    assert not (tmp_path / "out").exists()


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
    from protocols import read_sidecar, robot_path

    replay_dataset(tmp_path / "ds")
    path = tmp_path / "run.yaml"
    path.write_text("kind: robot-run\nname: x\nlayouts: {random: {trials: 1}}\n"
                    "strategies: [random]\nbudgets: [6]\nsensor: {kind: replay, path: ds}\n")
    sets = [a for s in [*TINY_SET, "model.dropout=0.15"] for a in ("--set", s)]
    assert main(["robot", "run", str(path), "--out", str(tmp_path / "out"), "--no-progress",
                 *sets]) == 0
    trials = robot_path(tmp_path / "out", "random06s0", "beh")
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


@pytest.mark.parametrize("lines,message", [
    # line 4: the sensor block; the known kinds are listed
    ("sensor: {kind: camera9}\n", "line 4: sensor.kind: unknown sensor 'camera9' (known: "
                                  "gelsight, replay, synthetic)"),
    # a field of another kind is not one of this kind's
    ("sensor: {kind: replay, path: ds, crop: 0.1}\n", "line 4: sensor.crop: unknown key"),
    ("sensor: {kind: gelsight, crop: 0.5}\n", "line 4: sensor.crop: Input should be less "
                                              "than 0.5"),
    ("arm: {kind: ur5}\n", "line 4: arm.kind: unknown arm 'ur5' (known: franka, none)"),
    ("arm: {kind: none, calibration: c.yaml}\n", "line 4: arm.calibration: unknown key"),
    # a strategy's parameter: the line of the parameter itself
    ("strategies:\n  - variance\n  - {name: toptwo,\n     beta: 1.5}\n",
     "line 7: strategies.1.beta: Input should be less than or equal to 1"),
    ("strategies: [{name: variance, beta: 0.5}]\n", "line 4: strategies.0.beta: unknown key"),
    ("strategies: [toptwo, {name: toptwo, beta: 0.5}]\n",
     "line 4: strategies: Value error, strategy 'toptwo' is named twice"),
])
def test_blocks_are_validated_by_the_registry_of_their_kind(tmp_path, lines, message):
    path = tmp_path / "run.yaml"
    path.write_text("kind: robot-run\nname: x\nlayouts: {random: {trials: 2}}\n" + lines)
    with pytest.raises(ProtocolError) as info:
        load_robot_protocol(path)
    assert str(info.value).startswith(f"{path}: {message}"), str(info.value)
    assert "\n" not in str(info.value)


def test_strategy_parameters_change_the_label_and_are_recorded(tmp_path):
    from protocols import read_sidecar, robot_path
    from robot.execution.driver import run_protocol
    from robot.runs.plan import plan_protocol

    replay_dataset(tmp_path / "ds")
    path = tmp_path / "run.yaml"
    path.write_text("kind: robot-run\nname: x\nlayouts: {random: {trials: 1}}\n"
                    "strategies: [toptwo, {name: toptwo, beta: 0.9}]\n"
                    "budgets: [6]\nsensor: {kind: replay, path: ds}\n")
    spec = load_robot_protocol(path, TINY_SET)
    assert spec.model_dump(mode="json")["strategies"] == ["toptwo", {"name": "toptwo",
                                                                     "beta": 0.9}]
    # beta 0.9: "p" and the first six hex digits of sha256('{"beta":0.9}')
    import hashlib

    tuned = "toptwop" + hashlib.sha256(b'{"beta":0.9}').hexdigest()[:6]
    plan = plan_protocol(spec, tmp_path, fabrics=["A1", "B2", "C3", "D4"])
    assert sorted(plan.runs) == sorted(["toptwo06s0", f"{tuned}06s0"])
    run_protocol(path, tmp_path / "out", overrides=TINY_SET, progress=False)
    for label, params in (("toptwo06s0", None), (f"{tuned}06s0", {"beta": 0.9})):
        trials = robot_path(tmp_path / "out", label, "beh")
        provenance = read_sidecar(trials)["Provenance"]
        assert provenance["strategy"] == "toptwo"
        assert provenance.get("strategy_params") == params
        assert "toptwo\t" in trials.read_text().splitlines()[1]  # the strategy column: the name


def test_a_sweep_sets_strategy_specs_checked_per_cell(tmp_path):
    from robot.execution.sweep import load_sweep

    path = tmp_path / "sweep.yaml"
    text = ("kind: robot-sweep\nname: t\nbase:\n  kind: robot-run\n  name: b\n"
            "  layouts: {random: {trials: 1}}\n  budgets: [6]\n"
            "set: {strategies: [variance, {name: toptwo, beta: 0.6}]}\n"
            "cells:\n  - {name: a, label: a}\n"
            "  - {name: b, label: b, set: {strategies: [{name: toptwo, beta: BETA}]}}\n")
    path.write_text(text.replace("BETA", "0.7"))
    cells = load_sweep(path).cells
    assert [[str(s) for s in c.protocol.strategies] for c in cells] == [
        ["variance", "toptwo(beta=0.6)"], ["toptwo(beta=0.7)"]]
    path.write_text(text.replace("BETA", "1.7"))
    with pytest.raises(ProtocolError) as info:  # the cell's line, the parameter's path
        load_sweep(path)
    assert str(info.value) == (f"{path}: line 11: cell 'b': strategies.0.beta: Input should be "
                               "less than or equal to 1")
