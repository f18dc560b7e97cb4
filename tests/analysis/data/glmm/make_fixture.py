"""Write trials.tsv: the fixture study the lme4 reference fits are made on (run once, committed).

Ten participants of the paper's design (8 fabrics, each the reference of 4 layouts: 32
design trials) and two strategies matched to every participant trial. Participants'
accuracies spread as the paper's (66.9 % ± 14.7 points of true spread), layouts differ in
difficulty (logit SD 0.8), and a matched run's success grows with the touches its
participant used (so the runs matched to one participant share something: their budgets).
Nothing here is the suite's code: numpy draws, one seed::

    python tests/analysis/data/glmm/make_fixture.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def main() -> None:
    rng = np.random.default_rng(20240434)
    fabrics = [f"F{i:02d}" for i in range(1, 9)]
    layouts = [(fabrics[t // 4], t + 1) for t in range(32)]
    difficulty = rng.normal(0.0, 0.8, 32)
    rows = ["participant\tdesign_trial\treference\tgroup\tcorrect\tn_touches"]
    for p in range(1, 11):
        ability = rng.normal(0.85, 0.75)
        touches = np.clip(np.round(rng.normal(rng.normal(6.8, 0.8), 0.9, 32)), 5, 9)
        for (reference, t), z, n in zip(layouts, difficulty, touches, strict=True):
            correct = rng.random() < 1 / (1 + np.exp(-(ability - z)))
            rows.append(f"{p:02d}\t{t}\t{reference}\thumans\t{int(correct)}\t{int(n)}")
            for strategy, level in (("variance", 1.9), ("entropy", 1.6)):
                eta = level + 0.35 * (n - 6.8) - 0.6 * z
                correct = rng.random() < 1 / (1 + np.exp(-eta))
                rows.append(f"{p:02d}\t{t}\t{reference}\t{strategy}\t{int(correct)}\t{int(n)}")
    (HERE / "trials.tsv").write_text("\n".join(rows) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
