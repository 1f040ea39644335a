"""Speed of the analytic model (issue 2). Prints figures; asserts nothing.

- statics of planar_symmetric over 10^6 poses in one batch (poses/s), against a per-pose Python
  loop over 10^3 poses (the ratio is the point: same machine, same run);
- a 201 x 201 r_f map of planar_four_spool (s);
- the feasibility rule with every limit (issue 10) over 10^6 poses of planar_symmetric, against the
  statics as it was before the rule (the family's model and its lower tension bound only), measured
  in the same run: ``statics`` (the full verdict) and ``in_workspace`` (the fast check);
- tension distributions of planar_four_spool over 10^6 poses: closed_form and reference beside
  minimum_norm (poses/s).
Targets: >= 10^6 poses/s on one core, >= 100x the loop, the map under 1 s, all-limit feasibility
within 1.5x of the old statics.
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
    feasibility(mech, big)
    distributions(rng)


def old_statics(mech, P):
    """What ``statics`` computed before the feasibility rule: the family's model, then only the
    lower tension bound and the spring sign (mechanism.py before issue 10)."""
    F = mech._forces(None, P.shape[0])
    t, f_m, f_s = mech._statics(P, F)[:3]
    ok = np.all(t >= 1.0 - 1e-9 * (1.0 + np.abs(t)), axis=1) & np.all(f_s >= 0, axis=1)
    return t, f_m, f_s, ok


def interleaved(fns: dict, repeat: int = 4) -> dict:
    """Best CPU time (process_time: what this process used, robust to other load on a shared
    machine) of each function, the functions run in turn ``repeat`` times so that all of them see
    the same conditions."""
    best = {k: float("inf") for k in fns}
    for _ in range(repeat):
        for k, fn in fns.items():
            t0 = time.process_time()
            fn()
            best[k] = min(best[k], time.process_time() - t0)
    return best


def feasibility(mech, big) -> None:
    t = interleaved({"old": lambda: (mech.footprint.check(big, mech.name), old_statics(mech, big)),
                     "full": lambda: mech.statics(big), "fast": lambda: mech.in_workspace(big)})
    print(f"statics before the rule (lower tension bound only), 10^6 poses: {t['old']:.3f} s CPU")
    print(f"statics with every limit (the rule's verdict), 10^6 poses: {t['full']:.3f} s CPU = "
          f"{t['full'] / t['old']:.2f}x (target <= 1.5x)")
    print(f"in_workspace with every limit (fast check), 10^6 poses: {t['fast']:.3f} s CPU = "
          f"{t['fast'] / t['old']:.2f}x (target <= 1.5x)")


def distributions(rng) -> None:
    from cableloop_sim.geometry import Spans
    from cableloop_sim.tension import distribute
    spool = load_mechanism("planar_four_spool")
    P = rng.uniform(-0.2, 0.2, size=(1_000_000, 2))
    F = rng.normal(scale=3.0, size=P.shape)
    W = Spans.from_points(spool.anchors, P).unit.transpose(0, 2, 1)
    lo, hi, t_m = spool.limits.min_tension, spool.limits.max_tension, spool.tension_reference
    t = interleaved({m: (lambda m=m: distribute(W, -F, lo, hi, m, t_m))
                     for m in ("minimum_norm", "closed_form", "reference")}, repeat=2)
    rates = {}
    for method, secs in t.items():
        rates[method] = len(P) / secs
        print(f"tension distribution {method:<12} planar_four_spool, 10^6 poses: {secs:.3f} s CPU = "
              f"{rates[method]:,.0f} poses/s")
    print(f"closed_form / minimum_norm speed: {rates['closed_form'] / rates['minimum_norm']:.1f}x; "
          f"reference / minimum_norm: {rates['reference'] / rates['minimum_norm']:.1f}x")


if __name__ == "__main__":
    main()
