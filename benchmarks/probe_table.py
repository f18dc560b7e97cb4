"""The few-shot probe's leave-one-family-out table, rendered from a probe.tsv.

Run:  PYTHONPATH=. python benchmarks/probe_table.py PROBE_TSV
          [--representations simclr-bg,simclr-bg-aug] [--labels "tactile-v1 recipe,..."]
          [--families F,...] [--seeds-of FAMILY]

One row per held-out family (in the catalogue's family order, then any others), one
column per representation, each cell the probe's accuracy at 1 / 2 / 3 touches per
comparison fabric; the last row is the mean over the families (when there are several).
``bench_representations.py`` writes the file.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from robot.fabrics.catalogue import FAMILIES


def read_probe(path: Path) -> pd.DataFrame:
    """The probe rows of ``path`` (one per family, representation and shot count)."""
    table = pd.read_csv(path, sep="\t")
    missing = {"held_out", "representation", "shots", "accuracy"} - set(table.columns)
    if missing:
        raise SystemExit(f"{path}: not a probe table (no {', '.join(sorted(missing))})")
    return table.drop_duplicates(["held_out", "representation", "shots"], keep="last")


def wide_probe_table(probe: pd.DataFrame, representations: list[str],
                     labels: list[str] | None = None) -> str:
    """Markdown: families x representations, cells ``1-shot / 2-shot / 3-shot``.

    Examples
    --------
    >>> rows = [{"held_out": f, "representation": "r", "shots": s, "accuracy": a}
    ...         for f, acc in (("knit", (0.6, 0.7, 0.8)), ("woven", (0.8, 0.9, 0.9)))
    ...         for s, a in zip((1, 2, 3), acc)]
    >>> print(wide_probe_table(pd.DataFrame(rows), ["r"]))
    | held-out family | r |
    | --- | --- |
    | woven | 0.80 / 0.90 / 0.90 |
    | knit | 0.60 / 0.70 / 0.80 |
    | mean of the 2 families | 0.70 / 0.80 / 0.85 |
    """
    labels = labels or representations
    known = list(FAMILIES)
    families = sorted(dict.fromkeys(probe["held_out"]),
                      key=lambda f: known.index(f) if f in known else len(known))
    cell = probe.set_index(["held_out", "representation", "shots"])["accuracy"]
    lines = ["| held-out family | " + " | ".join(labels) + " |",
             "| --- |" + " --- |" * len(labels)]

    def fmt(values: list[float]) -> str:
        return " / ".join(f"{v:.2f}" for v in values)

    for family in families:
        lines.append(f"| {family} | " + " | ".join(
            fmt([cell[(family, r, s)] for s in (1, 2, 3)]) for r in representations) + " |")
    if len(families) > 1:
        lines.append(f"| mean of the {len(families)} families | " + " | ".join(
            fmt([sum(cell[(f, r, s)] for f in families) / len(families) for s in (1, 2, 3)])
            for r in representations) + " |")
    return "\n".join(lines)


def seed_probe_table(probe: pd.DataFrame, family: str, recipes: list[str]) -> str:
    """Markdown: one held-out family, a row per recipe, a column per trunk seed.

    A recipe's trunk of seed 0 is named ``recipe``, of seed N ``recipe-tN``
    (``bench_representations.py --trunk-seed N``); cells ``1-shot / 2-shot / 3-shot``,
    the last column their mean over the seeds run.

    Examples
    --------
    >>> rows = [{"held_out": "felt", "representation": name, "shots": s, "accuracy": a}
    ...         for name, acc in (("b", 0.7), ("b-t1", 0.8)) for s, a in ((1, acc), (2, acc),
    ...                                                                   (3, acc))]
    >>> print(seed_probe_table(pd.DataFrame(rows), "felt", ["b"]))
    | recipe | seed 0 | seed 1 | mean of the seeds |
    | --- | --- | --- | --- |
    | b | 0.70 / 0.70 / 0.70 | 0.80 / 0.80 / 0.80 | 0.75 / 0.75 / 0.75 |
    """
    rows = probe[probe["held_out"] == family]
    cell = rows.set_index(["representation", "shots"])["accuracy"]
    names = set(rows["representation"])

    def seeds_of(recipe: str) -> dict[int, str]:
        found = {0: recipe} if recipe in names else {}
        for name in names:
            tail = name.removeprefix(recipe + "-t")
            if name.startswith(recipe + "-t") and tail.isdigit():
                found[int(tail)] = name
        return dict(sorted(found.items()))  # summed in seed order: the same digits every run

    runs = {r: seeds_of(r) for r in recipes}
    seeds = sorted({k for found in runs.values() for k in found})
    lines = ["| recipe | " + " | ".join(f"seed {k}" for k in seeds) + " | mean of the seeds |",
             "| --- |" + " --- |" * (len(seeds) + 1)]
    for recipe, found in runs.items():
        cells = [" / ".join(f"{cell[(found[k], s)]:.2f}" for s in (1, 2, 3)) if k in found
                 else "" for k in seeds]
        mean = " / ".join(f"{sum(cell[(n, s)] for n in found.values()) / len(found):.2f}"
                          for s in (1, 2, 3))
        lines.append(f"| {recipe} | " + " | ".join(cells) + f" | {mean} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("probe", type=Path)
    parser.add_argument("--representations", help="columns, in order (default: all)")
    parser.add_argument("--labels", help="their headers, comma-separated (default: the names)")
    parser.add_argument("--families", help="rows: these held-out families (default: all)")
    parser.add_argument("--seeds-of", metavar="FAMILY",
                        help="instead: FAMILY's table of the --representations' trunk seeds")
    args = parser.parse_args()
    probe = read_probe(args.probe)
    representations = (args.representations.split(",") if args.representations
                       else list(dict.fromkeys(probe["representation"])))
    unknown = set(representations) - set(probe["representation"])
    if unknown:
        raise SystemExit(f"{args.probe}: no rows of {', '.join(sorted(unknown))}")
    if args.seeds_of:
        print(seed_probe_table(probe, args.seeds_of, representations))
        return
    labels = args.labels.split(",") if args.labels else None
    if args.families:
        probe = probe[probe["held_out"].isin(args.families.split(","))]
    print(wide_probe_table(probe[probe["representation"].isin(representations)],
                           representations, labels))


if __name__ == "__main__":
    main()
