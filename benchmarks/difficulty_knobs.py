"""How the difficulty knobs move the texture-feature difficulty of a set of fabrics.

Run from the repository root::

    PYTHONPATH=$PWD python benchmarks/difficulty_knobs.py [--touches 12] [--fabrics F01,...]

For each variant (the default catalogue; more pixel noise; lighter or deeper
presses; F02 made closer to F01) it prints the 1-NN accuracy, the one-touch
4AFC accuracy and the same-vs-different AUC of :mod:`robot.survey.difficulty` on the
chosen fabrics (default: the 8 most confused by texture features). The
calibration of the trial loop's CNN uses the same knobs.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from robot.fabrics.catalogue import default_catalogue_path
from robot.sensors.interface import PoseLimits
from robot.sensors.synthetic import SyntheticSensor
from robot.survey.difficulty import measure_difficulty

HARDEST = "F06,F08,F01,F03,F02,F04,F05,F09"


def _edited(tmp: Path, name: str, old: str, new: str) -> Path:
    text = default_catalogue_path().read_text(encoding="utf-8")
    if old not in text:
        raise SystemExit(f"catalogue has changed: cannot find {old!r}")
    path = tmp / f"{name}.yaml"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    return path


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--touches", type=int, default=12)
    parser.add_argument("--trials", type=int, default=3000)
    parser.add_argument("--fabrics", default=HARDEST)
    parser.add_argument("--cache-dir", default=None, help="touch cache (default: the user's)")
    args = parser.parse_args()
    fabrics = args.fabrics.split(",")
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        closer_f02 = ("  - id: F02\n    like: F01           # lighter denim: 8 % more ends, "
                      "slightly finer warp\n    name: denim 12 oz, 3/1 right-hand twill\n"
                      "    ends_per_cm: 28\n    picks_per_cm: 19\n    warp_diameter_mm: 0.39\n")
        variants = [
            ("default catalogue and poses", None, None),
            ("noise_sd 1.5 -> 4", _edited(tmp, "noise4", "noise_sd: 1.5", "noise_sd: 4.0"), None),
            ("noise_sd 1.5 -> 8", _edited(tmp, "noise8", "noise_sd: 1.5", "noise_sd: 8.0"), None),
            ("light presses, depth 0.1-0.4 mm", None, PoseLimits(depth_mm=(0.1, 0.4))),
            ("firm presses, depth 0.5-0.8 mm", None, PoseLimits(depth_mm=(0.5, 0.8))),
            ("F02 closer to F01 (27 ends, 0.41 mm)",
             _edited(tmp, "closer", closer_f02, closer_f02.replace("ends_per_cm: 28",
                                                                   "ends_per_cm: 27")
                     .replace("warp_diameter_mm: 0.39", "warp_diameter_mm: 0.41")), None),
        ]
        print(f"fabrics: {' '.join(fabrics)}; {args.touches} touches each; "
              f"{args.trials} 4AFC trials")
        print(f"{'variant':<40} {'1-NN':>6} {'4AFC':>6} {'AUC':>6}  most confused pair")
        for label, catalogue, limits in variants:
            sensor = SyntheticSensor(catalogue, cache_dir=args.cache_dir)
            result = measure_difficulty(sensor, fabrics, touches=args.touches,
                                        trials=args.trials, limits=limits)
            a, b, err = result.hardest_pairs(1)[0]
            print(f"{label:<40} {result.nn_accuracy:>6.3f} {result.afc_accuracy:>6.3f} "
                  f"{result.same_different_auc:>6.3f}  {a}-{b} {err:.2f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
