"""Pretraining a trunk: the objectives, the probe, the filter bank, the command."""

from __future__ import annotations

import hashlib
import json
import math

import numpy as np
import pytest
import torch
from scipy import stats

from robot.model.filterbank import FilterBankNet, gabor_bank
from robot.training.pretrain import PretrainSettings, load_trunk, nt_xent, pretrain, save_trunk
from robot.training.probe import (
    fabric_jackknife_se,
    paired_fabric_test,
    probe_accuracy,
    probe_trials,
)
from robot.training.representations import embed, make_trunk
from robot.training.touchset import TouchSet, pooled


def grating_touchset(frequencies=(0.06, 0.09, 0.13, 0.19, 0.27, 0.38), per_fabric=6, seed=0):
    """'Fabrics' that differ in stripe frequency, touched at random orientation and phase
    (pooled 120 x 160 images, as a TouchSet stores them)."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:240, 0:320]
    images, fabrics = [], []
    for f, freq in enumerate(frequencies):
        for _ in range(per_fabric):
            angle, phase = rng.uniform(0, np.pi), rng.uniform(0, 2 * np.pi)
            wave = np.sin(2 * np.pi * freq * (xx * np.cos(angle) + yy * np.sin(angle)) + phase)
            img = (128 + 90 * wave[..., None] + rng.normal(0, 6, (240, 320, 3))).clip(0, 255)
            images.append(pooled(img.astype(np.uint8)))
            fabrics.append(f"G{f}")
    return TouchSet(np.stack(images), tuple(fabrics), ("grating",) * len(fabrics),
                    np.full((120, 160, 3), 128.0, np.float32))


def test_nt_xent_matches_its_formula_for_orthogonal_pairs():
    # three pairs, each pair one unit vector, the pairs orthogonal: every row's positive
    # has cosine 1, its four negatives cosine 0, so the loss is log(e^(1/t) + 4) - 1/t
    z = torch.eye(3)[[0, 1, 2, 0, 1, 2]]
    t = 0.5
    assert float(nt_xent(z, t)) == pytest.approx(math.log(math.exp(2.0) + 4.0) - 2.0, abs=1e-6)
    with pytest.raises(ValueError):
        nt_xent(torch.eye(3), t)


def test_probe_is_at_chance_without_signal_and_perfect_with_it():
    rng = np.random.default_rng(1)
    fabrics = np.repeat(np.arange(8), 4)
    # the trials of one probe share its 32 touches, so chance is checked over 60
    # independent pools of noise: mean accuracy 0.25, SE about 0.43 / sqrt(60 * 20) + the
    # pools' spread; 0.25 +- 0.06 is more than 4 SE
    accuracy = [probe_accuracy(rng.standard_normal((32, 10)), fabrics, shots=2, trials=20,
                               seed=s)["accuracy"].item() for s in range(60)]
    assert abs(np.mean(accuracy) - 0.25) < 0.06
    signal = np.eye(8)[fabrics] * 3 + 0.3 * rng.standard_normal((32, 8))
    result = probe_accuracy(signal, fabrics, shots=1, trials=200, seed=0)
    assert result["accuracy"].item() == 1.0 and result["se"].item() == 0.0
    assert result["fabrics"].item() == 8


def jackknife_by_hand(hits: np.ndarray, members: list[set], names: list) -> float:
    """The docstring's estimator written out with loops: V_J less the trials' surplus noise."""
    k, n = len(names), len(hits)
    kept = [[f not in m for m in members] for f in names]
    out = np.array([hits[row].mean() for row in map(np.array, kept)])
    v_j = (k - 1) / k * np.sum((out - out.mean()) ** 2)
    w = np.array([[float(x) / sum(row) for x in row] for row in kept])
    g = (k - 1) / k * sum(np.sum((w[f] - w.mean(axis=0)) ** 2) for f in range(k))
    s2 = hits.var(ddof=1)
    return float(np.sqrt(max(v_j - (g - 1 / n) * s2, s2 / n)))


def test_probe_standard_error_is_the_jackknife_over_fabrics():
    # a planted outcome: fabric 0's touches are noise, the other four fabrics are perfectly
    # separable, so the trials' success depends on which fabrics they draw; the SE (worked
    # out here from its definition) then exceeds the SE of 300 independent trials
    rng = np.random.default_rng(5)
    fabrics = np.repeat(np.arange(5), 3)
    features = np.eye(5)[fabrics] * 5.0
    features[fabrics == 0] = rng.standard_normal((3, 5)) * 5.0
    plan = probe_trials(fabrics, shots=1, trials=300, seed=2)
    result = probe_accuracy(features, fabrics, shots=1, trials=300, seed=2).iloc[0]
    hits = []
    for comparison, reference, match in plan:
        z = (features - features.mean(0)) / (features.std(0) + 1e-9)
        c = z[comparison[:, 0]] / np.linalg.norm(z[comparison[:, 0]], axis=1, keepdims=True)
        hits.append(np.argmax(c @ (z[reference] / np.linalg.norm(z[reference]))) == match)
    hits = np.array(hits, dtype=float)
    members = [set(fabrics[c[:, 0]]) for c, _, _ in plan]
    assert result.accuracy == pytest.approx(hits.mean())
    assert result.se == pytest.approx(jackknife_by_hand(hits, members, list(range(5))))
    assert result.se > np.sqrt(result.accuracy * (1 - result.accuracy) / 300)


def shared_fabric_trials(rng, fabric_sd: float, trials: int = 200, k: int = 8):
    """Trials of 4 of ``k`` fabrics whose success depends on the fabrics' drawn effects."""
    effect = rng.normal(0.0, fabric_sd, k)
    members = np.argsort(rng.random((trials, k)), axis=1)[:, :4]  # 4 distinct fabrics
    p = 1 / (1 + np.exp(-(1.5 + 2 * effect[members].mean(axis=1))))
    return (rng.random(trials) < p).astype(float), [set(m.tolist()) for m in members]


@pytest.mark.parametrize("fabric_sd", [0.5, 1.0])
def test_the_fabric_se_is_the_spread_of_the_mean_over_fabrics_of_the_family(fabric_sd):
    # new fabrics of the family are drawn every repetition: the SE should be the SD of the
    # mean over repetitions, which with fabric effects is 2-4 times the SE of independent
    # trials; leaving out one of 8 fabrics drops half the trials, so the plain jackknife
    # counts the trials' own noise about 7 times (1.4x the true SD at fabric_sd 0.5)
    rng = np.random.default_rng(11)
    runs = [shared_fabric_trials(rng, fabric_sd) for _ in range(300)]
    means = np.array([hits.mean() for hits, _ in runs])
    se = np.array([fabric_jackknife_se(hits, members) for hits, members in runs])
    independent = np.array([hits.std(ddof=1) / np.sqrt(len(hits)) for hits, _ in runs])
    assert means.std() > 2 * independent.mean()
    assert se.mean() == pytest.approx(means.std(), rel=0.15)


def test_without_fabric_effects_the_fabric_se_stays_near_the_independent_se():
    rng = np.random.default_rng(12)
    runs = [shared_fabric_trials(rng, 0.0) for _ in range(300)]
    means = np.array([hits.mean() for hits, _ in runs])
    se = np.array([fabric_jackknife_se(hits, members) for hits, members in runs])
    assert means.std() <= se.mean() < 1.6 * means.std()  # the plain jackknife: ~2.5x


def test_probe_reference_touch_is_never_a_comparison_touch():
    fabrics = np.repeat(np.arange(5), 3)
    for comparison, reference, match in probe_trials(fabrics, shots=2, trials=100, seed=3):
        assert reference not in comparison.ravel()
        assert fabrics[reference] == fabrics[comparison[match, 0]]
        assert len({fabrics[r[0]] for r in comparison}) == 4


def test_gabor_filters_ignore_a_uniform_image_and_a_rotation_keeps_the_statistics():
    for part in gabor_bank():
        assert float(part.sum(dim=(1, 2, 3)).abs().max()) < 1e-5  # zero mean: no DC response
    net = FilterBankNet(dropout=0.0)
    flat = torch.zeros(1, 3, 72, 96)
    assert float(net.statistics(flat).abs().max()) < 1e-4
    yy, xx = torch.meshgrid(torch.arange(72.0), torch.arange(96.0), indexing="ij")

    def grating(freq, angle_deg):
        a = math.radians(angle_deg)
        return torch.sin(2 * math.pi * freq * (xx * math.cos(a) + yy * math.sin(a))).expand(
            1, 3, 72, 96)

    base = net.statistics(grating(0.2, 10.0))
    turned = net.statistics(grating(0.2, 10.0 + 45.0))  # a multiple of 180 / 8 degrees
    other = net.statistics(grating(0.08, 10.0))
    assert float((base - turned).norm()) < 0.25 * float((base - other).norm())


def test_pretraining_learns_and_is_reproducible():
    touches = grating_touchset()
    settings = PretrainSettings(objective="simclr", background=True, steps=25, batch_fabrics=6,
                                lr=2e-3, input_size=(48, 64), seed=4)
    torch.set_num_threads(1)
    model = pretrain(touches, settings)
    chance = math.log(2 * 6 - 1)  # NT-Xent of embeddings that say nothing: log(2n - 1)
    assert np.mean(model.losses[-5:]) < 0.7 * chance, model.losses
    again = pretrain(touches, settings.model_copy(update={"steps": 3}))
    same = pretrain(touches, settings.model_copy(update={"steps": 3}))
    for (name, a), b in zip(again.net.state_dict().items(), same.net.state_dict().values(),
                            strict=True):
        assert torch.equal(a, b), name


def test_supervised_pretraining_learns_the_fabrics():
    touches = grating_touchset()
    settings = PretrainSettings(objective="supervised", background=False, steps=25,
                                batch_fabrics=6, lr=2e-3, input_size=(48, 64), seed=2)
    torch.set_num_threads(1)
    model = pretrain(touches, settings)
    assert np.mean(model.losses[-5:]) < 0.7 * math.log(6), model.losses


def test_a_saved_trunk_loads_with_its_card_and_hash(tmp_path):
    # a subset, as the leave-one-family-out benchmark makes: its names must stay plain str,
    # or the card would hold numpy scalars that a weights-only load refuses
    touches = grating_touchset(per_fabric=2)
    touches = touches.subset(np.asarray(touches.fabrics) != "G5")
    model = pretrain(touches, PretrainSettings(steps=1, batch_fabrics=3, input_size=(48, 64)))
    card = save_trunk(model, tmp_path / "trunk.pt", command="tart robot pretrain --steps 1")
    data = (tmp_path / "trunk.pt").read_bytes()
    assert card["sha256"] == hashlib.sha256(data).hexdigest()
    assert json.loads((tmp_path / "trunk.json").read_text())["sha256"] == card["sha256"]
    assert card["objective"] == "simclr" and card["settings"]["seed"] == 0
    net = make_trunk(tmp_path / "trunk.pt")
    # float16 storage: the loaded weights equal the trained ones to half precision
    trained = model.net.state_dict()["Mixed_6e.branch1x1.conv.weight"]
    loaded = net.state_dict()["Mixed_6e.branch1x1.conv.weight"]
    assert torch.allclose(trained, loaded, atol=1e-3, rtol=1e-3)
    features = embed(net, touches, background=True, input_size=(48, 64), rotations=2)
    assert features.shape == (len(touches), 768) and np.isfinite(features).all()
    (tmp_path / "bad.pt").write_bytes(b"not torch")
    from robot.model.inception import ModelError

    with pytest.raises(ModelError, match=r"bad\.pt: not a tart trunk file"):
        load_trunk(make_trunk("random"), tmp_path / "bad.pt")


def test_synthetic_touchset_renders_every_fabric_with_its_family(tmp_path):
    from robot.fabrics.sampler import random_catalogue
    from robot.training.touchset import synthetic_touchset

    catalogue = random_catalogue(["leno", "woven"], per_structure=1, seed=3)
    touches = synthetic_touchset(catalogue, touches_per_fabric=2, seed=0,
                                 cache_dir=tmp_path / "cache")
    assert touches.images.shape == (4, 120, 160, 3)
    assert touches.fabrics == ("leno0000", "leno0000", "woven0000", "woven0000")
    assert touches.families == ("mesh", "mesh", "woven", "woven")
    assert not np.array_equal(touches.images[0], touches.images[1])  # two poses
    # the no-contact frame has the gel's shading but no texture: its pixel-to-pixel change
    # is far below any touch's
    def roughness(image):
        return np.abs(np.diff(image, axis=1)).mean()

    assert roughness(touches.background) < 0.25 * min(roughness(i) for i in touches.images)
    touches.save(tmp_path / "set.npz")
    again = TouchSet.load(tmp_path / "set.npz")
    assert again.fabrics == touches.fabrics
    assert np.allclose(again.images, touches.images, atol=0.25)  # stored as float16


def test_tart_robot_pretrain_on_a_labs_recordings(tmp_path, capsys):
    from PIL import Image

    from tart.cli import main

    yy, xx = np.mgrid[0:240, 0:320]
    for f, freq in enumerate((0.06, 0.13, 0.27)):
        (tmp_path / "lab" / f"L{f}").mkdir(parents=True)
        for s in range(3):
            wave = np.sin(2 * np.pi * freq * (xx * np.cos(s) + yy * np.sin(s)))
            Image.fromarray((128 + 90 * wave[..., None].repeat(3, -1)).astype(np.uint8)).save(
                tmp_path / "lab" / f"L{f}" / f"{s:03d}.png")
    out = tmp_path / "trunk.pt"
    args = ["robot", "pretrain", "--out", str(out), "--replay", str(tmp_path / "lab"),
            "--fabrics-per-structure", "0", "--steps", "2", "--batch-fabrics", "2",
            "--threads", "1", "--no-progress"]
    assert main(args) == 0
    printed = capsys.readouterr().out
    card = json.loads(out.with_suffix(".json").read_text())
    assert card["families"] == ["lab"] and card["fabrics"] == 3 and card["touches"] == 9
    assert card["replay"] == str(tmp_path / "lab") and card["objective"] == "simclr"
    assert card["command"].startswith("tart robot pretrain --out")
    assert f"sha256 {card['sha256'][:12]}" in printed
    # a second run refuses to overwrite; a bad count is one line, exit 2
    assert main(args) == 2
    assert "exists; pass --force" in capsys.readouterr().err
    assert main([*args, "--force", "--steps", "0"]) == 2
    assert "--steps must be at least 1" in capsys.readouterr().err


def test_a_pretrained_trunk_is_the_frozen_trunk_of_a_trial(tmp_path):
    from robot.model.inception import ModelError
    from robot.model.learner import Learner, LearnerSettings

    touches = grating_touchset(per_fabric=2)
    model = pretrain(touches, PretrainSettings(steps=1, batch_fabrics=3, input_size=(48, 64),
                                               background=True))
    save_trunk(model, tmp_path / "trunk.pt")
    settings = LearnerSettings(weights=str(tmp_path / "trunk.pt"), input_size=(48, 64),
                               rotations=2, reference_copies=2, mc_samples=4,
                               epochs_initial=2)
    frame = np.full((240, 320, 3), 128, np.uint8)
    learner = Learner(settings, seed=0, background=lambda: frame)
    trunk = {k: v.clone() for k, v in learner.net.state_dict().items() if not k.startswith("fc.")}
    rng = np.random.default_rng(0)
    for platform in range(5):
        learner.observe(platform, rng.integers(0, 255, (240, 320, 3), dtype=np.uint8))
    fc_before = learner.net.fc.weight.clone()
    learner.update(2)
    probs = learner.predict()
    assert probs.shape == (4, 2, 4) and np.allclose(probs.sum(-1), 1.0)
    assert not torch.equal(fc_before, learner.net.fc.weight)  # the head trained ...
    for name, value in learner.net.state_dict().items():  # ... the trunk, stats too, did not
        if name in trunk:
            assert torch.equal(trunk[name], value), name
    # a background-subtracted trunk on a sensor without a no-contact frame: one clear error
    with pytest.raises(ModelError, match="background-subtracted touches"):
        Learner(settings, seed=0, background=lambda: None)


# --------------------------------------------------------------------------- refused options

ALL_FAMILIES = "ALL"  # stands for --exclude-family given for every family


@pytest.mark.parametrize(("option", "argv", "message"), [
    ("--objective", ["--objective", "byol"], "expected 'simclr' or 'supervised', got 'byol'"),
    ("--exclude-family", ["--exclude-family", "tartan"], "unknown family tartan"),
    ("--exclude-family", [ALL_FAMILIES], "leaves no family to pretrain on"),
    ("--fabrics-per-structure", ["--fabrics-per-structure", "-1"], "must be at least 0"),
    ("--fabrics-per-structure", ["--fabrics-per-structure", "0"], "give recordings (--replay)"),
    ("--touches", ["--touches", "1"], "must be at least 2 (got 1)"),
    ("--replay", ["--replay", "{tmp}/no/such/dir"], "no/such/dir: no such folder"),
    ("--replay", ["--replay", "{file}"], "a-file.txt: not a folder"),
    ("--steps", ["--steps", "0"], "--steps must be at least 1 (got 0)"),
    ("--steps", ["--steps", "ten"], "expected a whole number, got 'ten'"),
    ("--batch-fabrics", ["--batch-fabrics", "1"], "must be at least 2 (got 1)"),
    ("--seed", ["--seed", "-1"], "must be at least 0 (got -1)"),
    ("--threads", ["--threads", "0"], "must be at least 1 (got 0)"),
    ("--cache-dir", ["--cache-dir", "{file}"], "a-file.txt: is a file, not a folder"),
])
def test_every_bad_pretrain_option_is_one_line_before_any_work(tmp_path, capsys, monkeypatch,
                                                                option, argv, message):
    import robot.training.touchset
    from robot.fabrics.catalogue import FAMILIES
    from tart.cli import main

    def no_work(*args, **kwargs):
        raise AssertionError("touches were read or rendered before the options were checked")

    for name in ("synthetic_touchset", "replay_touchset"):
        monkeypatch.setattr(robot.training.touchset, name, no_work)
    file = tmp_path / "a-file.txt"
    file.write_text("not a folder\n")
    if argv == [ALL_FAMILIES]:
        argv = [a for family in FAMILIES for a in ("--exclude-family", family)]
    argv = [a.format(tmp=tmp_path, file=file) for a in argv]
    out = tmp_path / "trunk.pt"
    assert main(["robot", "pretrain", "--out", str(out), "--no-progress", *argv]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith(f"tart: error: {option}") and message in err[0], err[0]
    assert captured.out == ""  # nothing rendered, nothing announced
    assert not out.exists() and not out.with_suffix(".json").exists()


def test_pretrain_refuses_a_missing_replay_folder_before_rendering_a_fabric(tmp_path, capsys):
    # the case: with 24 fabrics per structure it rendered 216 fabrics first
    import time

    from tart.cli import main

    out = tmp_path / "trunk.pt"
    started = time.perf_counter()
    assert main(["robot", "pretrain", "--out", str(out), "--replay", "no/such/dir",
                 "--no-progress"]) == 2
    assert time.perf_counter() - started < 10  # rendering alone took minutes
    captured = capsys.readouterr()
    assert captured.err == "tart: error: --replay: no/such/dir: no such folder\n"
    assert "rendering" not in captured.out and not out.exists()


def test_pretrain_reads_the_recordings_before_rendering_and_names_a_bad_data_set(tmp_path,
                                                                                capsys):
    from tart.cli import main

    (tmp_path / "lab").mkdir()  # a folder, but no recordings in it
    out = tmp_path / "trunk.pt"
    assert main(["robot", "pretrain", "--out", str(out), "--replay", str(tmp_path / "lab"),
                 "--no-progress"]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith(f"tart: error: --replay: {tmp_path / 'lab'}: no images match")
    assert len(captured.err.splitlines()) == 1
    assert "rendering" not in captured.out and not out.exists()


def test_pretrain_refuses_a_folder_as_its_output_file(tmp_path, capsys):
    from tart.cli import main

    folder = tmp_path / "trunks"
    folder.mkdir()
    assert main(["robot", "pretrain", "--out", str(folder), "--force", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"tart: error: --out: {folder}: is a folder")
    assert list(folder.iterdir()) == []


def test_the_paired_fabric_test_by_hand():
    # family A: fabrics a, b, c; B: x, y, z; three layouts each. Leaving a fabric out of
    # A leaves one trial: d = 0, 1, 1, so V_J = 2/3 ((2/3)^2 + 2 (1/3)^2) = 4/9; each
    # leave-out's weights are one-hot, ||w_f - mean w||^2 = 2/3, G = 2/3 * 3 * 2/3 = 4/3;
    # s^2 = 1/3, so V = 4/9 - (4/3 - 1/3) / 3 = 1/9 (= s^2 / N, the floor); B (d = 0, 0, -1)
    # alike
    result = paired_fabric_test([1, 0, 1, 0, 0, -1],
                                [{"a", "b"}, {"b", "c"}, {"a", "c"},
                                 {"x", "y"}, {"y", "z"}, {"x", "z"}],
                                ["A", "A", "A", "B", "B", "B"])
    assert result["difference"] == pytest.approx((2 / 3 - 1 / 3) / 2)
    assert result["se"] == pytest.approx(np.sqrt(1 / 9 + 1 / 9) / 2)
    # Satterthwaite: (2/9)^2 / (2 * (1/9)^2 / 2) = 4
    assert result["df"] == pytest.approx(4.0)
    t = (1 / 6) / (np.sqrt(2) / 6)
    assert result["t"] == pytest.approx(t)
    assert result["p"] == pytest.approx(2 * stats.t.sf(t, 4))
    assert (result["groups"], result["trials"]) == (2, 6)


def test_the_paired_fabric_test_keeps_its_level_and_finds_a_real_difference():
    rng = np.random.default_rng(13)

    def families(gain: float) -> float:
        d, members, groups = [], [], []
        for family in range(5):
            effect = rng.normal(0.0, 0.5, 8)
            chosen = np.argsort(rng.random((200, 8)), axis=1)[:, :4]
            p = 1 / (1 + np.exp(-(1.5 + 2 * effect[chosen].mean(axis=1))))
            d.extend((rng.random(200) < p + gain).astype(float)
                     - (rng.random(200) < p).astype(float))
            members.extend({f"{family}-{i}" for i in m} for m in chosen)
            groups.extend([family] * 200)
        return paired_fabric_test(d, members, groups)["p"]

    null = np.array([families(0.0) for _ in range(100)])
    assert np.mean(null < 0.05) <= 0.05 + 2 * np.sqrt(0.05 * 0.95 / 100)
    better = np.array([families(0.08) for _ in range(40)])  # 8 points on ~0.8 accuracy
    assert np.mean(better < 0.05) > 0.5
