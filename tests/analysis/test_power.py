"""tart power: simulated power agrees with closed forms, within Monte-Carlo error."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from analysis.power import mcnemar_exact_power, power_accuracy, power_js, power_study
from analysis.power_settings import PowerSettings
from tart.cli import main


def connor_power(n_pairs: int, p10: float, p01: float, alpha: float = 0.05) -> float:
    """Normal approximation of McNemar's power (Connor 1987, Biometrics 43:207-211):
    z_beta = (|delta| sqrt(N) - z_{alpha/2} sqrt(psi)) / sqrt(psi - delta^2)."""
    psi, delta = p10 + p01, p10 - p01
    z = stats.norm.ppf(1 - alpha / 2)
    return float(stats.norm.cdf((abs(delta) * math.sqrt(n_pairs) - z * math.sqrt(psi))
                                / math.sqrt(psi - delta ** 2)))


def exact_power_by_hand(n_pairs: int, p10: float, p01: float, alpha: float = 0.05) -> float:
    """Sum over the discordant count D and b | D, with scipy's own binomial test."""
    total = 0.0
    for d in range(1, n_pairs + 1):
        w = stats.binom.pmf(d, n_pairs, p10 + p01)
        if w < 1e-12:
            continue
        for b in range(d + 1):
            if stats.binomtest(b, d, 0.5).pvalue < alpha:
                total += w * stats.binom.pmf(b, d, p10 / (p10 + p01))
    return total


@pytest.mark.parametrize(("n_pairs", "p10", "p01"), [(32, 0.1, 0.25), (48, 0.15, 0.05)])
def test_exact_mcnemar_power_is_the_sum_by_hand(n_pairs, p10, p01):
    # the closed form the docs quote for independent pairs (the pooled test is not offered)
    assert mcnemar_exact_power(n_pairs, p10, p01) == pytest.approx(
        exact_power_by_hand(n_pairs, p10, p01), abs=1e-9)
    assert abs(mcnemar_exact_power(400, p10, p01) - connor_power(400, p10, p01)) < 0.03


def test_paired_t_power_matches_the_noncentral_t_for_alike_agents():
    """Agents alike (SD 0): d_i = (H_i - R_i) / T with binomial counts, nearly normal with
    variance (ph(1 - ph) + pr(1 - pr)) / T, so the power is the noncentral t's."""
    n, trials, ph, pr = 8, 32, 0.70, 0.80
    sim = power_accuracy([n], ph, pr, 0.0, 0.0, trials, n_sim=4000, seed=1,
                         tests=["ttest"]).iloc[0]
    sd = math.sqrt((ph * (1 - ph) + pr * (1 - pr)) / trials)
    nc = (pr - ph) / sd * math.sqrt(n)
    crit = stats.t.ppf(0.975, n - 1)
    closed = stats.nct.sf(crit, n - 1, nc) + stats.nct.cdf(-crit, n - 1, nc)
    assert 0.3 < closed < 0.9
    assert abs(sim["power"] - closed) < 4 * sim["mc_se"] + 0.02
    assert sim["mc_se"] == pytest.approx(math.sqrt(sim["power"] * (1 - sim["power"]) / 4000))


def test_layout_difficulty_keeps_each_agents_accuracy_and_spreads_the_layouts():
    from analysis.power import _trial_probabilities

    ability = np.array([[0.3, 0.669, 0.95]])
    offsets = np.random.default_rng(0).normal(0, 0.8, (1, 32))
    p = _trial_probabilities(ability, offsets)
    assert p.shape == (1, 3, 32)
    assert p.mean(axis=2) == pytest.approx(ability, abs=1e-10)  # the simulator's theta_p
    # the same layouts are the hard ones for every agent
    order = np.argsort(offsets[0])
    assert all(np.all(np.diff(p[0, i, order]) <= 1e-12) for i in range(3))


def test_js_power_matches_the_noncentral_t():
    """d_i ~ Normal: one-sample t power = P(|T'| > t_crit), T' noncentral t (df n-1)."""
    n, delta, sd = 8, 0.04, 0.05
    sim = power_js([n], delta, sd, n_sim=4000, seed=2, tests=["ttest"]).iloc[0]
    nc = delta / sd * math.sqrt(n)
    crit = stats.t.ppf(0.975, n - 1)
    closed = stats.nct.sf(crit, n - 1, nc) + stats.nct.cdf(-crit, n - 1, nc)
    assert abs(sim["power"] - closed) < 4 * sim["mc_se"]


def test_no_difference_gives_alpha_at_most():
    sim = power_accuracy([10], 0.8, 0.8, 0.0, 0.0, 32, n_sim=2000, seed=3)
    for row in sim.itertuples():
        assert row.power <= 0.05 + 3 * math.sqrt(0.05 * 0.95 / 2000)


@pytest.mark.parametrize("layout_sd", [0.0, 0.8])
def test_the_fast_tests_keep_alpha_with_the_papers_spread(layout_sd):
    # the null: robot = participants' mean 66.9 %, participants' SD 16.93 % over
    # 32 trials, layouts alike or as different as the simulator's (slope 0.8); 2000
    # studies at each size. The pooled exact McNemar rejected 18-21 % here.
    sim = power_accuracy([6, 10, 20], 0.669, 0.669, 0.1693, 0.0, 32, n_sim=2000, seed=11,
                         layout_sd=layout_sd)
    assert set(sim["test"]) == {"ttest", "wilcoxon", "mcnemar"}
    for row in sim.itertuples():
        assert row.power <= 0.065, (row.test, row.n_participants, row.power)


@pytest.mark.slow
def test_the_mixed_model_keeps_alpha_where_it_is_hardest():
    """A smaller check of benchmarks/bench_power_alpha.py (2000 studies a size): 400 null
    studies at 6 participants with layouts that differ (MC SE 1.1 points at 5 %). A
    Wald z on 6 participants rejected 9-10 % here; t on participants − 1 df does not."""
    sim = power_accuracy([6], 0.669, 0.669, 0.1693, 0.0, 32, n_sim=400, seed=12,
                         tests=["mixed"], layout_sd=0.8, workers=2).iloc[0]
    assert sim["mc_se"] == pytest.approx(math.sqrt(sim["power"] * (1 - sim["power"]) / 400))
    assert sim["power"] <= 0.065


def test_power_grows_with_n_and_same_seed_same_table():
    a = power_accuracy([4, 12], 0.75, 0.85, 0.05, 0.0, 16, n_sim=500, seed=4)
    b = power_accuracy([4, 12], 0.75, 0.85, 0.05, 0.0, 16, n_sim=500, seed=4)
    assert a.equals(b)
    for test in ("mcnemar", "ttest"):
        part = a[a["test"] == test].sort_values("n_participants")["power"].to_numpy()
        assert np.all(np.diff(part) > 0)


def test_power_command_writes_table_and_figure(tmp_path, capsys):
    out = tmp_path / "power"
    assert main(["power", "--participants", "4,10", "--sims", "100", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "| n_participants |" in text and "accuracy: mcnemar" in text
    assert "accuracy: ttest, α" in text  # every test's type I error beside its power
    assert text.index("accuracy: ttest") < text.index("accuracy: mcnemar")
    assert (out / "power.png").stat().st_size > 0 and (out / "power.csv").exists()


def test_the_defaults_are_the_papers_human_study():
    # the paper's table of final accuracies (section IV-C): Humans 66.88 % ± 16.93 %,
    # Variance 90.00 %; 32 trials per participant (8 fabrics x 4)
    s = PowerSettings()
    assert (s.humans, s.humans_sd, s.robot, s.trials) == (0.669, 0.1693, 0.90, 32)
    # LOW:HIGH and lists; the bounds of a probability are accepted
    assert PowerSettings.from_options({"participants": "4:6"}).participants == (4, 5, 6)
    assert PowerSettings.from_options({"participants": "8, 10,12"}).participants == (8, 10, 12)
    edge = PowerSettings.from_options({"humans": "0", "robot": "1", "humans_sd": "0.5"})
    assert (edge.humans, edge.robot, edge.humans_sd) == (0.0, 1.0, 0.5)


@pytest.mark.parametrize(("option", "value", "says"), [
    ("--participants", "x", "give LOW:HIGH"),
    ("--participants", "30:4", "LOW ≤ HIGH"),
    ("--participants", "1,4", "2 to 1000 participants, not 1"),
    ("--participants", "4,4", "appears twice"),
    ("--participants", ",", "at least one study size"),
    ("--participants", "5000", "2 to 1000 participants, not 5000"),
    ("--trials", "0", "greater than or equal to 1"),
    ("--trials", "1.5", "valid integer"),
    ("--trials", "1001", "less than or equal to 1000"),
    ("--humans", "1.5", "less than or equal to 1"),  # was: power for an accuracy of 150 %
    ("--humans", "-0.1", "greater than or equal to 0"),
    ("--humans", "abc", "valid number"),
    ("--humans", "nan", "finite number"),
    ("--humans-sd", "-0.01", "greater than or equal to 0"),
    ("--humans-sd", "0.6", "less than or equal to 0.5"),  # an SD of shares is at most 0.5
    ("--robot", "1.01", "less than or equal to 1"),
    ("--robot-sd", "0.51", "less than or equal to 0.5"),
    ("--js-difference", "1.5", "less than or equal to 1"),  # JS distances lie in [0, 1]
    ("--js-difference", "-2", "greater than or equal to -1"),
    ("--js-sd", "0", "greater than 0"),
    ("--alpha", "0", "greater than 0"),
    ("--alpha", "1", "less than 1"),
    ("--sims", "5", "greater than or equal to 10"),
    ("--sims", "ten", "valid integer"),
    ("--seed", "-1", "greater than or equal to 0"),
    ("--seed", "1.5", "valid integer"),
    ("--tests", "pooled", "'pooled' is not one of mixed, ttest, wilcoxon, mcnemar"),
    ("--tests", "ttest,ttest", "appears twice"),
    ("--layout-sd", "-1", "greater than or equal to 0"),
    ("--workers", "0", "greater than or equal to 1"),
    ("--out", "FILE", "is a file, not a folder"),
    ("--out", "FILE/sub", "is a file, not a folder"),
])
def test_every_bad_option_is_refused_before_any_work(tmp_path, capsys, monkeypatch, option,
                                                     value, says):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "FILE").write_text("not a folder")
    before = sorted(p.name for p in tmp_path.rglob("*"))
    assert main(["power", "--sims", "20", "--participants", "4", option, value]
                if option not in ("--sims", "--participants") else
                ["power", option, value]) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"tart: error: {option} ")
    assert says in lines[0]
    assert out == ""  # no table: nothing was simulated
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


def test_a_study_too_big_for_memory_is_refused_naming_the_options(capsys):
    # 100000 studies x 1000 participants x 32 trials = 3.2e9 draws > 1e8
    assert main(["power", "--sims", "100000", "--participants", "1000"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--sims 100000 × --participants 1000 × --trials 32" in err[0]


def test_vectorised_wilcoxon_equals_scipy_row_by_row():
    from analysis.power import _wilcoxon_p

    rng = np.random.default_rng(0)
    for n in (4, 7, 12):
        continuous = rng.normal(0.03, 0.05, (60, n))  # no ties: the exact test
        counts = (rng.binomial(32, 0.7, (60, n)) - rng.binomial(32, 0.85, (60, n))) / 32
        for d in (continuous, counts):  # ties and zeros: normal approximation
            mine = _wilcoxon_p(d)
            for row, p in zip(d, mine, strict=True):
                if not np.any(row != 0):
                    assert p == 1.0
                    continue
                nonzero = np.abs(row[row != 0])
                exact = len(np.unique(nonzero)) == len(row)
                ref = (stats.wilcoxon(row, method="exact") if exact else
                       stats.wilcoxon(row, zero_method="wilcox", method="approx",
                                      correction=True))
                assert p == pytest.approx(ref.pvalue, abs=1e-12)


def test_power_study_gives_each_tests_type_i_error_beside_its_power():
    from analysis.power_settings import PowerSettings

    s = PowerSettings(participants=(6, 12), sims=300, robot=0.9)
    out = power_study(s)
    null = power_accuracy((6, 12), s.humans, s.humans, s.humans_sd, s.robot_sd, s.trials,
                          s.alpha, s.sims, s.seed + 1, s.tests)
    acc = out[out["comparison"] == "accuracy"]
    assert list(acc["test"]) == ["ttest", "wilcoxon", "mcnemar"] * 2
    assert acc["type_i"].tolist() == null["power"].tolist()
    assert (acc["power"] > acc["type_i"]).all()
    same = power_study(PowerSettings(participants=(6,), sims=300, robot=0.669))
    assert same["power"].iloc[0] == same["type_i"].iloc[0]  # at the null they are one run


def test_the_power_command_puts_the_mixed_model_first_when_asked(capsys):
    assert main(["power", "--participants", "4", "--sims", "20", "--tests",
                 "mcnemar,mixed,ttest"]) == 0
    text = capsys.readouterr().out
    header = next(line for line in text.splitlines() if line.startswith("| n_participants"))
    assert header.split(" | ")[1:4] == ["accuracy: mixed", "accuracy: mixed, α",
                                        "accuracy: ttest"]
    assert "Every test counts a participant once." in text
