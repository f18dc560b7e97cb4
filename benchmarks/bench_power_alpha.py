"""Type I error and power of every human-robot accuracy test, the mixed model included.

The issue-34 check: with no difference (a robot exactly as accurate as the
participants' mean, 66.9 %; participants spread as the paper's, SD 16.93 % over 32
trials), every test the report offers must reject at most 6.5 % of 2,000 simulated
studies at α = 0.05, at 6, 10 and 20 participants, with layouts alike and with
layouts that differ in difficulty as the simulator's do with a similarity matrix
(``--layout-sd 0.8``: the simulator's difficulty slope 0.8 on standardised
confusability, the same layouts hard for participants and robot); and the power
against Variance's 90 % is what ``tart power`` reports. The mixed model fits every
simulated study (about 20 ms of CPU each, measured here), which is why this runs
here and not in the test suite (``tests/analysis/test_power_alpha.py`` reads the
results file and runs a smaller check)::

    PYTHONPATH=. python benchmarks/bench_power_alpha.py            # all conditions
    PYTHONPATH=. python benchmarks/bench_power_alpha.py --sims 500 --only power

Each condition's rows are appended to ``benchmarks/results/power-alpha.tsv`` as it
finishes (one ``tart power`` setting: the same functions, seeds and tests), with the
CPU seconds it took and the load average around it.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks._tsv import read_rows, write_rows  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results" / "power-alpha.tsv"
FIELDS = ["condition", "robot", "layout_sd", "n_participants", "test", "rejected", "mc_se",
          "n_sim", "seed", "cpu_s", "wall_s", "load_before", "load_after"]
CONDITIONS = {
    "null": {"robot": 0.669, "layout_sd": 0.0},
    "null-layouts": {"robot": 0.669, "layout_sd": 0.8},
    "power": {"robot": 0.90, "layout_sd": 0.0},
}
"""The settings measured: no difference with layouts alike and differing; Variance's 90 %."""
SIZES = (6, 10, 20)
TESTS = ("mixed", "ttest", "wilcoxon", "mcnemar")


def measure(condition: str, sims: int, workers: int, seed: int) -> list[dict[str, str]]:
    """Simulate one condition at every size with every test; its rows."""
    from analysis.power import power_accuracy

    settings = CONDITIONS[condition]
    load_before = f"{os.getloadavg()[0]:.1f}"
    started, cpu = time.perf_counter(), _cpu()
    rows = power_accuracy(SIZES, 0.669, settings["robot"], 0.1693, 0.0, 32, 0.05, sims, seed,
                          TESTS, layout_sd=settings["layout_sd"], workers=workers)
    wall, cpu = time.perf_counter() - started, _cpu() - cpu
    load_after = f"{os.getloadavg()[0]:.1f}"
    return [{"condition": condition, "robot": f"{settings['robot']:g}",
             "layout_sd": f"{settings['layout_sd']:g}", "n_participants": str(r.n_participants),
             "test": r.test, "rejected": repr(float(r.power)), "mc_se": repr(float(r.mc_se)),
             "n_sim": str(r.n_sim), "seed": str(seed), "cpu_s": f"{cpu:.0f}",
             "wall_s": f"{wall:.0f}", "load_before": load_before, "load_after": load_after}
            for r in rows.itertuples()]


def _cpu() -> float:
    import resource

    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sims", type=int, default=2000)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--seed", type=int, default=34)
    parser.add_argument("--only", choices=sorted(CONDITIONS), action="append")
    args = parser.parse_args(argv)
    for condition in args.only or list(CONDITIONS):
        rows = measure(condition, args.sims, args.workers, args.seed)
        kept = [r for r in (read_rows(RESULTS) if RESULTS.exists() else [])
                if r["condition"] != condition]
        write_rows(RESULTS, FIELDS, kept + rows)
        for r in rows:
            print(f"{condition:13s} n={r['n_participants']:>2s} {r['test']:9s} "
                  f"{float(r['rejected']):.3f} ± {float(r['mc_se']):.3f}  "
                  f"(cpu {r['cpu_s']} s, load {r['load_before']}-{r['load_after']})",
                  flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
