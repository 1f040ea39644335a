"""Campaign throughput on Dask (issue 16): the speed-up of a LocalCluster of 2 workers over 1 on the
same campaign (target >= 1.7x on this 2-core host), samples per second per worker for the
analytic maps, simulated seconds per second for the trajectories, and how the time grows with
the grid and the sample count. Each cluster is started (and warmed up: its workers import the
library) before the clock runs; every figure is a ratio against a baseline measured in the same
run. The host's load average is printed beside them: the speed-up means something only when
the host is otherwise idle (a busy host makes it ~1).

    .venv/bin/python benchmarks/bench_campaign.py [--quick]
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from cableloop_sim.campaign import Engine, parse_spec, run_campaign

VARIABLES = {"preload": {"dist": "normal", "std": 3.0}, "cable_stiffness": {"dist": "uniform", "half_width": 2000.0},
             "pulley_offsets": {"*": {"dist": "normal", "std": 0.002}}}


def maps_spec(grid: int, samples: int, chunk: int = 8) -> dict:
    return {"mechanism": "planar_symmetric", "seed": 1, "samples": samples, "chunk": chunk, "variables": VARIABLES,
            "maps": {"grid": grid, "payload": [4.0, 4.0], "probability": 0.95}}


def trajectory_spec(samples: int, duration: float) -> dict:
    return {"mechanism": "planar_symmetric", "seed": 1, "samples": samples, "variables": VARIABLES,
            "trajectories": {"runs": [{"circle": {"laps": 0.5}, "duration": duration}]}}


def timed(spec: dict, engine: Engine) -> tuple[float, object]:
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        run = run_campaign(parse_spec(spec, "<bench>"), Path(d) / "out", engine=engine, progress=None, figures=False)
        return time.perf_counter() - t0, run


def load() -> str:
    a, b, c = os.getloadavg()
    return f"load average {a:.2f} {b:.2f} {c:.2f} on {os.cpu_count()} cores"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="smaller campaigns (a smoke test of the benchmark)")
    args = ap.parse_args()
    grid, samples = (21, 16) if args.quick else (41, 64)
    traj_samples, traj_s = (2, 1.0) if args.quick else (6, 3.0)
    print(f"before: {load()}")
    results: dict[int, dict] = {}
    for n in (1, 2):
        with Engine(workers=n) as engine:
            timed(maps_spec(11, 2, 1), engine)  # warm-up: imports on every worker
            t_maps, _ = timed(maps_spec(grid, samples), engine)
            t_traj, run = timed(trajectory_spec(traj_samples, traj_s), engine)
            simulated = sum(t["duration"] for t in run.results.trajectories)
            growth = {}
            if n == 2:
                for g, s in ((grid // 2 + 1, samples), (grid, samples // 2), (grid, samples)):
                    growth[(g, s)] = timed(maps_spec(g, s), engine)[0]
        results[n] = {"maps": t_maps, "traj": t_traj, "simulated": simulated, "growth": growth}
        print(f"{n} worker{'s' if n > 1 else ''}: maps ({grid}x{grid} grid, {samples} samples) {t_maps:.2f} s = "
              f"{samples / t_maps / n:.1f} samples/s per worker; trajectories ({traj_samples + 1} MuJoCo runs, "
              f"{simulated:.1f} s simulated) {t_traj:.2f} s = {simulated / t_traj / n:.2f} simulated s per s per worker")
    s_maps = results[1]["maps"] / results[2]["maps"]
    s_traj = results[1]["traj"] / results[2]["traj"]
    print(f"speed-up of 2 workers over 1: analytic maps {s_maps:.2f}x, trajectories {s_traj:.2f}x (target >= 1.7x)")
    g = results[2]["growth"]
    (g_small, s_full), (g_full, s_half), full = list(g)
    base = g[full]
    print(f"growth (2 workers): grid {g_small}->{g_full} points per axis ({(g_full / g_small) ** 2:.2f}x points): "
          f"{base / g[(g_small, s_full)]:.2f}x time; samples {s_half}->{s_full} (2x): {base / g[(g_full, s_half)]:.2f}x time")
    print(f"after: {load()}")


if __name__ == "__main__":
    main()
