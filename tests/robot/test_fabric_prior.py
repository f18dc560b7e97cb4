"""``tart robot prior``: its refusals, and a prior it writes that a plda learner learns with."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robot.training.touchset import TouchSet, pooled

FREQUENCIES = (0.05, 0.075, 0.1, 0.125, 0.15, 0.175)  # cycles per pixel


def grating(frequency: float, tilt: float, rng: np.random.Generator) -> np.ndarray:
    """A 240 x 320 grating, its own frequency and tilt, a random phase and pixel noise."""
    rows, cols = np.mgrid[0:240, 0:320]
    angle = tilt + rng.normal(0, 0.05)
    phase = 2 * np.pi * frequency * (cols * np.cos(angle) + rows * np.sin(angle))
    grey = 128 + 80 * np.sin(phase + rng.uniform(0, 2 * np.pi)) + rng.normal(0, 6, rows.shape)
    return np.repeat(np.clip(grey, 0, 255).astype(np.uint8)[..., None], 3, axis=2)


def grating_touchset(families=("woven", "knit", "pile"), fabrics=4, touches=5, seed=0):
    """Fabrics as gratings: family ``j``'s fabric ``i`` has a frequency and a tilt of its own."""
    rng = np.random.default_rng(seed)
    images, names, kinds = [], [], []
    for j, family in enumerate(families):
        for i in range(fabrics):
            for _ in range(touches):
                images.append(pooled(grating(FREQUENCIES[i], 0.5 * j, rng)))
                names.append(f"{family}{i}")
                kinds.append(family)
    return TouchSet(np.stack(images), tuple(names), tuple(kinds),
                    np.full((120, 160, 3), 128.0, dtype=np.float32))


@pytest.mark.parametrize(("argv", "option", "message"), [
    (["--trunk", "no/such/trunk.pt"], "--trunk", "no such trunk file"),
    (["--exclude-family", "lace"], "--exclude-family", "unknown family lace (known: woven"),
    (["--exclude-family", "woven", "--exclude-family", "knit", "--exclude-family", "pile",
      "--exclude-family", "nonwoven"], "--exclude-family", "leaves fewer than two families"),
    (["--touches", "4"], "--touches", "must be at least 5 (got 4)"),
    (["--fabrics-per-structure", "3"], "--fabrics-per-structure", "must be at least 4"),
    (["--rotations", "0"], "--rotations", "must be at least 1 (got 0)"),
    (["--out", "{tmp}"], "--out", "is a folder"),
    (["--out", "{file}"], "--out", "exists; pass --force to overwrite it"),
])
def test_every_bad_prior_option_is_one_line_before_any_work(tmp_path, capsys, monkeypatch,
                                                              argv, option, message):
    import robot.training.fabric_prior
    from tart.cli import main

    def no_work(*args, **kwargs):
        raise AssertionError("touches were rendered before the options were checked")

    monkeypatch.setattr(robot.training.fabric_prior, "prior_touchset", no_work)
    file = tmp_path / "old.prior.npz"
    file.write_bytes(b"old")
    argv = [a.format(tmp=tmp_path, file=file) for a in argv]
    if "--out" not in argv:  # not the packaged trunk's prior, which exists
        argv += ["--out", str(tmp_path / "new.prior.npz")]
    assert main(["robot", "prior", *argv]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith(f"tart: error: {option}") and message in err[0], err[0]
    assert captured.out == ""
    assert file.read_bytes() == b"old"


@pytest.mark.slow
def test_a_prior_written_by_the_command_is_one_a_plda_learner_learns_with(
        tmp_path, capsys, monkeypatch):
    import robot.training.fabric_prior as fabric_prior
    from robot.model.learner import LearnerSettings, make_learner
    from robot.model.plda import FabricPrior, PldaLearner
    from robot.model.trunks import trunk_path
    from tart.cli import main

    # the prior's touches: gratings instead of rendered fabrics (the command's own path
    # otherwise), a small grid to choose from
    monkeypatch.setattr(fabric_prior, "prior_touchset",
                        lambda *args, **kwargs: grating_touchset())
    monkeypatch.setattr(fabric_prior, "DIMS", (4, 8))
    monkeypatch.setattr(fabric_prior, "SHRINKAGE", (0.3,))
    monkeypatch.setattr(fabric_prior, "NU", (8.0, math.inf))
    monkeypatch.setattr(fabric_prior, "SPREAD", (1.0, 4.0))
    trunk = tmp_path / "trunk.pt"
    trunk.write_bytes(trunk_path("tactile-v1").read_bytes())
    assert main(["robot", "prior", "--trunk", str(trunk), "--rotations", "2",
                 "--exclude-family", "mesh", "--threads", "1"]) == 0
    out = capsys.readouterr().out
    prior = FabricPrior.load(tmp_path / "trunk.prior.npz")  # beside the trunk
    assert prior.dims in (4, 8) and prior.nu in (8.0, math.inf) and prior.spread in (1, 4)
    card = prior.card
    assert card["rotations"] == 2 and card["excluded_families"] == ["mesh"]
    assert card["families"] == ["knit", "pile", "woven"] and card["touches"] == 60
    assert "chosen by leaving each of 3 families out" in out
    # a plda learner on that trunk tells four new gratings apart from two touches each
    settings = LearnerSettings(name="plda", weights=str(trunk), rotations=2, mc_samples=40)
    rng = np.random.default_rng(5)
    right = 0
    for trial, match in enumerate((1, 3, 4, 2)):
        learner = make_learner(settings, seed=trial, background=lambda: np.full(
            (240, 320, 3), 128, np.uint8))
        assert isinstance(learner, PldaLearner)
        frequencies = FREQUENCIES[2:]  # fabrics the prior never saw, at a tilt of their own
        learner.observe(0, grating(frequencies[match - 1], 1.2, rng))
        for platform in (1, 2, 3, 4, 1, 2, 3, 4):
            learner.observe(platform, grating(frequencies[platform - 1], 1.2, rng))
        learner.update(0)
        probs = learner.predict()
        assert probs.shape == (40, 1, 4)
        np.testing.assert_allclose(probs.sum(axis=-1), 1.0)
        right += int(np.argmax(probs.mean(axis=(0, 1)))) + 1 == match
    assert right >= 3
    # another rotation count than the prior's is refused, naming both
    with pytest.raises(Exception, match="fitted with rotations 2, this learner has 10"):
        make_learner(LearnerSettings(name="plda", weights=str(trunk)), seed=0,
                     background=lambda: np.full((240, 320, 3), 128, np.uint8))


@pytest.fixture(scope="module")
def grating_trunk(tmp_path_factory):
    """A copy of the packaged trunk with a prior learned (by make_prior) from gratings."""
    import robot.training.fabric_prior as fabric_prior
    from robot.model.trunks import trunk_path

    folder = tmp_path_factory.mktemp("grating-trunk")
    trunk = folder / "trunk.pt"
    trunk.write_bytes(trunk_path("tactile-v1").read_bytes())
    fabric_prior.make_prior(trunk, grating_touchset(), rotations=2, dims=(6,),
                            shrinkage=(0.3,), nu=(8.0,), spread=(2.0,), trials=50)
    return trunk


def plda_trial(trunk, match, seed, touches=(1, 2, 3, 4), rng=None):
    from robot.model.learner import LearnerSettings, make_learner

    rng = rng or np.random.default_rng(seed)
    learner = make_learner(LearnerSettings(name="plda", weights=str(trunk), rotations=2,
                                           mc_samples=64), seed=seed,
                           background=lambda: np.full((240, 320, 3), 128, np.uint8))
    frequencies = FREQUENCIES[2:]
    images = [grating(frequencies[match - 1], 1.2, rng)]
    images += [grating(frequencies[p - 1], 1.2, rng) for p in touches]
    for platform, image in zip((0, *touches), images, strict=True):
        learner.observe(platform, image)
    learner.update(0)
    return learner, images


@pytest.mark.slow
def test_same_seed_same_draws_and_the_draws_average_to_the_exact_posterior(grating_trunk):
    a, _ = plda_trial(grating_trunk, 2, seed=4)
    b, _ = plda_trial(grating_trunk, 2, seed=4, rng=np.random.default_rng(4))
    np.testing.assert_array_equal(a.predict(), b.predict())
    # every touch's features are its image's alone (fixed angles), read back from the cache
    for h, g in zip(a.train_h, b.train_h, strict=True):
        assert h.shape == (2, 768) and np.array_equal(h.numpy(), g.numpy())
    exact = a.posterior()
    a.settings = a.settings.model_copy(update={"mc_samples": 4000})
    np.testing.assert_allclose(a.predict().mean(axis=(0, 1)), exact, atol=0.03)


@pytest.mark.slow
def test_more_touches_and_more_reference_touches_sharpen_the_posterior(grating_trunk):
    rng = np.random.default_rng(9)
    few, _ = plda_trial(grating_trunk, 3, seed=1, rng=rng)
    many, _ = plda_trial(grating_trunk, 3, seed=1, touches=(1, 2, 3, 4) * 3, rng=rng)
    assert many.posterior()[2] >= few.posterior()[2] - 1e-9
    before = many.posterior()[2]
    many.observe(0, grating(FREQUENCIES[2:][2], 1.2, rng))  # a second reference touch
    many.update(0)
    assert many.posterior()[2] >= before - 1e-6
    assert many.predict().shape == (64, 1, 4)  # still one view: all reference evidence


@pytest.mark.slow
def test_a_plda_trial_runs_through_the_trial_loop_with_every_strategy(grating_trunk, tmp_path):
    from PIL import Image

    from robot.core.seeds import trial_seeds
    from robot.model.learner import LearnerSettings
    from robot.runs.trial import Layout, run_trial
    from robot.sensors.replay import ReplaySensor
    from robot.strategies import make_strategy

    rng = np.random.default_rng(0)
    for i, frequency in enumerate(FREQUENCIES[2:]):
        (tmp_path / f"G{i}").mkdir()
        for k in range(12):
            Image.fromarray(grating(frequency, 1.2, rng)).save(tmp_path / f"G{i}" / f"{k}.png")
    Image.fromarray(np.full((240, 320, 3), 128, np.uint8)).save(tmp_path / "background.png")
    sensor = ReplaySensor(tmp_path)
    settings = LearnerSettings(name="plda", weights=str(grating_trunk), rotations=2,
                               mc_samples=32)
    layout = Layout(1, "G2", ("G0", "G1", "G2", "G3"), 3)
    for name in ("variance", "entropy", "random", "toptwo", "eig",
                 {"name": "eig", "reference": "choose"}):
        outcome = run_trial(layout, strategy=make_strategy(name), budgets=[9],
                            settings=settings, sensor=sensor, seeds=trial_seeds(0, 0, None, 1),
                            agents=["a"])[0]
        assert len(outcome.touches) == 9 and len(outcome.rounds) == 5
        assert outcome.trial.response in (1, 2, 3, 4)
