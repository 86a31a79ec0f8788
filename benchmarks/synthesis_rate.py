"""Valid designs per second for a 120x80x50 box on one core.

Times :func:`cartonist.synthesize` (all five steps, including the OCC overlap
rejection) over consecutive seeds, in several rounds, and reports the median.
It also times a reference loop of plain Python (10^7 integer additions) before
and after, so that a figure from one machine, or one hour of a shared one, can
be set beside another's.

    python benchmarks/synthesis_rate.py [--rounds 7] [--per-round 300]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time


def reference_loop() -> float:
    """Seconds for 10^7 integer additions in a Python loop (the median of three)."""
    times = []
    for _ in range(3):
        t = time.perf_counter()
        s = 0
        for i in range(10_000_000):
            s += i
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--per-round", type=int, default=300)
    ap.add_argument("--dims", default="120x80x50")
    args = ap.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from cartonist import parse_dims, synthesize

    dims = parse_dims(args.dims)
    synthesize(dims, seed=0)  # warm up imports and caches
    ref_before = reference_loop()
    per_design = []
    seed = 1
    for _ in range(args.rounds):
        t = time.perf_counter()
        for _ in range(args.per_round):
            synthesize(dims, seed=seed)
            seed += 1
        per_design.append((time.perf_counter() - t) / args.per_round * 1000)
    ref_after = reference_loop()
    med = statistics.median(per_design)
    print(f"synthesis {dims} mm, one core, {args.rounds} rounds x {args.per_round} designs")
    print(f"  median {med:.2f} ms per valid design ({1000 / med:.0f} designs/s); "
          f"rounds min {min(per_design):.2f} / max {max(per_design):.2f} ms")
    print(f"  paper: 35 ms per sample; bar: <= 10 ms -> ratio to bar {med / 10:.2f}")
    print(f"  reference loop (10^7 additions): {ref_before:.2f} s before, {ref_after:.2f} s after")


if __name__ == "__main__":
    main()
