"""The README's figures are what benchmarks/readme_figures.py renders from the committed results.

Each section the script owns sits between ``<!-- readme_figures:<name>:start -->`` and
``...:end -->`` markers; its block must equal what the section's function renders from
its results file under benchmarks/results/ alone (nothing is measured here), so a
README number cannot drift from the measurement it quotes.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from benchmarks import readme_figures as figures

ROOT = Path(__file__).resolve().parent.parent




@pytest.mark.parametrize("name", sorted(figures.SECTIONS))
def test_each_readme_block_is_what_the_script_renders_from_its_results(name):
    rendered = figures.SECTIONS[name](False)  # False: render from the results file only
    assert figures.readme_block(name) == rendered.strip("\n"), (
        f"README.md's {name} block differs from benchmarks/results/readme-{name}.tsv: run "
        f"PYTHONPATH=. python benchmarks/readme_figures.py --only {name} --render-only")


def test_the_power_block_quotes_its_results_file():
    # numbers read straight from the committed TSV, not through the renderer
    rows = figures.read_tsv(ROOT / "benchmarks" / "results" / "readme-power.tsv")
    cell = {(r["run"], r["comparison"], r["test"], int(r["n_participants"])): float(r["power"])
            for r in rows}
    block = figures.readme_block("power")
    eight = next(line for line in block.splitlines() if line.startswith("| 8 |"))
    type_i = {(r["run"], r["comparison"], r["test"], int(r["n_participants"])):
              float(r["type_i"]) for r in rows}
    expected = []
    for c, t in (("accuracy", "ttest"), ("accuracy", "wilcoxon"), ("accuracy", "mcnemar"),
                 ("js", "ttest"), ("js", "wilcoxon")):
        expected += [f"{cell[('variance', c, t, 8)]:.3f}", f"{type_i[('variance', c, t, 8)]:.3f}"]
    assert [part.split(" ± ")[0].strip() for part in eight.strip("|").split("|")[1:]] == expected
    # the defaults it was run at: the paper's participants, 66.88 % ± 16.93 % over 32 trials
    assert {(r["humans"], r["humans_sd"], r["trials"]) for r in rows} == {("0.669", "0.1693",
                                                                          "32")}
    assert {r["run"]: r["robot"] for r in rows} == {"variance": "0.9", "yoto": "0.806",
                                                    "pooled": "0.669"}
    # every accuracy test tart power offers keeps its α at the paper's spread (issue 34);
    # the pooled exact McNemar, measured on the same null studies and not offered, does not
    offered = [r for r in rows if r["comparison"] == "accuracy" and r["run"] != "pooled"]
    assert offered and all(float(r["type_i"]) <= 0.065 for r in offered)
    pooled = [float(r["type_i"]) for r in rows if r["run"] == "pooled"]
    assert len(pooled) == 9 and min(pooled) > 0.1


def test_rewriting_replaces_only_the_block_between_the_markers(tmp_path, monkeypatch):
    readme = tmp_path / "README.md"
    start, end = figures.markers("demo")
    readme.write_text(f"# title\n\nbefore\n{start}\nold\n{end}\nafter\n", encoding="utf-8")
    monkeypatch.setattr(figures, "README", readme)
    assert figures.rewrite_readme("demo", "| a |\n| --- |\n") is True
    assert readme.read_text() == f"# title\n\nbefore\n{start}\n| a |\n| --- |\n{end}\nafter\n"
    assert figures.readme_block("demo") == "| a |\n| --- |"
    assert figures.rewrite_readme("demo", "| a |\n| --- |") is False  # unchanged
    readme.write_text(f"{start}\nno end marker\n", encoding="utf-8")
    with pytest.raises(SystemExit, match="needs its two markers"):
        figures.readme_block("demo")


def test_the_readme_command_ci_and_the_suite_timing_run_the_same_pytest_runs():
    import shlex

    expected = [["python", "-m", "pytest", "-q", *phase] for phase in figures.SUITE_PHASES]
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    command = next(line for line in readme.splitlines() if "lint-imports &&" in line)
    in_readme = [shlex.split(part) for part in command.split(" && ")
                 if part.startswith("python -m pytest")]
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    in_ci = [shlex.split(line) for line in ci if line.startswith("python -m pytest")]
    assert in_readme == expected
    assert in_ci == expected
