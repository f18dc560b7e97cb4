"""Simulated participants: seeded, faithful to the model's parameters, never taken for humans."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from analysis.dwell import dwell_distributions, js_inter_participant
from analysis.load import prepare_trials
from analysis.most_touched import most_touched
from protocols import TRIALS, read_sidecar, read_table
from study.design import canonical_design, participant_order
from study.design_files import write_study_design
from study.simulate import SimulationModel, layout_difficulty, simulate_participant
from tart.cli import main

FABRICS = ["F01", "F02", "F03", "F04", "F05", "F06", "F08", "F09"]


def _similarity(seed: int = 0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    values = rng.uniform(0.05, 0.4, (8, 8))
    return pd.DataFrame(values, index=FABRICS, columns=FABRICS)


@pytest.fixture(scope="module")
def sample():
    """120 simulated participants on the 32-trial design (8 Williams orders, cycled)."""
    canonical = canonical_design(FABRICS, seed=7)
    orders = [participant_order(canonical, i, f"{i:02d}", seed=7) for i in range(8)]
    similarity = _similarity()
    trials, touches = [], []
    for i in range(120):
        t, e, _ = simulate_participant(orders[i % 8], f"s{i:03d}", i, 11,
                                       similarity=similarity)
        trials.append(t)
        touches.append(e)
    t = prepare_trials(pd.concat(trials, ignore_index=True))
    return t, pd.concat(touches, ignore_index=True), orders, similarity


def test_same_seed_same_records_other_seed_other_records(tmp_path, capsys):
    design = tmp_path / "design"
    write_study_design(FABRICS, 3, 7, design)
    for name, seed in (("a", 5), ("b", 5), ("c", 6)):
        assert main(["simulate", "participants", "--design", str(design), "--n", "3",
                     "--seed", str(seed), "--out", str(tmp_path / name)]) == 0
    capsys.readouterr()

    def tsv(root):
        return {p.relative_to(root).as_posix(): p.read_bytes()
                for p in sorted(root.rglob("*.tsv"))}

    a, b, c = tsv(tmp_path / "a"), tsv(tmp_path / "b"), tsv(tmp_path / "c")
    assert len(a) == 3 * 2 + 1 and a == b and a != c  # trials and touches each, participants
    beh = next((tmp_path / "a").rglob("sub-sim01_ses-01_task-fabric4afc_beh.tsv"))
    table = read_table(beh, TRIALS)
    assert set(table["agent_kind"]) == {"simulated"} and len(table) == 32
    side = read_sidecar(beh)
    assert side["Provenance"]["simulated"] is True and side["Simulation"]["model"]
    # participant 1's records do not depend on how many others are simulated
    assert main(["simulate", "participants", "--design", str(design), "--n", "1",
                 "--seed", "5", "--out", str(tmp_path / "one")]) == 0
    one = tsv(tmp_path / "one")
    assert all(one[k] == a[k] for k in one if k != "participants.tsv")
    # refuses to overwrite without --force; too many participants for the design
    assert main(["simulate", "participants", "--design", str(design), "--n", "3",
                 "--seed", "5", "--out", str(tmp_path / "a")]) == 2
    assert main(["simulate", "participants", "--design", str(design), "--n", "4",
                 "--seed", "5", "--out", str(tmp_path / "d")]) == 2
    assert "fewer than --n 4" in capsys.readouterr().err


def test_group_statistics_match_the_model(sample):
    trials, touches, _, _ = sample
    model = SimulationModel()
    acc = trials.groupby("agent")["correct"].mean()
    # the paper's participants: 66.88 % ± 16.93 % (its table of final accuracies)
    assert (model.accuracy_mean, model.accuracy_sd) == (0.669, 0.1693)
    # accuracy: mean within 3 SE of 120 participants (SE = 0.1693 / sqrt(120) ≈ 0.015)
    assert abs(acc.mean() - model.accuracy_mean) < 0.045
    # the SD across participants: the target 0.1693, which the clip of the abilities to
    # [0.3, 0.98] trims to ≈ 0.165 (sqrt(Var clip(N(0.669, 0.147)) + E a(1-a) / 32), by
    # 2e6 draws); within 3 SE of an SD of 120 (0.165 / sqrt(2 · 119) ≈ 0.011)
    assert abs(acc.std(ddof=1) - 0.165) < 0.033
    assert trials["n_touches"].between(5, 9).all()
    assert 6.5 < trials["n_touches"].mean() < 7.3
    dwell = dwell_distributions(trials, touches)
    js = js_inter_participant(dwell)
    assert 0.15 < js.loc[js["row"] != js["col"], "mean"].mean() < 0.27
    share = float(most_touched(trials, touches)["share"].iloc[0])
    assert abs(share - 0.6375) < 0.05  # the paper: 63.75 %
    # every trial begins with one visit of every object, never the same object twice in a row
    first = touches.groupby(["agent", "trial"])["object"].apply(lambda o: sorted(o.iloc[:5]))
    assert all(f == [0, 1, 2, 3, 4] for f in first)
    repeats = touches.groupby(["agent", "trial"])["object"].apply(
        lambda o: bool((o.to_numpy()[1:] == o.to_numpy()[:-1]).any()))
    assert not repeats.any()


def test_harder_layouts_get_more_touches_and_fewer_correct(sample):
    trials, _, orders, similarity = sample
    z = layout_difficulty(orders[0].sort_values("design_trial"), similarity)
    per = trials.groupby("design_trial")[["n_touches", "correct"]].mean().sort_index()
    assert np.corrcoef(z, per["n_touches"])[0, 1] > 0.5
    assert np.corrcoef(z, per["correct"])[0, 1] < -0.3


def test_errors_follow_the_similarity():
    """A wrong answer picks the distractor most like the reference far more often."""
    design = pd.DataFrame([{"trial": t, "design_trial": 1, "reference": "A",
                            "comparison_1": "A", "comparison_2": "B", "comparison_3": "C",
                            "comparison_4": "D", "match_position": 1} for t in range(1, 401)])
    similarity = pd.DataFrame([[0, 8, 1, 1], [1, 0, 1, 1], [1, 1, 0, 1], [1, 1, 1, 0]],
                              index=list("ABCD"), columns=list("ABCD"), dtype=float)
    model = SimulationModel(accuracy_mean=0.4)
    trials, _, _ = simulate_participant(design, "sim01", 0, 3, model, similarity)
    wrong = trials[trials["correct"] == 0]["response"].value_counts(normalize=True)
    # P(B | wrong) = (0.8 + 0.05) / (0.8 + 0.1 + 0.1 + 0.15) = 0.739
    assert abs(wrong.get(2, 0) - 0.739) < 0.08


def test_accuracy_sd_above_the_binomial_floor_is_reproduced():
    canonical = canonical_design(FABRICS, seed=7)
    order = participant_order(canonical, 0, "01", seed=7)
    model = SimulationModel(accuracy_sd=0.15)
    acc = [simulate_participant(order, "s", i, 2, model)[0]["correct"].mean()
           for i in range(300)]
    assert abs(np.std(acc, ddof=1) - 0.15) < 0.02


def _confusion(path, fabrics):
    """A confusion matrix as tart analyze writes it (first column: the reference fabric)."""
    rows = ["reference," + ",".join(fabrics)]
    rows += [f"{a}," + ",".join("8" if a == b else "1" for b in fabrics) for a in fabrics]
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.fixture(scope="module")
def _three_order_design(tmp_path_factory):
    """The 3-participant design, made once for the module (a design search: about 1 s)."""
    folder = tmp_path_factory.mktemp("three-orders") / "design"
    write_study_design(FABRICS, 3, 7, folder)
    return folder


@pytest.fixture
def three_orders(_three_order_design, tmp_path, monkeypatch):
    """A 3-participant design in tmp_path/design (a copy of the module's: each test may
    check that nothing in its folder changed), a file and a partial matrix beside it."""
    import shutil

    monkeypatch.chdir(tmp_path)
    shutil.copytree(_three_order_design, tmp_path / "design")
    (tmp_path / "FILE").write_text("not a folder")
    _confusion(tmp_path / "seven.csv", FABRICS[:7])  # F09 has no row
    return tmp_path


@pytest.mark.parametrize(("option", "value", "says"), [
    ("--design", None, "--design is required"),
    ("--design", "no/such/dir", "no such file or folder"),
    ("--out", None, "--out is required"),
    ("--out", "FILE", "FILE is a file, not a folder"),
    ("--out", "FILE/data", "FILE is a file, not a folder"),
    ("--n", "0", "greater than or equal to 1"),
    ("--n", "1.5", "valid integer"),
    ("--n", "4", "the design has 3 participant order(s), fewer than --n 4"),
    ("--seed", "-1", "greater than or equal to 0"),  # numpy seeds are non-negative
    ("--seed", "x", "valid integer"),
    ("--similarity", "no-such.csv", "no such file"),
    ("--similarity", "seven.csv", "no row for F09"),
    ("--prefix", "s-x", "letters and digits"),
    ("--prefix", "", "letters and digits"),
    ("--session", "a_b", "letters and digits"),
    ("--accuracy", "0.25", "greater than 0.25"),  # chance: no ability to model
    ("--accuracy", "1", "less than 1"),
    ("--accuracy", "abc", "valid number"),
    ("--accuracy-sd", "-0.1", "greater than or equal to 0"),
    ("--accuracy-sd", "0.6", "less than or equal to 0.5"),  # an SD of shares is at most 0.5
    ("--video-share", "1.5", "less than or equal to 1"),
    ("--video-share", "-0.1", "greater than or equal to 0"),
    ("--video-share", "nan", "finite number"),
])
def test_every_bad_option_is_refused_before_anything_is_written(three_orders, capsys, option,
                                                               value, says):
    args = {"--design": "design", "--out": "data", "--n": "2"}
    if value is None:
        del args[option]
    else:
        args[option] = value
    before = sorted(p.relative_to(three_orders) for p in three_orders.rglob("*"))
    argv = ["simulate", "participants", *[x for kv in args.items() for x in kv]]
    assert main(argv) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tart: error: ") and says in lines[0]
    assert f"{option} {value}" in lines[0] if value else f"{option} " in lines[0]
    assert out == ""
    assert sorted(p.relative_to(three_orders) for p in three_orders.rglob("*")) == before


def test_the_options_map_onto_the_behavioural_model(three_orders, capsys):
    assert main(["simulate", "participants", "--design", "design", "--out", "data", "--n", "1",
                 "--accuracy", "0.8", "--accuracy-sd", "0", "--video-share", "1",
                 "--prefix", "pilot", "--session", "02", "--force"]) == 0
    capsys.readouterr()
    beh = three_orders / "data/sub-pilot01/ses-02/beh/sub-pilot01_ses-02_task-fabric4afc_beh.tsv"
    model = read_sidecar(beh)["Simulation"]["model"]
    assert (model["accuracy_mean"], model["accuracy_sd"], model["video_share"]) == (0.8, 0.0,
                                                                                     1.0)
    assert model["difficulty_slope"] == SimulationModel().difficulty_slope  # the rest: defaults
