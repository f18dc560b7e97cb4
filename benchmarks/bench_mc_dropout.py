"""MC dropout: the trunk-once path against the naive loop of T full forward passes.

Run:  PYTHONPATH=. python benchmarks/bench_mc_dropout.py [--samples 50] [--copies 10]

Prints, for Inception-S at the default input (72x96) and at the GelSight
Mini's full 240x320, the seconds per prediction of both paths (n_ref
reference copies, T masks) and the speed-up ratio.
"""

from __future__ import annotations

import argparse
import time

import torch

from robot.model.inception import build_model
from robot.model.mc_dropout import mc_predict, mc_predict_naive


def best_of(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--samples", type=int, default=50)
    parser.add_argument("--copies", type=int, default=10)
    parser.add_argument("--naive-at-full", type=int, default=5,
                        help="naive passes actually run at 240x320 (the rest extrapolated)")
    args = parser.parse_args()
    torch.manual_seed(0)
    net = build_model("inception-s", dropout=0.25)
    print(f"torch threads: {torch.get_num_threads()}; T = {args.samples}, "
          f"n_ref = {args.copies}")
    print("| input | naive T passes (s) | trunk once (s) | speed-up |")
    print("| --- | --- | --- | --- |")
    for size in [(72, 96), (240, 320)]:
        x = torch.randn(args.copies, 3, *size)
        fast = best_of(lambda x=x: mc_predict(net, x, args.samples), 3)
        if size == (240, 320):
            n = args.naive_at_full
            naive = best_of(lambda x=x, n=n: mc_predict_naive(net, x, n), 1) * args.samples / n
            label = f"{naive:.2f} (extrapolated from {n})"
        else:
            naive = best_of(lambda x=x: mc_predict_naive(net, x, args.samples), 1)
            label = f"{naive:.2f}"
        print(f"| {size[0]}x{size[1]} | {label} | {fast:.3f} | {naive / fast:.0f}x |")


if __name__ == "__main__":
    main()
