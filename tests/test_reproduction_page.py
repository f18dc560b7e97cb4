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
        if "n = " in suite and "simulated" not in suite and "no run at its plateau" not in suite:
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
    assert f"{diff:+.1f} points" in line and f"(n = {len(both)} vs {len(both)};" in line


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
                if x.startswith("| DR trend, DR=0.25 above DR=0.5, the three active"))
    # 15/30 - 21/30 = -20.0 points, on 30 trials a side
    assert "-20.0 points" in line and "(n = 30 vs 30; levels 50.0 % and 70.0 %)" in line
    # the paper's gaps, by hand from its Table I: 68.13 - 55.94, 78.44 - 80.94, 81.87 - 79.06
    assert "Variance +12.19; Entropy -2.50; Random +2.81 points (mean +4.17)" in line
    # Newcombe, by hand: Wilson 15/30 [0.3315, 0.6685], 21/30 [0.5212, 0.8334]:
    # -0.2 - sqrt(0.1685^2 + 0.1334^2) = -0.415, -0.2 + sqrt(0.1685^2 + 0.1788^2) = +0.046
    assert "[-41.5, +4.6]" in line and "not shown at this n" in line
    trend = next(x for x in page.splitlines() if x.startswith("| DR trend, DR=0.05 above"))
    assert repro.NOT_RUN in trend  # DR=0.05 was not in this folder


def _table1_file(path: Path, wins: dict[tuple[str, str], tuple[int, int]]) -> None:
    """A Table I trials file: ``(cell, strategy) -> (right, trials)``, right ones first."""
    lines = ["configuration\tstrategy\ttrial\tcorrect"]
    for (cell, strategy), (k, n) in wins.items():
        lines += [f"{cell}\t{strategy}\t{t}\t{int(t < k)}" for t in range(n)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


ACTIVE = ("variance", "entropy", "random")


def test_a_no_effect_row_is_reproduced_only_off_the_ceiling_with_power_to_spare(tmp_path):
    # DR=0.05 against DR=0.25 ("minor"): the paper's own row differs by at most 5.94
    # points (Entropy 84.38 - 78.44). At 60 % in both cells and 400 trials a strategy
    # (1,200 pooled a side) the smallest detectable difference d solves (Fleiss eq. 4.14,
    # no continuity correction) d = 1.95996 sqrt(2 q(1 - q) / 1200)
    # + 0.84162 sqrt((0.24 + p1(1 - p1)) / 1200), p1 = 0.6 + d, q = 0.6 + d / 2; by hand
    # d = 0.0553 (0.03868 + 0.01659 at d = 0.055): 5.5 points < 5.94, reproduced.
    def row(wins):
        _table1_file(tmp_path / repro.FILES["table1"], wins)
        page, _ = repro.render(tmp_path)
        return next(x for x in page.splitlines()
                    if x.startswith("| DR effect, DR=0.05 vs DR=0.25, the three active"))

    line = row({(c, s): (240, 400) for c in ("dr005", "da025") for s in ACTIVE})
    assert "+0.0 points" in line and "| 5.5 points |" in line
    assert "| reproduced (no difference detected, off the ceiling" in line
    # the same levels at 100 trials a strategy (300 a side): the same equation gives
    # d = 0.1086 (0.07613 + 0.03248 at d = 0.108), too coarse to tell "minor" from an
    # effect twice the paper's largest
    line = row({(c, s): (60, 100) for c in ("dr005", "da025") for s in ACTIVE})
    assert "| no difference detected, not counted as reproduced (smallest detectable " \
           "difference 10.9 points is not below the paper's largest cell difference here, " \
           "5.94 points) |" in line
    # at the ceiling (95 %, above the paper's highest cell, 86.56 %), however many trials
    line = row({(c, s): (1900, 2000) for c in ("dr005", "da025") for s in ACTIVE})
    assert "no difference detected, not counted as reproduced (at the ceiling: a level of " \
           "95.0 %, above the paper's highest cell 86.56 %" in line
    # an interval that excludes 0 is an effect the paper says is not there
    line = row({**{("dr005", s): (300, 400) for s in ACTIVE},
                **{("da025", s): (200, 400) for s in ACTIVE}})
    assert "| not reproduced (an effect: the interval excludes 0) |" in line


def test_an_effect_row_says_reproduced_reversed_or_not_shown_from_its_interval(tmp_path):
    def verdict(k_da, k_noda, n=100):
        _table1_file(tmp_path / repro.FILES["table1"],
                     {("da025", "variance"): (k_da, n), ("noda", "variance"): (k_noda, n)})
        page, _ = repro.render(tmp_path)
        line = next(x for x in page.splitlines() if x.startswith("| DA effect, Variance |"))
        return line.split(" | ")[4]

    # 70/100 vs 50/100: Newcombe's interval [+6.4, +32.6] (Wilson 70/100 [0.6041, 0.7810],
    # 50/100 [0.4038, 0.5962]: 0.2 - sqrt(0.0959^2 + 0.0962^2) = 0.064) excludes 0 upwards;
    # the mirror excludes it downwards
    assert verdict(70, 50) == "reproduced"
    assert verdict(50, 70).startswith("reversed")
    assert verdict(55, 50).startswith("not shown at this n")


def test_the_hard_set_stands_beside_the_default_one_with_how_it_was_chosen(tmp_path):
    _table1_file(tmp_path / repro.FILES["table1"],
                 {("da025", s): (95, 100) for s in repro.STRATEGIES})
    _table1_file(tmp_path / repro.FILES["table1_hard"],
                 {**{("da025", s): (70, 100) for s in ACTIVE}, ("da025", "yoto"): (48, 100),
                  **{("noda", s): (50, 100) for s in ACTIVE}, ("noda", "yoto"): (47, 100)})
    fields = ["rung", "pool_fabrics", "fabrics", "structures", "select_1shot", "shots1",
              "shots1_se", "shots2", "shots4", "shots6", "shots6_se", "texture_afc",
              "texture_nn", "chosen"]
    rows = [["1", "9", "a,b,c,d,e,f,g,h", "felt,woven", "0.9", "0.9", "0.02", "0.9", "0.95",
             "0.97", "0.01", "", "", "no"],
            ["2", "18", "a,b,c,d,e,f,g,i", "felt,jersey", "0.45", "0.5", "0.05", "0.55",
             "0.6", "0.7", "0.04", "0.41", "0.6", "yes"],
            ["easy", "25", "F01,F02,F03,F04,F05,F06,F08,F09", "woven", "", "0.89", "0.07",
             "0.9", "0.92", "0.93", "0.05", "0.65", "0.88", "no"]]
    (tmp_path / repro.FILES["hard_selection"]).write_text(
        "\n".join("\t".join(r) for r in [fields, *rows]) + "\n", encoding="utf-8")
    page, block = repro.render(tmp_path)
    assert "### The ablation on the hard fabric set" in page
    # 8 of its 20 cells and strategies have 100 trials, the others none: said, with the n
    assert "**This sweep stopped at 0–100 trials a cell and strategy**, short of the " \
           "protocol's 100" in page
    # the levels side by side: the paper's, the default set's and the hard set's
    assert "| DA, DR=0.25 | Variance | 68.13 % | 95.0 % (n = 100) | 70.0 % (n = 100) |" in page
    assert "| No DA | YOTO | 49.22 % | not run | 47.0 % (n = 100) |" in page
    # where they lie: the paper's active cells 50.00 (No DA, Variance) to 86.56 % (DR=0.05,
    # Random), its YOTO 46.88 (DA, DR=0.25) to 50.00 % (DR=0.05), by hand from its Table I
    assert ("the active strategies (Variance, Entropy, Random) 50.00–86.56 % in the paper, "
            "95.0 %–95.0 % on the default set, 50.0 %–70.0 % on the hard set; YOTO "
            "46.88–50.00 %, 95.0 %–95.0 % and 47.0 %–48.0 %") in page
    # how it was chosen: every rung, the chosen one marked, the default set measured alike
    assert "| 2 | 18 | a b c d e f g i | felt, jersey | 50.0 % ± 5.0 | 70.0 % ± 4.0 | " \
           "**yes** |" in page
    assert "| the default set (F01–F06, F08, F09) | 25 |" in page
    assert "41.0 % on the chosen set and 65.0 % on the default one" in page
    # the hard set's effect rows, apart from the default set's: 210/300 vs 150/300 pooled
    line = next(x for x in page.splitlines()
                if x.startswith("| DA effect, the three active strategies pooled (hard set) |"))
    assert "+20.0 points" in line and "| reproduced |" in line
    assert "On the hard fabric set: +20.0 points" in block
    assert "DA effect, the three active strategies pooled (hard set)" in block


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

    key = {"settings": {"train_per_fabric": 10, "val_per_fabric": 20, "steps": 3000,
                        "eval_every": 25, "patience": 10, "batch_size": 32, "lr": 0.001,
                        "input_size": [96, 128], "seed": 0, "device": "cpu", **settings},
           "fabrics": ["F01", "F02", "F03", "F04", "F05", "F06", "F08", "F09"],
           "touches": "synthetic:wovens", "trunk": "tactile-v1", "imagenet_weights": None}
    folder = root / model / "derivatives" / "tart-robot" / "classify"
    folder.mkdir(parents=True)
    (folder / "fig2_classify.json").write_text(json.dumps(key), encoding="utf-8")
    lines = ["model\trun\tstep\tsplit\taccuracy"]
    for run in range(runs):
        for step in (0, 25):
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
    # the fixture's runs stop after one evaluation: none at a plateau
    assert runs["classify"]["n"] == ("inception-s: 2 runs (0 at the plateau), inception-ri: "
                                     "1 run (0 at the plateau)")
    assert runs["classify"]["where"] == "here"


def test_collect_classify_refuses_another_experiment_naming_the_setting(tmp_path):
    other = _classify_folder(tmp_path, "inception-s", 1, steps=300)
    with pytest.raises(SystemExit, match=r"fig2_classify\.tsv: not the page's supervised "
                                         r"experiment: steps 300 \(the page's: 3000\)"):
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


def test_collect_classify_reads_the_curve_of_a_run_still_training_from_its_checkpoint(tmp_path):
    import json

    import torch

    ri = _classify_folder(tmp_path, "inception-ri", 0)
    record = ri / "derivatives" / "tart-robot" / "classify"
    (record / "fig2_classify.tsv").unlink()  # no run finished yet
    settings = json.loads((record / "fig2_classify.json").read_text())["settings"]
    (record / "checkpoints").mkdir()
    rows = [{"model": "inception-ri", "run": 0, "step": t, "split": split, "accuracy": a}
            for t, a in ((0, 0.125), (25, 0.5), (50, 0.625)) for split in ("train", "val")]
    key = {"model": "inception-ri", "run": 0, "settings": settings}
    torch.save({"key": key, "step": 50, "rows": rows}, record / "checkpoints" / "a.pt")
    other = {**key, "settings": {**settings, "lr": 0.01}}  # another experiment's: not read
    torch.save({"key": other, "step": 25, "rows": rows[:4]}, record / "checkpoints" / "b.pt")
    results = tmp_path / "results"
    results.mkdir()
    repro.collect(None, None, results=results, classify=[ri])
    with open(results / "repro-classify.tsv", newline="", encoding="utf-8") as handle:
        got = [(r["step"], r["split"], float(r["accuracy"]))
               for r in csv.DictReader(handle, delimiter="\t")]
    assert got == [(str(r["step"]), r["split"], r["accuracy"]) for r in rows]
    page, _ = repro.render(results)
    line = next(x for x in page.splitlines() if x.startswith("| inception-ri final"))
    assert "no run at its plateau (n = 0 of 1; 1 run not at a plateau (last evaluation " \
           "at step 50))" in line
    assert "| 50 | 62.5 % (1 run) |" in page  # its learning curve, in the page


def _fig2_file(path: Path, curves: dict[tuple[str, int], list[float]]) -> None:
    lines = ["model\trun\tstep\tsplit\taccuracy"]
    for (model, run), values in curves.items():
        lines += [f"{model}\t{run}\t{25 * i}\tval\t{v}" for i, v in enumerate(values)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def test_fig2_judges_ri_against_s_only_from_runs_at_their_plateau(tmp_path):
    # a run at its plateau: 10 evaluations after its best, none above it (patience 10);
    # its accuracy there is the mean of those 10
    s_runs = {("inception-s", 0): [0.1, 0.8] + [0.7] * 10,
              ("inception-s", 1): [0.1, 0.9] + [0.8] * 10}
    rising = {("inception-ri", 0): [0.1, 0.3, 0.5], ("inception-ri", 1): [0.1, 0.4, 0.6]}
    _fig2_file(tmp_path / repro.FILES["classify"], {**s_runs, **rising})
    page, _ = repro.render(tmp_path)
    line = next(x for x in page.splitlines() if x.startswith("| inception-s final"))
    # mean 0.75, SD 0.0707 over 2 runs: t(1) 12.706 * 0.05 = 0.635 either side
    assert "75.0 % [11.5 %, 138.5 %]" in line or "75.0 % [11.5 %, 100.0 %]" in line
    assert "(n = 2 runs at the plateau; stopped at steps 275–275)" in line
    ri = next(x for x in page.splitlines() if x.startswith("| Inception-RI above"))
    assert "not judged (no plateau to judge from)" in ri
    # the same RI runs carried on to a plateau above S's: judged, with Welch's interval
    plateaued = {("inception-ri", 0): [0.1, 0.95] + [0.9] * 10,
                 ("inception-ri", 1): [0.1, 0.97] + [0.92] * 10}
    _fig2_file(tmp_path / repro.FILES["classify"], {**s_runs, **plateaued})
    page, _ = repro.render(tmp_path)
    ri = next(x for x in page.splitlines() if x.startswith("| Inception-RI above"))
    # 0.91 - 0.75 = +16.0 points; Welch SE sqrt(0.0141^2/2 + 0.0707^2/2) = 0.0510,
    # df = 1.08 (Welch-Satterthwaite), so the interval is wide and includes 0
    assert "+16.0 points" in ri and "(n = 2 vs 2 runs at their plateau)" in ri
    assert "not shown at this n" in ri


def test_the_page_measures_the_hard_sweep_against_the_trials_its_protocol_asks_for():
    from robot.execution.sweep import load_sweep

    sweep = load_sweep("robot-sweep-ablation-hard")
    assert {c.protocol.layouts.random.trials for c in sweep.cells} == {repro.HARD_TRIALS}
