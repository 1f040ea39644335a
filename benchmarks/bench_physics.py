"""Speed of the MuJoCo physics (issues 3 and 11): for each mechanism, simulated steps per second
at its default time step (the config's ``timestep``; ``--timestep`` forces one), headless, the
real-time factor, and the overhead of ``Simulator.step(n)`` against bare MuJoCo on the same model
and state (one ``mj_step(m, d, nstep=n)`` call, and a Python loop of ``mj_step``). Each figure is
the best of several trials, the variants interleaved (the host may be shared).

The real-time factor is given twice: by wall-clock time, and by the CPU time the process used
(``time.process_time``; MuJoCo steps on one thread), which is what the wall-clock figure is on an
idle host and stays meaningful on a shared one (the load average is printed). The speed target
is checked on the CPU figure.

Targets: >= 50x real time (CPU) for every mechanism, wrapper overhead <= 1.2x. Exit code 1 if a
target is missed.

Pulley friction (issue 13): each spring-loaded mechanism is also stepped with friction on its
frame pulleys (``--friction MU``, capstan; bearing for the spatial one, whose drawing gives no wrap),
interleaved with the frictionless model in the same trials: the cost is their ratio, and the
target >= 30x real time (CPU) with friction.

    .venv/bin/python benchmarks/bench_physics.py [--steps N] [--trials K] [--timestep H] [--friction MU] [MECHANISM ...]
"""
from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402

from cableloop_sim import available_mechanisms, load_mechanism  # noqa: E402
from cableloop_sim.physics import Simulator  # noqa: E402

TARGET_RTF = 50.0
TARGET_OVERHEAD = 1.2
TARGET_RTF_FRICTION = 30.0


def best(fns, trials: int) -> list[tuple[float, float]]:
    """Best (wall, CPU) time of each function over ``trials`` rounds, the functions interleaved
    in every round so that a load spike on a shared host hits them alike."""
    out = [[] for _ in fns]
    for _ in range(trials):
        for k, fn in enumerate(fns):
            c0, t0 = time.process_time(), time.perf_counter()
            fn()
            out[k].append((time.perf_counter() - t0, time.process_time() - c0))
    return [(min(w for w, _ in t), min(c for _, c in t)) for t in out]


def measure(name: str, steps: int, trials: int, timestep: float | None = None) -> dict:
    sim = Simulator(load_mechanism(name), timestep=timestep)
    sim.reset()
    m = sim.model
    start = mujoco.MjData(m)
    mujoco.mj_copyData(start, m, sim.data)
    bare = mujoco.MjData(m)

    def wrapped():
        mujoco.mj_copyData(sim.data, m, start)
        sim.step(steps)

    def one_call():
        mujoco.mj_copyData(bare, m, start)
        mujoco.mj_step(m, bare, nstep=steps)

    def loop():
        mujoco.mj_copyData(bare, m, start)
        for _ in range(steps):
            mujoco.mj_step(m, bare)

    (t_wrap, c_wrap), (t_call, _), (t_loop, _) = best([wrapped, one_call, loop], trials)
    return {"name": name, "timestep": sim.timestep, "steps_per_s": steps / t_wrap, "rtf": steps * sim.timestep / t_wrap,
            "rtf_cpu": steps * sim.timestep / c_wrap,
            "overhead_call": t_wrap / t_call, "overhead_loop": t_wrap / t_loop, "nefc": int(sim.data.nefc)}


def friction_cost(name: str, mu: float, steps: int, trials: int, timestep: float | None = None) -> dict | None:
    """Simulator.step(n) with and without friction on the frame pulleys, interleaved: CPU real-time
    factors and their ratio (None where the family has no friction model)."""
    from cableloop_sim.errors import ConfigError
    kind = "bearing" if load_mechanism(name).dof == 3 else "capstan"
    try:
        mechs = [load_mechanism(name), load_mechanism(name, pulley_friction=mu, friction_kind=kind)]
    except ConfigError:
        return None
    sims = [Simulator(m, timestep=timestep) for m in mechs]
    fns = []
    for sim in sims:
        sim.reset()
        start = mujoco.MjData(sim.model)
        mujoco.mj_copyData(start, sim.model, sim.data)

        def run(sim=sim, start=start):
            mujoco.mj_copyData(sim.data, sim.model, start)
            sim.step(steps)
        fns.append(run)
    (_, c0), (_, c1) = best(fns, trials)
    h = sims[0].timestep
    return {"name": name, "kind": kind, "rtf_cpu": steps * h / c0, "rtf_cpu_friction": steps * h / c1, "cost": c1 / c0}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mechanisms", nargs="*", help="default: every shipped mechanism")
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--trials", type=int, default=9)
    ap.add_argument("--timestep", type=float, default=None, help="s; default: each mechanism's config")
    ap.add_argument("--friction", type=float, default=0.1, help="friction coefficient of the frame pulleys' "
                    "variant (0: skip it)")
    args = ap.parse_args(argv)
    names = args.mechanisms or available_mechanisms()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"MuJoCo {mujoco.__version__}, {args.steps} steps x best of {args.trials}, "
          f"load average {load:.1f} on {os.cpu_count()} CPUs")
    print(f"{'mechanism':26s} {'step ms':>8s} {'steps/s':>10s} {'x real time':>12s} {'x (CPU)':>8s} {'step(n)/mj_step(n)':>19s} "
          f"{'step(n)/loop':>13s} {'constraints':>12s}")
    ok = True
    for name in names:
        r = measure(name, args.steps, args.trials, args.timestep)
        print(f"{name:26s} {r['timestep'] * 1e3:8.3g} {r['steps_per_s']:10.0f} {r['rtf']:12.1f} {r['rtf_cpu']:8.1f} "
              f"{r['overhead_call']:19.3f} {r['overhead_loop']:13.3f} {r['nefc']:12d}")
        ok &= r["overhead_call"] <= TARGET_OVERHEAD and r["rtf_cpu"] >= TARGET_RTF
    if args.friction > 0:
        print(f"\npulley friction {args.friction:g} (interleaved with the frictionless model):")
        print(f"{'mechanism':26s} {'law':>8s} {'x (CPU)':>8s} {'friction x (CPU)':>17s} {'cost':>6s}")
        for name in names:
            r = friction_cost(name, args.friction, args.steps, args.trials, args.timestep)
            if r is None:
                continue
            print(f"{name:26s} {r['kind']:>8s} {r['rtf_cpu']:8.1f} {r['rtf_cpu_friction']:17.1f} {r['cost']:6.2f}")
            ok &= r["rtf_cpu_friction"] >= TARGET_RTF_FRICTION
    print(f"targets: every mechanism >= {TARGET_RTF:g}x real time (CPU), wrapper overhead <= {TARGET_OVERHEAD:g}x, "
          f"with friction >= {TARGET_RTF_FRICTION:g}x: {'met' if ok else 'MISSED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
