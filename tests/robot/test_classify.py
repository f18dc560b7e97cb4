"""The paper's supervised experiment: tart robot classify and its panels in tart analyze."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import torch

from analysis.classify import classify_curves, final_accuracy
from robot.sensors.interface import Sensor, TactileReading, TouchPose
from robot.training.classify_experiment import (
    ClassifySettings,
    classification_touches,
    run_classification,
)

FREQUENCIES = {"A": 0.05, "B": 0.11, "C": 0.24}


class GratingSensor(Sensor):
    """Three 'fabrics' that differ in stripe frequency; the pose's yaw turns the stripes
    and its offset shifts their phase, plus pixel noise from the sensor's generator."""

    name = "grating"
    fabrics = tuple(FREQUENCIES)

    def touch(self, fabric: str, pose: TouchPose) -> TactileReading:
        yy, xx = np.mgrid[0:240, 0:320]
        a = math.radians(pose.yaw_deg)
        phase = 2 * math.pi * FREQUENCIES[fabric] * (xx * math.cos(a) + yy * math.sin(a))
        wave = np.sin(phase + pose.x_mm)
        noise = self.np_random.normal(0, 8, (240, 320, 1))
        image = (128 + 80 * wave[..., None] + noise).clip(0, 255).repeat(3, -1)
        return TactileReading(image.astype(np.uint8), 1.0, {"fabric": fabric})


def test_training_and_validation_touches_are_distinct_and_seeded():
    sensor = GratingSensor()
    train, val = classification_touches(sensor, ["A", "B"], 3, 4, seed=1)
    assert train.fabrics == ("A",) * 3 + ("B",) * 3 and len(val) == 8
    again, _ = classification_touches(GratingSensor(), ["A", "B"], 3, 4, seed=1)
    assert np.array_equal(train.images, again.images)
    flat = np.concatenate([train.images, val.images]).reshape(14, -1)
    assert len({row.tobytes() for row in flat}) == 14  # no touch in both sets


@pytest.mark.slow
def test_a_model_learns_the_fabrics_from_a_few_touches():
    torch.set_num_threads(1)
    settings = ClassifySettings(train_per_fabric=4, val_per_fabric=6, steps=40, eval_every=20,
                                batch_size=16, input_size=(48, 64), runs=2, seed=0)
    record = run_classification(GratingSensor(), list(FREQUENCIES), ["inception-s"], settings)
    assert set(record.columns) == {"model", "run", "step", "split", "accuracy"}
    assert sorted(record["step"].unique()) == [0, 20, 40]
    final = final_accuracy(record).iloc[0]
    assert final.runs == 2 and final.step == 40
    # three fabrics: chance is 1/3; after 40 steps the validation touches are recognised
    assert final.val_mean >= 0.8, record
    start = record[(record["step"] == 0) & (record["split"] == "val")]["accuracy"].mean()
    assert final.val_mean > start + 0.2


def test_curves_and_final_accuracy_are_mean_and_sd_over_runs():
    record = pd.DataFrame({
        "model": ["m"] * 8, "run": [0, 0, 0, 0, 1, 1, 1, 1],
        "step": [0, 0, 5, 5] * 2, "split": ["train", "val"] * 4,
        "accuracy": [0.25, 0.25, 0.75, 0.5, 0.25, 0.5, 1.0, 1.0]})
    curves = classify_curves(record)
    val5 = curves[(curves["split"] == "val") & (curves["step"] == 5)].iloc[0]
    assert val5["mean"] == pytest.approx(0.75) and val5["runs"] == 2
    assert val5["sd"] == pytest.approx(math.sqrt(((0.5 - 0.75) ** 2 + (1 - 0.75) ** 2) / 1))
    final = final_accuracy(record).iloc[0]
    assert (final.step, final.train_mean, final.val_mean) == (5, 0.875, 0.75)


def _write_lab(folder, touches: int = 5) -> None:
    """A replay data set of the grating fabrics (PNG touches at random poses)."""
    from PIL import Image

    sensor = GratingSensor()
    rng = np.random.default_rng(0)
    for fabric in FREQUENCIES:
        (folder / fabric).mkdir(parents=True)
        for s in range(touches):
            pose = TouchPose(yaw_deg=float(rng.uniform(-180, 180)), x_mm=float(rng.uniform(0, 6)))
            image = sensor.touch(fabric, pose).image
            Image.fromarray(image).save(folder / fabric / f"{s:03d}.png")


def classify_record(data):
    """Where ``tart robot classify --out DATA`` writes its record: the robot derivative."""
    return data / "derivatives" / "tart-robot" / "classify" / "fig2_classify.tsv"


SMALL = ["--train", "2", "--val", "3", "--steps", "4", "--eval-every", "2",
         "--input-size", "48x64", "--threads", "1", "--no-progress", "--models", "inception-s"]


@pytest.mark.slow
def test_tart_robot_classify_then_tart_analyze_draws_the_panels(tmp_path, capsys):
    from analysis.synthetic import write_synthetic_records
    from tart.cli import main

    _write_lab(tmp_path / "lab")
    data = tmp_path / "data"
    write_synthetic_records(data, participants=2, seeds=0)
    args = ["robot", "classify", "--out", str(data), "--replay", str(tmp_path / "lab"),
            "--train", "2", "--val", "3", "--steps", "4", "--eval-every", "2", "--runs", "2",
            "--input-size", "48x64", "--threads", "1", "--no-progress"]
    # Inception-v3 does not fit 48 x 64: refused before any work
    assert main(args) == 2
    assert "inception-ri (Inception-v3) needs at least 75x75" in capsys.readouterr().err
    args += ["--models", "inception-s"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "3 fabrics, 2 training and 3 validation touches each" in out and "inception-s" in out
    record = pd.read_csv(classify_record(data), sep="\t")
    assert len(record) == 2 * 3 * 2  # runs x evaluations (steps 0, 2, 4) x splits
    # beside the other records, the report has the experiment's section (its figure is
    # drawn in test_a_folder_with_only_the_supervised_experiment_gets_its_report)
    assert main(["analyze", str(data), "--out", str(tmp_path / "report"), "--no-figures"]) == 0
    report = (tmp_path / "report" / "report.html").read_text()
    assert "Supervised classification" in report and "classify_final" in report
    assert "Table II" in report
    # more touches asked for than the data set has: one line naming the fabric
    assert main([*args, "--train", "4", "--val", "4"]) == 2
    assert "at least 8 needed" in capsys.readouterr().err


def test_a_folder_with_only_the_supervised_experiment_gets_its_report(tmp_path):
    from tart.cli import main

    _write_lab(tmp_path / "lab")
    data = tmp_path / "data"
    assert main(["robot", "classify", "--out", str(data), "--replay", str(tmp_path / "lab"),
                 "--runs", "2", *SMALL]) == 0
    assert main(["analyze", str(data), "--out", str(tmp_path / "report")]) == 0
    final = pd.read_csv(tmp_path / "report" / "tables" / "classify_final.csv")
    record = pd.read_csv(classify_record(data), sep="\t")
    last = record[(record["step"] == 4) & (record["split"] == "val")]["accuracy"]
    assert final["runs"].tolist() == [2] and final["val_mean"].iloc[0] == pytest.approx(last.mean())
    assert (tmp_path / "report" / "figures" / "classify_curves.png").stat().st_size > 0


def test_classify_keeps_finished_runs_and_resumes_them_unchanged(tmp_path, capsys, monkeypatch):
    import robot.training.classify_experiment
    from tart.cli import main

    _write_lab(tmp_path / "lab")
    base = ["robot", "classify", "--replay", str(tmp_path / "lab"), "--runs", "3", *SMALL]
    assert main([*base, "--out", str(tmp_path / "whole")]) == 0
    whole = pd.read_csv(classify_record(tmp_path / "whole"), sep="\t")

    # the third run dies: the two finished runs are on disk
    real, calls = robot.training.classify_experiment.train_classifier, []

    def dies_on_third(*a, **k):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*a, **k)

    monkeypatch.setattr(robot.training.classify_experiment, "train_classifier", dies_on_third)
    target = classify_record(tmp_path / "cut")
    assert main([*base, "--out", str(tmp_path / "cut")]) == 130  # Ctrl-C, as tart reports it
    assert sorted(pd.read_csv(target, sep="\t")["run"].unique()) == [0, 1]
    monkeypatch.setattr(robot.training.classify_experiment, "train_classifier", real)
    capsys.readouterr()

    # the same command again runs only the missing run, and the record is the whole one's
    assert main([*base, "--out", str(tmp_path / "cut")]) == 0
    assert "2 runs already in" in capsys.readouterr().out
    resumed = pd.read_csv(target, sep="\t")
    pd.testing.assert_frame_equal(resumed.sort_values(["run", "step", "split"]).reset_index(
        drop=True), whole.sort_values(["run", "step", "split"]).reset_index(drop=True))

    # other settings into the same folder: refused, the record untouched
    before = target.read_bytes()
    assert main([*base, "--out", str(tmp_path / "cut"), "--steps", "6"]) == 2
    err = capsys.readouterr().err
    assert "made with other settings (steps 4 there, 6 here)" in err
    assert target.read_bytes() == before


def test_a_model_keeps_its_colour_whichever_models_the_figure_holds():
    from analysis.figures import classify_figure

    def curves(models):
        return pd.DataFrame([{"model": m, "split": s, "step": st, "mean": 0.5, "sd": 0.1,
                              "runs": 2} for m in models for s in ("train", "val")
                             for st in (0, 10)])

    def colours(fig):
        return {line.get_label(): line.get_color() for line in fig.axes[0].get_lines()}

    # the report passes the record's order, so a panel holding only some models keeps theirs
    order = ["inception-s", "inception-tactile"]
    both = colours(classify_figure(curves(order), order))
    alone = colours(classify_figure(curves(["inception-tactile"]), order))
    assert both["inception-tactile"] == alone["inception-tactile"]
    assert both["inception-tactile"] != both["inception-s"]
    # without an order the colours follow the curves' own order
    assert colours(classify_figure(curves(["inception-tactile"])))["inception-tactile"] == \
        both["inception-s"]


# --------------------------------------------------------------------------- refused options


@pytest.mark.parametrize(("option", "argv", "message"), [
    ("--models", ["--models", "inception-x"], "unknown inception-x (known: inception-s,"),
    ("--models", ["--models", ","], "no model given"),
    ("--models", ["--models", "inception-s,inception-s"], "inception-s given more than once"),
    ("--imagenet-weights", ["--models", "inception-pt"],
     "inception-pt needs a local ImageNet weights file"),
    ("--imagenet-weights", ["--imagenet-weights", "{tmp}/missing.pth"],
     "missing.pth: no such file"),
    ("--imagenet-weights", ["--models", "inception-pt", "--imagenet-weights", "{file}"],
     "a-file.txt: not a readable torch state dict"),  # exists, but does not load
    ("--trunk", ["--models", "inception-tactile", "--trunk", "{tmp}/missing.pt"],
     "missing.pt: no such file (packaged trunks: tactile-v1"),
    ("--trunk", ["--models", "inception-tactile", "--trunk", "{file}"],
     "a-file.txt: not a tart trunk file"),
    ("--replay", ["--replay", "{tmp}/no/such/dir"], "no/such/dir: no such folder"),
    ("--catalogue", ["--catalogue", "{tmp}/fabrics.yaml"], "no such catalogue file"),
    ("--fabrics", ["--fabrics", "F01,F99"], "not in the catalogue: F99"),
    ("--runs", ["--runs", "0"], "--runs must be at least 1 (got 0)"),
    ("--train", ["--train", "0"], "--train must be at least 1 (got 0)"),
    ("--val", ["--val", "-2"], "--val must be at least 1 (got -2)"),
    ("--steps", ["--steps", "1.5"], "expected a whole number, got '1.5'"),
    ("--eval-every", ["--eval-every", "0"], "--eval-every must be at least 1"),
    ("--input-size", ["--input-size", "96"], "expected ROWSxCOLS, e.g. 96x128, got '96'"),
    ("--input-size", ["--models", "inception-s", "--input-size", "40x64"],
     "must be at least 48x48 (Inception's stem), got 40x64"),
    ("--input-size", ["--input-size", "64x96"], "inception-ri (Inception-v3) needs at least 75x75"),
    ("--device", ["--device", "tpu"], "expected 'cpu' or 'cuda', got 'tpu'"),
    ("--threads", ["--threads", "0"], "--threads must be at least 1 (got 0)"),
    ("--seed", ["--seed", "-1"], "--seed must be at least 0 (got -1)"),
    ("--seed", ["--seed", "x"], "expected a whole number, got 'x'"),
    ("--cache-dir", ["--cache-dir", "{file}"], "a-file.txt: is a file, not a folder"),
])
def test_every_bad_classify_option_is_one_line_before_any_work(tmp_path, capsys, monkeypatch,
                                                                option, argv, message):
    import robot.training.classify_experiment
    from tart.cli import main

    def no_work(*args, **kwargs):
        raise AssertionError("the experiment started before the options were checked")

    monkeypatch.setattr(robot.training.classify_experiment, "run_classification", no_work)
    file = tmp_path / "a-file.txt"
    file.write_text("not a folder\n")
    argv = [a.format(tmp=tmp_path, file=file) for a in argv]
    out = tmp_path / "data"
    assert main(["robot", "classify", "--out", str(out), "--no-progress", *argv]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith(f"tart: error: {option}") and message in err[0], err[0]
    assert captured.out == "" and not out.exists()


@pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has a CUDA device")
def test_classify_on_cuda_without_a_gpu_is_refused_before_any_work(tmp_path, capsys):
    from tart.cli import main

    out = tmp_path / "data"
    assert main(["robot", "classify", "--out", str(out), "--models", "inception-s",
                 "--device", "cuda", "--no-progress"]) == 2
    assert capsys.readouterr().err == ("tart: error: --device cuda: PyTorch sees no CUDA "
                                       "device (use --device cpu)\n")
    assert not out.exists()


def test_inception_pt_without_its_weights_is_refused_at_once(tmp_path, capsys):
    # the case: it was still running after 120 s and had made the folder
    import time

    from tart.cli import main

    out = tmp_path / "data"
    started = time.perf_counter()
    assert main(["robot", "classify", "--out", str(out), "--models", "inception-pt"]) == 2
    assert time.perf_counter() - started < 10
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["tart: error: --imagenet-weights: inception-pt needs a local ImageNet weights "
                   "file (torchvision's inception_v3 state dict; nothing is downloaded)"]
    assert not out.exists()


def test_classify_names_a_replay_folder_without_recordings(tmp_path, capsys):
    from tart.cli import main

    (tmp_path / "lab").mkdir()
    out = tmp_path / "data"
    assert main(["robot", "classify", "--out", str(out), "--replay", str(tmp_path / "lab"),
                 *SMALL]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"tart: error: --replay: {tmp_path / 'lab'}: ")
    assert not out.exists()


def test_classify_refuses_a_file_as_its_data_folder(tmp_path, capsys):
    from tart.cli import main

    out = tmp_path / "data"
    out.write_text("a file\n")
    assert main(["robot", "classify", "--out", str(out), "--models", "inception-s"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"tart: error: --out: {out}: is a file, not a folder"]
    assert out.read_text() == "a file\n"


# --------------------------------------------------------------------------- to the plateau


def test_the_plateau_rule_stops_after_patience_evaluations_without_a_new_best():
    from robot.training.classify_experiment import plateau_reached

    # by hand: the best rises to 0.75 at evaluation 2; evaluations 3, 4, 5 do not pass
    # it (a tie is no gain), so with patience 3 the run stops at evaluation 5
    assert plateau_reached([0.25, 0.5, 0.75, 0.75, 0.7, 0.75, 0.9], 3) == 5
    # a new best at evaluation 4 starts the count again: 5, 6, 7 end it
    assert plateau_reached([0.25, 0.5, 0.75, 0.7, 0.8, 0.8, 0.8, 0.79], 3) == 7
    assert plateau_reached([0.25, 0.5, 0.75, 0.7, 0.8, 0.8], 3) is None
    # step 0 sets the first best: a curve that never rises stops after patience more
    assert plateau_reached([0.5, 0.25, 0.25], 2) == 2


TINY = ClassifySettings(train_per_fabric=2, val_per_fabric=3, steps=40, eval_every=2,
                        batch_size=4, input_size=(48, 64), runs=1, seed=0, patience=2)


def _tiny_touches():
    return classification_touches(GratingSensor(), list(FREQUENCIES), 2, 3, seed=0)


def test_a_run_to_its_plateau_stops_where_the_rule_says(monkeypatch):
    from robot.training import classify_experiment as ce

    # the validation accuracy a run sees, evaluation by evaluation, is fixed here so that
    # the rule's stop is known: best 2/9 at step 4, then three evaluations without a gain
    curve = iter([1 / 9, 1 / 9, 2 / 9, 2 / 9, 1 / 9, 2 / 9, 5 / 9, 5 / 9])
    monkeypatch.setattr(ce, "_accuracy", lambda net, x, y: next(curve) if len(y) == 9 else 0.5)
    torch.set_num_threads(1)
    train, val = _tiny_touches()
    record = ce.train_classifier("inception-s", train, val, TINY.model_copy(
        update={"patience": 3}), 0)
    steps = sorted(record["step"].unique())
    # evaluations at steps 0, 2, 4, 6, 8, 10: best 2/9 first reached at step 4, and
    # steps 6, 8, 10 bring nothing more (2/9 is no gain, 1/9 and 2/9 neither)
    assert steps == [0, 2, 4, 6, 8, 10]
    curve = iter([1 / 9] * 3)
    without = ce.train_classifier("inception-s", train, val, TINY.model_copy(
        update={"patience": None, "steps": 4}), 0)
    assert sorted(without["step"].unique()) == [0, 2, 4]  # no rule: every step asked for


def test_a_run_cut_short_resumes_from_its_checkpoint_with_the_same_record(tmp_path,
                                                                         monkeypatch):
    from robot.training import classify_experiment as ce

    torch.set_num_threads(1)
    train, val = _tiny_touches()
    settings = TINY.model_copy(update={"patience": 1000, "steps": 12})
    whole = ce.train_classifier("inception-s", train, val, settings, 0)
    checkpoint = tmp_path / "checkpoints" / "inception-s-run0.pt"

    class CutError(Exception):
        pass

    seen = []

    def cut_at_step_8(step, accuracy):
        seen.append(step)
        if step == 8:
            raise CutError

    with pytest.raises(CutError):
        ce.train_classifier("inception-s", train, val, settings, 0, checkpoint=checkpoint,
                            checkpoint_every_s=0.0, on_eval=cut_at_step_8)
    assert checkpoint.is_file()  # saved at step 6, the last evaluation before the cut
    resumed_steps = []
    resumed = ce.train_classifier("inception-s", train, val, settings, 0, checkpoint=checkpoint,
                                  checkpoint_every_s=0.0,
                                  on_eval=lambda step, acc: resumed_steps.append(step))
    assert resumed_steps == [8, 10, 12]  # steps 0-6 were not trained again
    pd.testing.assert_frame_equal(resumed, whole)
    assert not checkpoint.exists()  # the finished run needs it no more
    # a checkpoint of other settings is not this run's: the run starts from step 0
    with pytest.raises(CutError):
        ce.train_classifier("inception-s", train, val, settings, 0, checkpoint=checkpoint,
                            checkpoint_every_s=0.0, on_eval=cut_at_step_8)
    again = []
    ce.train_classifier("inception-s", train, val, settings.model_copy(update={"lr": 0.01}), 0,
                        checkpoint=checkpoint, on_eval=lambda step, acc: again.append(step))
    assert again[0] == 0


def test_until_plateau_is_checked_and_refused_in_one_line(tmp_path, capsys):
    from tart.cli import main

    out = tmp_path / "data"
    assert main(["robot", "classify", "--out", str(out), "--until-plateau", "0",
                 "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["tart: error: --until-plateau must be at least 1 (got 0)"]
    assert not out.exists()
