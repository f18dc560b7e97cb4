"""docs/reproduction.md and the README's reproduction paragraph are what the script renders.

``benchmarks/reproduction.py`` renders both from the committed results files
(benchmarks/results/repro-*.tsv and classify-*.tsv) alone; nothing is run here. The
statistics it uses are checked against published or hand-computed values.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from benchmarks import reproduction as repro

ROOT = Path(__file__).resolve().parent.parent




@pytest.fixture(scope="module")
def rendered() -> tuple[str, str]:
    return repro.render()


def test_the_page_is_what_the_script_renders_from_the_committed_results(rendered):
    page, _ = rendered
    assert (ROOT / "docs" / "reproduction.md").read_text(encoding="utf-8") == page, (
        "docs/reproduction.md is stale: run PYTHONPATH=. python benchmarks/reproduction.py")


def test_the_readme_paragraph_is_what_the_script_renders(rendered):
    _, block = rendered
    helpers = repro._readme_helpers()
    assert helpers.readme_block(repro.README_SECTION) == block.strip("\n")
    assert "[docs/reproduction.md](docs/reproduction.md)" in block


def test_every_row_has_n_and_an_interval_or_says_it_was_not_run(rendered):
    page, _ = rendered
    rows, in_results = [], False  # the body rows of the results tables (header "| Result")
    for line in page.splitlines():
        if not line.startswith("|"):
            in_results = False
        elif line.startswith("| Result"):
            in_results = True
        elif in_results and not line.startswith("| ---"):
            rows.append(line)
    assert len(rows) > 30
    for row in rows:
        suite = row.split(" | ")[2]
        assert repro.NOT_RUN in suite or "n = " in suite or "mean of" in suite, row
        if "n = " in suite and "simulated" not in suite:
            assert "[" in suite, row  # an interval


def test_the_da_effect_row_quotes_the_counts_of_the_trials_file(rendered):
    page, _ = rendered
    path = ROOT / "benchmarks" / "results" / repro.FILES["table1"]
    with open(path, newline="", encoding="utf-8") as handle:
        trials = list(csv.DictReader(handle, delimiter="\t"))
    outcome: dict[tuple[str, str], dict[str, int]] = {}
    for r in trials:
        outcome.setdefault((r["configuration"], r["strategy"]), {})[r["trial"]] = int(r["correct"])
    if ("noda", "variance") not in outcome:
        assert "| DA effect, Variance | +18.13 points | " + repro.NOT_RUN in page
        return
    da, noda = outcome["da025", "variance"], outcome["noda", "variance"]
    both = da.keys() & noda.keys()  # the trials both cells ran: the same layouts
    diff = 100 * (sum(da[t] for t in both) - sum(noda[t] for t in both)) / len(both)
    line = next(x for x in page.splitlines() if x.startswith("| DA effect, Variance |"))
    assert f"{diff:+.1f} points" in line and f"(n = {len(both)} vs {len(both)})" in line


def test_the_dr_rows_pool_the_three_active_strategies_against_dr_025(tmp_path):
    # a results folder with Table I's trials alone: DR=0.5 right 21 of 30 times over
    # Variance, Entropy and Random (8 + 6 + 7 of 10), DR=0.25 15 of 30 (5 of 10 each);
    # YOTO, left out of the pooled rows, right every time in DR=0.5 and never in DR=0.25
    wins = {("dr05", "variance"): 8, ("dr05", "entropy"): 6, ("dr05", "random"): 7,
            ("dr05", "yoto"): 10, ("da025", "variance"): 5, ("da025", "entropy"): 5,
            ("da025", "random"): 5, ("da025", "yoto"): 0}
    lines = ["configuration\tstrategy\ttrial\tcorrect"]
    for (cell, strategy), k in wins.items():
        lines += [f"{cell}\t{strategy}\t{t}\t{int(t < k)}" for t in range(10)]
    # DR=0.25's Variance ran 5 trials more (all wrong); DR=0.5 has not run them: not counted
    lines += [f"da025\tvariance\t{t}\t0" for t in range(10, 15)]
    (tmp_path / repro.FILES["table1"]).write_text("\n".join(lines) + "\n", encoding="utf-8")
    page, _ = repro.render(tmp_path)
    line = next(x for x in page.splitlines()
                if x.startswith("| DR effect, DR=0.5 vs DR=0.25, the three active"))
    # 21/30 - 15/30 = +20.0 points, on 30 trials a side
    assert "+20.0 points" in line and "(n = 30 vs 30)" in line
    # the paper's gaps, by hand from its Table I: 55.94 - 68.13, 80.94 - 78.44, 79.06 - 81.87
    assert "Variance -12.19; Entropy +2.50; Random -2.81 points (mean -4.17)" in line
    trend = next(x for x in page.splitlines() if x.startswith("| DR trend, DR=0.05 above"))
    assert repro.NOT_RUN in trend  # DR=0.05 was not in this folder


def test_the_rows_not_run_give_the_command():
    page, _ = repro.render()
    for line in page.splitlines():
        if line.startswith("| ") and repro.NOT_RUN in line:
            assert "`tart " in line or "weights" in line, line


def test_newcombe_interval_matches_the_published_example():
    # Newcombe (1998), Statistics in Medicine 17: 873-890, Table II example (a):
    # 56/70 - 48/80 = 0.2000, method 10 (hybrid score): 0.0524 to 0.3339
    d, low, high = repro.newcombe(56, 70, 48, 80)
    assert d == pytest.approx(0.2)
    assert (round(low, 4), round(high, 4)) == (0.0524, 0.3339)


def test_smallest_detectable_difference_inverts_the_two_proportion_formula():
    # 50 % vs 70 %, 80 % power, two-sided 0.05, no continuity correction:
    # n = (1.96 sqrt(2 * 0.6 * 0.4) + 0.8416 sqrt(0.25 + 0.21))^2 / 0.2^2
    #   = (1.35793 + 0.57080)^2 / 0.04 = 93.0 a group
    assert repro.mde_proportions(0.5, 93) == pytest.approx(0.2, abs=0.001)
    # a fixed reference (the paper's 66.88 %) needs fewer trials than a second sample
    assert repro.mde_proportions(0.6688, 10 ** 9, 64) < repro.mde_proportions(0.6688, 64)
    # means: (1.95996 + 0.84162) * sqrt(0.5^2 / 20 + 0.5^2 / 20) = 0.44296
    assert repro.mde_means(0.5, 20, 0.5, 20) == pytest.approx(0.44296, abs=1e-5)


def test_collect_refuses_a_missing_folder(tmp_path, capsys):
    assert repro.main(["collect", "--table1", str(tmp_path / "nope")]) == 2
    assert "no such data folder" in capsys.readouterr().err


def _classify_folder(root: Path, model: str, runs: int, **settings) -> Path:
    """A data folder in the layout ``tart robot classify`` writes (record + settings key)."""
    import json

    key = {"settings": {"train_per_fabric": 10, "val_per_fabric": 20, "steps": 150,
                        "eval_every": 15, "batch_size": 32, "lr": 0.001,
                        "input_size": [96, 128], "seed": 0, "device": "cpu", **settings},
           "fabrics": ["F01", "F02", "F03", "F04", "F05", "F06", "F08", "F09"],
           "touches": "synthetic:wovens", "trunk": "tactile-v1", "imagenet_weights": None}
    folder = root / model / "derivatives" / "tart-robot" / "classify"
    folder.mkdir(parents=True)
    (folder / "fig2_classify.json").write_text(json.dumps(key), encoding="utf-8")
    lines = ["model\trun\tstep\tsplit\taccuracy"]
    for run in range(runs):
        for step in (0, 150):
            lines += [f"{model}\t{run}\t{step}\ttrain\t0.5", f"{model}\t{run}\t{step}\tval\t0.25"]
    (folder / "fig2_classify.tsv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return root / model


def test_collect_classify_joins_the_models_folders_and_counts_their_runs(tmp_path):
    s = _classify_folder(tmp_path, "inception-s", 2)
    ri = _classify_folder(tmp_path, "inception-ri", 1)
    results = tmp_path / "results"
    results.mkdir()
    repro.collect(None, None, results=results, where="here", classify=[s, ri])
    with open(results / "repro-classify.tsv", newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle, delimiter="\t"))
    assert len(rows) == 2 * 4 + 1 * 4
    assert {(r["model"], r["run"]) for r in rows} == {
        ("inception-s", "0"), ("inception-s", "1"), ("inception-ri", "0")}
    with open(results / "repro-runs.tsv", newline="", encoding="utf-8") as handle:
        runs = {r["set"]: r for r in csv.DictReader(handle, delimiter="\t")}
    assert runs["classify"]["n"] == "inception-s: 2 runs, inception-ri: 1 run"
    assert runs["classify"]["where"] == "here"


def test_collect_classify_refuses_another_experiment_naming_the_setting(tmp_path):
    other = _classify_folder(tmp_path, "inception-s", 1, steps=300)
    with pytest.raises(SystemExit, match=r"fig2_classify\.tsv: not the page's supervised "
                                         r"experiment: steps 300 \(the page's: 150\)"):
        repro.collect(None, None, results=tmp_path, classify=[other])
    assert not (tmp_path / "repro-classify.tsv").exists()


def test_collect_classify_refuses_a_run_given_twice_or_folders_of_other_settings(tmp_path):
    first = _classify_folder(tmp_path / "a", "inception-s", 2)
    again = _classify_folder(tmp_path / "b", "inception-s", 1)  # run 0 once more
    with pytest.raises(SystemExit, match=r"inception-s run 0 is in another folder too"):
        repro.collect(None, None, results=tmp_path, classify=[first, again])
    other = _classify_folder(tmp_path / "c", "inception-ri", 1, lr=0.01)
    with pytest.raises(SystemExit, match=r"made with other settings than"):
        repro.collect(None, None, results=tmp_path, classify=[first, other])
    assert not (tmp_path / "repro-classify.tsv").exists()
