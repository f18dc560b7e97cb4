"""How hard is a fabric catalogue? Texture features, nearest neighbours and a linear probe.

A catalogue that any texture statistic separates perfectly makes every
strategy look the same; one that nothing separates makes them all guess. This
module measures where a set of fabrics lies, with classical rotation-invariant
texture features of each touch (the trial loop's CNN is calibrated later):

- **LBP**: histograms of uniform rotation-invariant local binary patterns
  (Ojala, Pietikäinen & Mäenpää 2002) at radii 1, 2 and 3 px
  (``skimage.feature.local_binary_pattern``, method ``"uniform"``);
- **Gabor**: the mean energy of a Gabor filter bank at four frequencies and
  eight orientations, summarised per frequency by the mean, maximum and
  minimum over orientation (rotation-invariant), computed on the
  high-passed luminance.

On the standardised features it reports

- ``nn_accuracy``: leave-one-out 1-nearest-neighbour accuracy over all touches
  (``n``-way; chance ``1/n``);
- ``probe_accuracy``: a ridge-regression linear probe trained on half the
  touches of every fabric and tested on the other half;
- ``afc_accuracy``: the task itself with one touch per object (YOTO): a
  reference touch and four comparison touches, one of the reference's fabric;
  the answer is the comparison nearest to the reference (chance 0.25);
- ``same_different_auc``: the probability that two touches of one fabric are
  nearer than two touches of different fabrics;
- ``pair_confusion``: for each pair of fabrics, the 2AFC error rate
  ``P(d(a, a') > d(a, b))`` over touches; the most confused pairs and a
  greedy hardest subset of ``k`` fabrics come from it.

Examples
--------
>>> from robot.sensors.synthetic import SyntheticSensor  # doctest: +SKIP
>>> result = measure_difficulty(SyntheticSensor(), touches=12)  # doctest: +SKIP
>>> print(result.summary())  # doctest: +SKIP
"""

from __future__ import annotations

import itertools
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.ndimage import gaussian_filter

from robot.sensors.interface import PoseLimits, Sensor, sample_pose

__all__ = [
    "DifficultyResult",
    "difficulty_from_features",
    "gabor_features",
    "hardest_subset",
    "lbp_features",
    "measure_difficulty",
    "texture_features",
]

_LBP_SETTINGS = ((8, 1.0), (16, 2.0), (24, 3.0))
_GABOR_FREQS = (0.06, 0.12, 0.2, 0.3)  # cycles per pixel
_GABOR_ORIENTS = 8


def _luminance(image: np.ndarray) -> np.ndarray:
    """High-passed luminance: the texture, without the sensor's lighting gradient."""
    gray = image.astype(np.float64) @ np.array([0.299, 0.587, 0.114])
    return gray - gaussian_filter(gray, 8.0)


def lbp_features(image: np.ndarray) -> np.ndarray:
    """Concatenated normalised histograms of uniform LBP codes at radii 1, 2, 3 px."""
    from skimage.feature import local_binary_pattern

    # integer codes: LBP compares neighbours, float round-off must not flip bits
    gray = np.rint(_luminance(image) * 4.0).astype(np.int32)
    parts = []
    for points, radius in _LBP_SETTINGS:
        codes = local_binary_pattern(gray, points, radius, method="uniform")
        hist = np.bincount(codes.astype(np.int64).ravel(), minlength=points + 2)
        parts.append(hist / hist.sum())
    return np.concatenate(parts)


def _gabor_bank(shape: tuple[int, int]) -> np.ndarray:
    """Frequency responses of the Gabor bank, shape (freqs, orients, H, W)."""
    fy = np.fft.fftfreq(shape[0])[:, None]
    fx = np.fft.fftfreq(shape[1])[None, :]
    bank = np.empty((len(_GABOR_FREQS), _GABOR_ORIENTS, *shape))
    for i, f0 in enumerate(_GABOR_FREQS):
        sigma_f = f0 / 3.0  # one-third-octave-ish bandwidth
        for j in range(_GABOR_ORIENTS):
            theta = np.pi * j / _GABOR_ORIENTS
            u = fx * np.cos(theta) + fy * np.sin(theta)
            v = -fx * np.sin(theta) + fy * np.cos(theta)
            bank[i, j] = np.exp(-((u - f0) ** 2 + v ** 2) / (2 * sigma_f ** 2))
    return bank


_BANKS: dict[tuple[int, int], np.ndarray] = {}


def gabor_features(image: np.ndarray) -> np.ndarray:
    """Per frequency: mean, max and min over orientation of the log Gabor energy."""
    gray = _luminance(image)
    bank = _BANKS.get(gray.shape)
    if bank is None:
        bank = _BANKS.setdefault(gray.shape, _gabor_bank(gray.shape))
    spectrum = np.fft.fft2(gray)
    energy = np.abs(np.fft.ifft2(spectrum[None, None] * bank)).mean(axis=(-2, -1))
    log_energy = np.log(energy + 1e-9)
    return np.concatenate([log_energy.mean(1), log_energy.max(1), log_energy.min(1)])


def texture_features(image: np.ndarray) -> np.ndarray:
    """LBP and Gabor features of one tactile image, concatenated."""
    return np.concatenate([lbp_features(image), gabor_features(image)])


@dataclass
class DifficultyResult:
    """Figures of :func:`difficulty_from_features` (see the module docstring)."""

    fabrics: list[str]
    touches: int
    nn_accuracy: float
    probe_accuracy: float
    afc_accuracy: float
    afc_trials: int
    same_different_auc: float
    pair_confusion: np.ndarray = field(repr=False)
    hardest: list[str] = field(default_factory=list)

    def hardest_pairs(self, n: int = 5) -> list[tuple[str, str, float]]:
        """The ``n`` fabric pairs with the highest 2AFC error, most confused first."""
        pairs = [(self.fabrics[i], self.fabrics[j], float(self.pair_confusion[i, j]))
                 for i, j in itertools.combinations(range(len(self.fabrics)), 2)]
        return sorted(pairs, key=lambda p: -p[2])[:n]

    def summary(self) -> str:
        n = len(self.fabrics)
        lines = [
            f"fabrics: {n}, touches per fabric: {self.touches}",
            f"1-NN accuracy (leave-one-out, {n}-way, chance {1 / n:.3f}): "
            f"{self.nn_accuracy:.3f}",
            f"linear probe accuracy (half train / half test): {self.probe_accuracy:.3f}",
            f"4AFC one-touch accuracy ({self.afc_trials} trials, chance 0.250): "
            f"{self.afc_accuracy:.3f}",
            f"same-vs-different AUC: {self.same_different_auc:.3f}",
            "most confused pairs (2AFC error): " + ", ".join(
                f"{a}-{b} {e:.2f}" for a, b, e in self.hardest_pairs()),
            f"hardest {len(self.hardest)}: {' '.join(self.hardest)}",
        ]
        return "\n".join(lines)

    def as_dict(self) -> dict[str, Any]:
        return {
            "fabrics": self.fabrics, "touches": self.touches,
            "nn_accuracy": self.nn_accuracy, "probe_accuracy": self.probe_accuracy,
            "afc_accuracy": self.afc_accuracy, "afc_trials": self.afc_trials,
            "same_different_auc": self.same_different_auc,
            "hardest": self.hardest,
            "hardest_pairs": [list(p) for p in self.hardest_pairs(10)],
            "pair_confusion": np.round(self.pair_confusion, 4).tolist(),
        }


def hardest_subset(confusion: np.ndarray, k: int) -> list[int]:
    """Greedy ``k`` indices maximising the summed pairwise confusion.

    Starts from the most confused pair and adds, one at a time, the index with
    the highest total confusion with those already chosen.

    Examples
    --------
    >>> c = np.array([[0, .4, .0], [.4, 0, .1], [.0, .1, 0]])
    >>> hardest_subset(c, 2)
    [0, 1]
    """
    n = confusion.shape[0]
    if k >= n:
        return list(range(n))
    sym = (confusion + confusion.T) / 2.0
    masked = sym + np.diag(np.full(n, -np.inf))
    i, j = np.unravel_index(int(np.argmax(masked)), sym.shape)
    chosen = [int(min(i, j)), int(max(i, j))]
    while len(chosen) < k:
        rest = [r for r in range(n) if r not in chosen]
        scores = [sym[r, chosen].sum() for r in rest]
        chosen.append(rest[int(np.argmax(scores))])
    return chosen[:k]


def _ridge_probe(x: np.ndarray, y: np.ndarray, train: np.ndarray, alpha: float = 1.0) -> float:
    """Accuracy on the non-train rows of a one-vs-rest ridge classifier."""
    classes = np.unique(y)
    xt = np.hstack([x[train], np.ones((train.sum(), 1))])
    targets = (y[train][:, None] == classes[None, :]).astype(float) * 2 - 1
    weights = np.linalg.solve(xt.T @ xt + alpha * np.eye(xt.shape[1]), xt.T @ targets)
    xs = np.hstack([x[~train], np.ones(((~train).sum(), 1))])
    predicted = classes[np.argmax(xs @ weights, axis=1)]
    return float(np.mean(predicted == y[~train]))


def difficulty_from_features(features: np.ndarray, labels: Sequence[str], *, seed: int = 0,
                             trials: int = 2000, k: int = 8) -> DifficultyResult:
    """Difficulty figures from a feature matrix (one row per touch) and fabric labels.

    Parameters
    ----------
    features
        Array ``[n_touches, n_features]``.
    labels
        Fabric id of every row; every fabric needs at least 3 touches.
    seed
        Seed of the 4AFC trials and of the probe's split.
    trials
        Number of simulated 4AFC trials.
    k
        Size of the hardest subset.
    """
    labels_arr = np.asarray(labels)
    fabrics = list(dict.fromkeys(labels_arr.tolist()))
    y = np.array([fabrics.index(lab) for lab in labels_arr])
    counts = np.bincount(y)
    if counts.min() < 3 or len(fabrics) < 2:
        raise ValueError("difficulty needs at least 2 fabrics and 3 touches of each")
    x = np.asarray(features, dtype=np.float64)
    sd = x.std(axis=0)
    x = (x - x.mean(axis=0)) / np.where(sd > 0, sd, 1.0)
    sq = (x ** 2).sum(1)
    dist = np.sqrt(np.maximum(sq[:, None] + sq[None, :] - 2 * x @ x.T, 0.0))
    np.fill_diagonal(dist, np.inf)

    nn_accuracy = float(np.mean(y[np.argmin(dist, axis=1)] == y))

    rng = np.random.default_rng(seed)
    train = np.zeros(len(y), dtype=bool)
    for c in range(len(fabrics)):
        rows = np.flatnonzero(y == c)
        train[rng.permutation(rows)[: len(rows) // 2]] = True
    probe_accuracy = _ridge_probe(x, y, train)

    same = y[:, None] == y[None, :]
    off = ~np.eye(len(y), dtype=bool)
    d_same = dist[same & off]
    d_diff = dist[~same]
    # AUC = P(d_same < d_diff) + 0.5 P(tie), by ranks (Mann-Whitney).
    from scipy.stats import rankdata

    ranks = rankdata(np.concatenate([d_same, d_diff]))
    auc = 1.0 - (ranks[: len(d_same)].sum() - len(d_same) * (len(d_same) + 1) / 2) / (
        len(d_same) * len(d_diff))

    by_fabric = [np.flatnonzero(y == c) for c in range(len(fabrics))]
    n_fab = len(fabrics)
    correct = 0
    n_alt = min(4, n_fab)
    for _ in range(trials):
        chosen = rng.choice(n_fab, size=n_alt, replace=False)
        ref_fabric = chosen[0]
        ref, match = rng.choice(by_fabric[ref_fabric], size=2, replace=False)
        comps = [match] + [rng.choice(by_fabric[c]) for c in chosen[1:]]
        correct += int(np.argmin(dist[ref, comps]) == 0)
    afc_accuracy = correct / trials

    confusion = np.zeros((n_fab, n_fab))
    for a in range(n_fab):
        rows_a = by_fabric[a]
        d_aa = dist[np.ix_(rows_a, rows_a)]
        for b in range(n_fab):
            if a == b:
                continue
            d_ab = dist[np.ix_(rows_a, by_fabric[b])]
            # every (a, a') pair against every (a, b) pair sharing the first touch
            errs = []
            for r in range(len(rows_a)):
                same_d = d_aa[r][np.isfinite(d_aa[r])]
                errs.append(np.mean(same_d[:, None] > d_ab[r][None, :])
                            + 0.5 * np.mean(same_d[:, None] == d_ab[r][None, :]))
            confusion[a, b] = float(np.mean(errs))
    hardest = [fabrics[i] for i in hardest_subset(confusion, k)]
    return DifficultyResult(
        fabrics=fabrics, touches=int(counts.min()), nn_accuracy=nn_accuracy,
        probe_accuracy=probe_accuracy, afc_accuracy=afc_accuracy, afc_trials=trials,
        same_different_auc=float(auc), pair_confusion=confusion, hardest=hardest,
    )


def measure_difficulty(sensor: Sensor, fabrics: Sequence[str] | None = None, *,
                       touches: int = 12, seed: int = 0, trials: int = 2000, k: int = 8,
                       limits: PoseLimits | None = None) -> DifficultyResult:
    """Touch every fabric ``touches`` times at seeded poses and measure the difficulty.

    A fabric's poses come from ``numpy.random.default_rng([seed, crc32(fabric id)])``,
    so they do not depend on which other fabrics are measured (and a subset
    reuses the touches cached by a run on the whole catalogue).
    """
    fabrics = list(fabrics if fabrics is not None else sensor.fabrics or ())
    rows, labels = [], []
    requests = []
    for fabric in fabrics:
        rng = np.random.default_rng([seed, zlib.crc32(fabric.encode("utf-8"))])
        requests += [(fabric, sample_pose(rng, limits)) for _ in range(touches)]
    sensor.reset(seed=seed)
    for fabric, reading in zip([f for f, _ in requests], sensor.touch_many(requests),
                               strict=True):
        rows.append(texture_features(reading.image))
        labels.append(fabric)
    return difficulty_from_features(np.array(rows), labels, seed=seed, trials=trials, k=k)
