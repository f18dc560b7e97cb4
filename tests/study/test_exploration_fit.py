"""The exploration model's fit: visit sequences from records, the likelihood against the rule,
estimates and intervals against independent computations, parameter recovery, the model
comparison, and ``tart fit exploration``'s files and refusals."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import approx_fprime
from scipy.stats import norm

from protocols import TOUCHES, TRIALS, human_path, read_sidecar, read_table, write_table
from protocols.exploration import (
    EXPLORATION,
    EXPLORATION_MODELS,
    MODELS,
    PARAMETERS,
    proposal_table,
    transition_table,
)
from study.exploration.fit import fit_participant, later_visit_counts
from study.exploration.likelihood import (
    CRITICAL,
    CountLikelihood,
    OpeningLikelihood,
    RevisitLikelihood,
)
from study.exploration.models import held_out_scores
from study.exploration.recovery import recover, recovery_table
from study.exploration.sequences import (
    merge_repeats,
    one_source_per_trial,
    opening_kind,
    trial_visits,
)
from tart.cli import main

# --------------------------------------------------------------------------- sequences

def test_visits_openings_and_merged_repeats():
    assert merge_repeats([0, 0, 1, 2, 2, 2, 3]) == ((0, 1, 2, 3), 3)
    assert opening_kind((0, 1, 2, 3, 4, 1)) == ("left_to_right", 5)
    assert opening_kind((0, 4, 3, 2, 1)) == ("right_to_left", 5)
    # no sweep: the opening lasts until the fifth distinct object
    assert opening_kind((0, 2, 1, 2, 3, 4, 0)) == ("other", 6)
    assert opening_kind((0, 1, 2)) == ("other", 3)


def _touches(rows):
    return pd.DataFrame(rows, columns=["agent", "session", "trial", "onset", "object",
                                       "source"]).assign(duration=1.0)


def test_one_source_per_trial_is_the_analysis_choice():
    from analysis.sources import select_touch_source

    touches = _touches([("a", "1", 1, 0.0, 0, "live"), ("a", "1", 1, 1.0, 1, "live"),
                        ("a", "1", 1, 0.1, 0, "video"), ("a", "1", 1, 1.1, 2, "video"),
                        ("a", "1", 2, 0.0, 3, "live"), ("b", "1", 1, 0.0, 4, "video")])
    for rule in ("prefer-video", "video", "live"):
        ours = one_source_per_trial(touches, rule)
        theirs, _ = select_touch_source(touches, rule)
        assert ours.index.tolist() == theirs.index.tolist()


def test_a_trial_with_video_touches_is_fitted_from_them_in_onset_order():
    trials = pd.DataFrame({"agent": ["a"], "agent_kind": ["human"], "session": ["1"],
                           "trial": [1], "response": [2]})
    live = [("a", "1", 1, float(t), o, "live") for t, o in enumerate([0, 1, 2, 3, 4, 1])]
    video = [("a", "1", 1, 5.0, 2, "video"), ("a", "1", 1, 0.0, 0, "video"),
             ("a", "1", 1, 4.0, 1, "video"), ("a", "1", 1, 3.0, 2, "video"),
             ("a", "1", 1, 2.0, 3, "video"), ("a", "1", 1, 1.0, 4, "video"),
             ("a", "1", 1, 4.5, 1, "video")]
    row = trial_visits(trials, _touches(live + video)).iloc[0]
    assert row["source"] == "video" and row["n_recorded"] == 7 and row["merged"] == 1
    assert row["visits"] == (0, 4, 3, 2, 1, 2) and row["opening"] == "right_to_left"


# --------------------------------------------------------------------------- likelihood

def _random_counts(seed):
    counts = np.random.default_rng(seed).integers(0, 4, (4, 5, 5)).astype(float)
    for last in range(5):
        counts[:, last, last] = 0
    return counts


def test_the_likelihood_is_the_rules_probability_of_the_visits():
    counts = _random_counts(1)
    likelihood = RevisitLikelihood(counts)
    for r, s, w in ((0.2, 0.82, [0.1, 0.2, 0.3, 0.4]), (0.6, 0.1, [0.7, 0.1, 0.1, 0.1])):
        p = transition_table(proposal_table(r, s, w))  # [chosen, last, next]
        expected = -float((counts * np.log(np.where(counts > 0, p, 1.0))).sum())
        assert likelihood.nll(r, s, w) == pytest.approx(expected, rel=1e-12)


def test_the_gradient_is_the_derivative():
    likelihood = RevisitLikelihood(_random_counts(2))
    x = np.array([0.3, 0.6, 0.2, -0.5, 0.7])
    for penalty in (0.0, 1.0):
        _value, grad = likelihood._full(x, penalty)
        numeric = approx_fprime(x, lambda y, k=penalty: likelihood._full(y, k)[0], 1e-7)
        assert grad == pytest.approx(numeric, rel=1e-4, abs=1e-4)


def _binomial_interval(k, n):
    """The likelihood-ratio interval of a binomial proportion, on a fine grid."""
    grid = np.linspace(1e-9, 1 - 1e-9, 200001)
    loglik = k * np.log(grid) + (n - k) * np.log1p(-grid)
    inside = grid[loglik >= loglik.max() - CRITICAL]
    return inside.min(), inside.max()


def test_after_the_reference_only_s_and_the_preference_act():
    # later visits only after the reference, the chosen one being 2: P(2 | 0) = s, and the
    # others share 1 - s by the preference; so s is a binomial proportion, 11 of 15
    counts = np.zeros((4, 5, 5))
    counts[1, 0, 2] = 11
    counts[1, 0, 1], counts[1, 0, 3], counts[1, 0, 4] = 2, 1, 1
    fit = RevisitLikelihood(counts).fit()
    estimate, low, high, identified = fit["revisit_chosen"]
    assert estimate == pytest.approx(11 / 15, abs=1e-4)
    assert (low, high) == pytest.approx(_binomial_interval(11, 15), abs=2e-4)
    assert identified
    # no departure from a comparison: nothing says what r is
    assert fit["revisit_reference"][1:3] == pytest.approx((0.0, 1.0), abs=1e-3)
    assert not fit["revisit_reference"][3]
    # the preference among 1, 3, 4: 2 : 1 : 1, and w2 (never "other") unidentified
    w = [fit[f"preference_{i}"][0] for i in (1, 3, 4)]
    assert np.array(w) / sum(w) == pytest.approx([0.5, 0.25, 0.25], abs=1e-3)
    assert not fit["preference_2"][3]


def test_the_openings_are_binomial_proportions():
    fit = OpeningLikelihood(right_to_left=3, sweeps=20, other=4, trials=24).fit()
    assert fit["right_to_left"][0] == pytest.approx(3 / 20)
    assert fit["right_to_left"][1:3] == pytest.approx(_binomial_interval(3, 20), abs=2e-4)
    assert fit["other_opening"][0] == pytest.approx(4 / 24)


def test_the_count_fit_is_the_maximum_of_the_rounded_clipped_normal():
    rng = np.random.default_rng(5)
    z = rng.normal(size=40)
    counts = np.clip(np.round(rng.normal(6.8 + 0.7 * z, 1.1)), 5, 9).astype(int)
    fit = CountLikelihood(counts, z).fit()

    def loglik(m, b, s):  # written apart from the module, with scipy's normal
        mu = m + b * z
        hi = np.where(counts >= 9, np.inf, counts + 0.5)
        lo = np.where(counts <= 5, -np.inf, counts - 0.5)
        return np.log(norm.cdf(hi, mu, s) - norm.cdf(lo, mu, s)).sum()

    m, b, s = (fit[k][0] for k in ("touches_mean", "touches_slope", "touches_noise_sd"))
    best = loglik(m, b, s)
    for dm, db, ds in ((0.05, 0, 0), (-0.05, 0, 0), (0, 0.05, 0), (0, -0.05, 0),
                       (0, 0, 0.05), (0, 0, -0.05)):
        assert loglik(m + dm, b + db, s + ds) < best
    low, high = fit["touches_mean"][1:3]
    assert low < 6.8 < high and low < m < high
    # without a difficulty the slope is not estimable
    assert np.isnan(CountLikelihood(counts, np.zeros(40)).fit()["touches_slope"][0])


def test_a_participant_who_always_answers_one_place_leaves_its_preference_open():
    rows = []
    rng = np.random.default_rng(3)
    for trial in range(1, 17):
        later = [int(o) for o in rng.choice([0, 1, 3, 4], size=3)]
        visits = [0, 1, 2, 3, 4]
        for o in later:
            if o != visits[-1]:
                visits.append(o)
        rows.append({"agent": "01", "agent_kind": "human", "session": "1", "trial": trial,
                     "response": 2, "visits": tuple(visits), "later": 5,
                     "opening": "left_to_right", "n_recorded": len(visits)})
    parameters, _ = fit_participant(pd.DataFrame(rows), compare=False)
    by = {r["parameter"]: r for r in parameters}
    assert by["preference_2"]["identified"] == 0
    assert (by["preference_2"]["ci_low"], by["preference_2"]["ci_high"]) == pytest.approx(
        (0.0, 1.0), abs=1e-3)
    assert by["revisit_chosen"]["identified"] == 1


# --------------------------------------------------------------------------- recovery

@pytest.fixture(scope="module")
def recovered():
    return recover(24, trials=32, seed=4)


def test_simulated_participants_parameters_are_recovered(recovered):
    """A smaller check than the benchmark's 240 (benchmarks/bench_exploration.py recovery):
    every parameter's intervals cover the truth in at least 75 % of 24 participants (at the
    intervals' 95 %, fewer than 18 of 24 has probability 1e-4) and its bias is within 3
    standard errors of 0."""
    table = recovery_table(recovered).set_index("parameter")
    assert set(table.index) == set(PARAMETERS)
    assert (table["participants"] == 24).all()
    for name, row in table.iterrows():
        assert row["coverage"] >= 0.75, name
        assert abs(row["bias"]) <= 3 * row["rmse"] / np.sqrt(24) + 1e-9, name
    # the estimates follow the truth where it varies
    for name in ("revisit_reference", "revisit_chosen", "touches_mean", "touches_slope"):
        assert table.loc[name, "truth_estimate_r"] > 0.6, name


# --------------------------------------------------------------------------- models

def test_the_uniform_model_scores_ln_one_quarter_and_the_leader_wins_on_leader_data():
    rng = np.random.default_rng(8)
    tables = []
    for _ in range(12):
        chosen = int(rng.integers(1, 5))
        visits = [0, 1, 2, 3, 4]
        while len(visits) < 9:  # r = 0.3, s = 0.9, the others alike: the leader model
            q = proposal_table(0.3, 0.9, [0.25] * 4)[chosen - 1]
            p = transition_table(q)[visits[-1]]
            visits.append(int(rng.choice(5, p=p)))
        tables.append(later_visit_counts(tuple(visits), 5, chosen))
    scores = held_out_scores(tables)
    assert set(scores) == set(MODELS)
    loglik, n = scores["uniform"]
    assert n == 48 and loglik / n == pytest.approx(np.log(0.25))
    assert scores["leader"][0] > scores["uniform"][0]
    assert scores["leader"][0] > scores["position"][0]


# --------------------------------------------------------------------------- the command

@pytest.fixture(scope="module")
def study(tmp_path_factory):
    root = tmp_path_factory.mktemp("fit")
    assert main(["design", "--fabrics", "F01,F02,F03,F04,F05,F06,F07,F08", "--participants",
                 "3", "--seed", "7", "--out", str(root / "design")]) == 0
    from study.simulate import SimulationModel, simulate_participants

    simulate_participants(root / "design", 3, 2, root / "data", SimulationModel(video_share=0.3),
                          trials=12)
    return root


def test_tart_fit_exploration_writes_the_fit_and_the_model_comparison(study, capsys):
    out = study / "fit_exploration.tsv"
    assert main(["fit", "exploration", str(study / "data"), "--out", str(out)]) == 0
    assert "fitted the exploration model to 3 participant(s)" in capsys.readouterr().out
    parameters = read_table(out, EXPLORATION)
    assert sorted(parameters["agent"].unique()) == ["sim01", "sim02", "sim03"]
    assert set(parameters["parameter"]) == set(PARAMETERS)
    models = read_table(study / "fit_explorationmodels.tsv", EXPLORATION_MODELS)
    assert (models.groupby("agent")["best"].sum() == 1).all()
    side = read_sidecar(out)
    assert set(side["Parameters"]) == set(PARAMETERS) and side["Provenance"]["touches"] == \
        "prefer-video"
    estimates = parameters.dropna(subset=["estimate"])
    assert ((estimates["ci_low"] <= estimates["estimate"] + 1e-9)
            & (estimates["estimate"] <= estimates["ci_high"] + 1e-9)).all()
    # the participants sweep one way each: their share of right-to-left is 0 or 1
    assert set(parameters.loc[parameters["parameter"] == "right_to_left", "estimate"]) <= \
        {0.0, 1.0}


@pytest.mark.parametrize(("argv", "message"), [
    (["fit", "exploration", "no/such/dir"], "no/such/dir: no such folder"),
    (["fit", "exploration", "{data}", "--out", "{root}/fit.csv"], "a fit file is a .tsv"),
    (["fit", "exploration", "{data}", "--similarity", "no/such.csv"],
     "--similarity no/such.csv: no such file"),
])
def test_bad_options_are_one_line(study, capsys, argv, message):
    argv = [a.format(data=study / "data", root=study) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_an_earlier_fit_is_kept_unless_forced(study, capsys):
    out = study / "again_exploration.tsv"
    assert main(["fit", "exploration", str(study / "data"), "--out", str(out)]) == 0
    before = out.read_bytes()
    assert main(["fit", "exploration", str(study / "data"), "--out", str(out)]) == 2
    assert "already exists" in capsys.readouterr().err and out.read_bytes() == before
    assert main(["fit", "exploration", str(study / "data"), "--out", str(out), "--force"]) == 0


def test_a_malformed_record_names_its_file_row_and_column(tmp_path, capsys):
    rows = [dict(agent="01", agent_kind="human", strategy=None, matched_to=None, session="01",
                 trial=1, design_trial=1, reference="A", comparison_1="A", comparison_2="B",
                 comparison_3="C", comparison_4="D", match_position=1, response=1, correct=1,
                 n_touches=5, response_time=9.0)]
    write_table(human_path(tmp_path, "01", "01", "beh"), rows, TRIALS)
    events = human_path(tmp_path, "01", "01", "events")
    write_table(events, [dict(agent="01", session="01", trial=1, onset=float(o), duration=1.0,
                              object=o, source="live") for o in range(5)], TOUCHES)
    events.write_text(events.read_text(encoding="utf-8").replace("\t3\tlive", "\t7\tlive"),
                      encoding="utf-8")
    assert main(["fit", "exploration", str(tmp_path), "--out", str(tmp_path / "f.tsv")]) == 2
    err = capsys.readouterr().err
    assert "row 5: column 'object'" in err and not (tmp_path / "f.tsv").exists()


def test_a_similarity_matrix_without_a_fabric_is_refused_before_writing(study, tmp_path,
                                                                         capsys):
    bad = tmp_path / "similarity.tsv"
    bad.write_text("fabric\tF01\tF02\nF01\t0\t1\nF02\t1\t0\n", encoding="utf-8")
    out = tmp_path / "fit.tsv"
    assert main(["fit", "exploration", str(study / "data"), "--similarity", str(bad),
                 "--out", str(out)]) == 2
    assert f"--similarity {bad}" in capsys.readouterr().err and not out.exists()
