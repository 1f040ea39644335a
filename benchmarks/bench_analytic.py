"""Speed of the analytic model (issue 2). Prints figures; asserts nothing.

- statics of planar_symmetric over 10^6 poses in one batch (poses/s), against a per-pose Python
  loop over 10^3 poses (the ratio is the point: same machine, same run);
- a 201 x 201 r_f map of planar_four_spool (s).
Targets: >= 10^6 poses/s on one core, >= 100x the loop, the map under 1 s.
"""
from __future__ import annotations

import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core, as the target says

import numpy as np  # noqa: E402

from cableloop_sim import load_mechanism  # noqa: E402
from cableloop_sim.analysis import footprint_grid, rf_map  # noqa: E402


def best_of(fn, repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    mech = load_mechanism("planar_symmetric")
    rng = np.random.default_rng(0)
    big = rng.uniform(-0.24, 0.24, size=(1_000_000, 2))
    small = big[:1000]
    t_batch = best_of(lambda: mech.statics(big))
    t_loop = best_of(lambda: [mech.statics(p) for p in small], repeat=2)
    batch_rate = len(big) / t_batch
    loop_rate = len(small) / t_loop
    print(f"statics planar_symmetric, batch of 10^6: {t_batch:.3f} s = {batch_rate:,.0f} poses/s")
    print(f"statics planar_symmetric, per-pose loop of 10^3: {t_loop:.3f} s = {loop_rate:,.0f} poses/s")
    print(f"batch / loop speed ratio: {batch_rate / loop_rate:,.0f}x (target >= 100x; target >= 1e6 poses/s)")
    spool = load_mechanism("planar_four_spool")
    grid = footprint_grid(spool, 201)
    t_map = best_of(lambda: rf_map(spool, grid, 1.0))
    print(f"r_f map planar_four_spool 201x201: {t_map:.3f} s (target < 1 s)")


if __name__ == "__main__":
    main()
