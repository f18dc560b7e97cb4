"""Type I error of the mixed model with a site intercept, on simulated multi-site studies.

A multi-site report (``tart analyze SITE_A SITE_B ...``) fits the participants-vs-robot
mixed model with one more crossed grouping, the site (``(1 | layout) + (1 | site)``).
Whether that keeps the test's α is checked here by simulation, as issue 34 checked the
model itself (``benchmarks/bench_power_alpha.py``): studies with no difference — the
robot as accurate as the participants, 66.9 % at a typical site, participants spread
about as the paper's (SD 16.93 % over 32 trials) — at ``sites`` sites of ``per_site`` participants,
where a site shifts everyone's log-odds there, participants and robot alike, by a draw
of Normal(0, ``site_sd``) (a site whose fabrics or set-up make the task harder). Each
study is fitted with the site grouping and without it; the share of studies with
p < 0.05 is each one's type I error (± its Monte-Carlo SE).

The robot runs matched to the participants are drawn from the participants' own
distribution of abilities (``tart power --robot-sd`` alike), so the null holds exactly at
every site whatever the shift. Rows go to ``benchmarks/results/site-alpha.tsv``, and
``--write-docs`` renders them into ``docs/analysis.md`` (between the
``bench_site_alpha`` markers; ``tests/analysis/test_site_alpha.py`` keeps the two equal)::

    PYTHONPATH=. python benchmarks/bench_site_alpha.py [--sims 400] [--workers 2] [--write-docs]
    PYTHONPATH=. python benchmarks/bench_site_alpha.py --render-only --write-docs
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
from scipy.special import expit, logit

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks._doc_block import read_block, write_block  # noqa: E402
from benchmarks._tsv import read_rows, write_rows  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results" / "site-alpha.tsv"
DOC = ROOT / "docs" / "analysis.md"
DOC_MARKERS = ("<!-- bench_site_alpha:start -->", "<!-- bench_site_alpha:end -->")
FIELDS = ["sites", "per_site", "site_sd", "model", "rejected", "mc_se", "n_sim", "seed",
          "cpu_s", "load_before", "load_after"]
CONDITIONS = [(2, 5, 0.0), (2, 5, 0.8), (4, 5, 0.0), (4, 5, 0.8), (3, 10, 0.8)]
"""(sites, participants per site, SD of the site shift in log-odds)."""


def study_ps(args: tuple) -> tuple[float, float]:
    """The mixed model's p of one study, with the site grouping and without it."""
    from analysis.glmm import difference_test, fit_logistic_glmm, mixed_terms

    h, r, site_of = args
    n, trials = h.shape
    unit = np.tile(np.repeat(np.arange(n), trials), 2)
    layout = np.tile(np.arange(trials), 2 * n)
    robot = np.repeat([0.0, 1.0], n * trials)
    site = site_of[unit]
    y = np.concatenate([h.ravel(), r.ravel()]).astype(np.float64)
    x = np.column_stack([np.ones(len(y)), robot])
    out = []
    for shared in ([("layout", layout, trials), ("site", site, int(site_of.max()) + 1)],
                   [("layout", layout, trials)]):
        fit = fit_logistic_glmm(y, x, mixed_terms(robot, unit, n, shared),
                                names=("(Intercept)", "robot"))
        p = difference_test(fit, n)["p_val"]
        out.append(1.0 if math.isnan(p) else p)
    return out[0], out[1]


def simulate(sites: int, per_site: int, site_sd: float, sims: int, seed: int
             ) -> list[tuple]:
    """``sims`` null studies: the outcomes of participants and matched robot runs, each
    participant's site.

    Participants and the runs matched to them have abilities of one distribution
    (log-odds Normal(logit 0.669, 0.8): accuracies with an SD near the paper's 16.9 %
    over 32 trials), so the two groups do not differ at any site; a site adds its shift
    to both. 32 trials each, layouts alike.
    """
    rng = np.random.default_rng([seed, sites, per_site, int(site_sd * 100), 0x517E])
    n = sites * per_site
    site_of = np.repeat(np.arange(sites), per_site)
    studies = []
    for _ in range(sims):
        shift = rng.normal(0.0, site_sd, sites)[site_of] if site_sd > 0 else np.zeros(n)
        people = rng.normal(logit(0.669), 0.8, n) + shift
        runs = rng.normal(logit(0.669), 0.8, n) + shift
        h = rng.random((n, 32)) < expit(people)[:, None]
        r = rng.random((n, 32)) < expit(runs)[:, None]
        studies.append((h, r, site_of))
    return studies


def render_doc(rows: list[dict]) -> str:
    """docs/analysis.md's block: the type I error of each condition, with and without site."""
    cells = {(int(r["sites"]), int(r["per_site"]), float(r["site_sd"]), r["model"]): r
             for r in rows}
    conditions = list(dict.fromkeys(k[:3] for k in cells))
    sims = sorted({int(r["n_sim"]) for r in rows})
    loads = [float(r[k]) for r in rows for k in ("load_before", "load_after")]

    def cell(key) -> str:
        r = cells.get(key)
        return "—" if r is None else (f"{100 * float(r['rejected']):.1f} % "
                                      f"± {100 * float(r['mc_se']):.1f}")

    lines = [
        f"Type I error of the mixed model's test with several sites, measured by "
        f"`benchmarks/bench_site_alpha.py` ({' / '.join(map(str, sims))} simulated studies "
        f"a condition, load average {min(loads):.1f}–{max(loads):.1f}): no difference "
        "between participants and robot, 66.9 % at a typical site, participants and the "
        "robot runs matched to them drawn from one spread of abilities (log-odds SD 0.8), "
        "32 trials each, and each site shifting the log-odds of everyone there, "
        "participants and robot alike, by a draw of Normal(0, site SD). The share of "
        "studies with p < 0.05 (± its Monte-Carlo SE), the model fitted with "
        "`(1 | site)` (what `tart analyze` fits with several folders) and without it:", "",
        "| sites × participants | site SD (log-odds) | with the site intercept | without |",
        "| --- | --- | --- | --- |"]
    for sites, per_site, sd in conditions:
        lines.append(f"| {sites} × {per_site} | {sd:.1f} | "
                     f"{cell((sites, per_site, sd, 'with site'))} | "
                     f"{cell((sites, per_site, sd, 'without site'))} |")
    mine = [float(r["rejected"]) for r in rows if r["model"] == "with site"]
    if mine:
        fewest = min(int(r["n_sim"]) for r in rows)
        lines += ["", (
            f"With the site intercept the rates lie between {100 * min(mine):.1f} and "
            f"{100 * max(mine):.1f} %; {fewest} studies resolve a rate of 5 % to about "
            f"± {300 * math.sqrt(0.05 * 0.95 / fewest):.1f} points (three Monte-Carlo "
            "SEs), so they rule out a test that rejects much more often than it should, "
            "not a departure of a point or two.")]
    return "\n".join(lines)


def doc_block(text: str | None = None) -> str:
    """What docs/analysis.md holds between the markers."""
    return read_block(DOC, DOC_MARKERS, text)


def write_doc(block: str) -> bool:
    return write_block(DOC, DOC_MARKERS, block)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sims", type=int, default=400)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--write-docs", action="store_true",
                        help="render the results into docs/analysis.md")
    parser.add_argument("--render-only", action="store_true",
                        help="measure nothing: render the results file")
    args = parser.parse_args(argv)
    if args.render_only:
        rows = read_rows(RESULTS)
        print(render_doc(rows))
        if args.write_docs:
            print(f"docs/analysis.md {'rewritten' if write_doc(render_doc(rows)) else 'unchanged'}")
        return 0
    rows = []
    for sites, per_site, site_sd in CONDITIONS:
        before, cpu = f"{os.getloadavg()[0]:.1f}", time.process_time()
        studies = simulate(sites, per_site, site_sd, args.sims, args.seed)
        if args.workers > 1:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            with ProcessPoolExecutor(args.workers,
                                     mp_context=multiprocessing.get_context("fork")) as pool:
                ps = list(pool.map(study_ps, studies, chunksize=8))
        else:
            ps = [study_ps(s) for s in studies]
        cpu = time.process_time() - cpu
        for j, model in enumerate(("with site", "without site")):
            rejected = float(np.mean([p[j] < 0.05 for p in ps]))
            se = math.sqrt(rejected * (1 - rejected) / len(ps))
            rows.append({"sites": sites, "per_site": per_site, "site_sd": site_sd,
                         "model": model, "rejected": f"{rejected:.4f}", "mc_se": f"{se:.4f}",
                         "n_sim": len(ps), "seed": args.seed, "cpu_s": f"{cpu:.1f}",
                         "load_before": before, "load_after": f"{os.getloadavg()[0]:.1f}"})
            print(f"{sites} sites x {per_site}, site SD {site_sd}: {model:12s} rejects "
                  f"{100 * rejected:5.1f} % ± {100 * se:.1f} of {len(ps)} null studies",
                  flush=True)
        write_rows(RESULTS, FIELDS, rows)
    if args.write_docs:
        print(f"docs/analysis.md {'rewritten' if write_doc(render_doc(rows)) else 'unchanged'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
