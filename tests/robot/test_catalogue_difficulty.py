"""The default catalogue is neither trivial nor impossible (on real synthetic touches)."""

from __future__ import annotations

import pytest

pytest.importorskip("taxim")
pytest.importorskip("skimage")

from robot.sensors.synthetic import SyntheticSensor
from robot.survey.difficulty import measure_difficulty

pytestmark = [pytest.mark.slow, pytest.mark.sim]


def test_subtle_pairs_are_more_confusable_than_different_weaves(tmp_path):
    """F03 is F01 woven the other way round; F14 is a canvas and F18 a sateen."""
    sensor = SyntheticSensor(cache_dir=tmp_path)
    fabrics = ["F01", "F03", "F14", "F18"]
    result = measure_difficulty(sensor, fabrics, touches=6, seed=0, trials=1000)
    c = (result.pair_confusion + result.pair_confusion.T) / 2
    subtle = c[0, 1]
    others = [c[a, b] for a in range(4) for b in range(a + 1, 4) if (a, b) != (0, 1)]
    assert subtle > 0.35         # near the 0.5 of indistinguishable fabrics
    assert max(others) < 0.25    # different weaves are easy for plain texture features
    assert 0.3 < result.afc_accuracy < 0.95
