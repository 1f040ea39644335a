"""Static end-effector accuracy of the set-points (issue 12 §1), in the simulator alone (no ROS).

For each mechanism, at N random feasible poses (seeded): the bodies are placed where rigid cables
put them, the actuators commanded to (a) the rigid inverse kinematics (what the kinematics node
commanded before the stretch compensation, and does with ``stretch_compensation: false``) and
(b) the stretch-compensated positions (:class:`cableloop_sim.compensation.StretchCompensation`),
both with the static actuator forces as feed-forward, and the model settles for up to SETTLE s.
Prints median / worst |p_sim - p| in mm.

With ``--as-built FILE`` the simulated robot is that robot as built while the set-points come from
the controller's model: the nominal mechanism, or ``--model YAML`` (e.g. the output of
``cableloop calibrate``), so that the figures before and after a calibration are two runs of
this script.

    .venv/bin/python benchmarks/static_accuracy.py [N] [mechanism ...] [--as-built FILE [--model YAML]]
"""
from __future__ import annotations

import sys

import numpy as np

from cableloop_sim import load_mechanism
from cableloop_sim.compensation import StretchCompensation
from cableloop_sim.physics import Simulator

SETTLE = 4.0  # s
DEFAULT = ["planar_symmetric", "spatial_symmetric", "planar_nonsymmetric", "planar_four_spool",
           "spatial_six_spool", "planar_three_loop"]


def poses(mech, n: int, seed: int = 12) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo, hi = mech.footprint.lower, mech.footprint.upper
    P = mech.home + 0.9 * (rng.uniform(lo, hi, size=(50 * n, mech.dof)) - mech.home)
    P = P[mech.footprint.margin(P) > 1e-3 * mech.footprint.scale]
    return P[mech.in_workspace(P)][:n]


def error(sim: Simulator, p: np.ndarray, q: np.ndarray) -> float:
    st = sim.mech.statics(p)
    sim.set_configuration(p)
    sim.command(q, effort=st.actuator_forces)
    sim.settle(max_time=SETTLE, velocity=1e-7)
    return float(np.linalg.norm(sim.state().ee_position - p))


def option(argv: list[str], name: str) -> str | None:
    if name not in argv:
        return None
    i = argv.index(name)
    value = argv[i + 1]
    del argv[i:i + 2]
    return value


def as_built_main(n: int, as_built: str, model_path: str | None) -> None:
    from cableloop_sim.as_built import as_built_mechanism, load_as_built
    ab = load_as_built(as_built)
    nominal = load_mechanism(ab.mechanism or "planar_symmetric")
    robot = as_built_mechanism(nominal, ab)
    model = nominal if model_path is None else load_mechanism(model_path)
    sim = Simulator(robot)
    comp = StretchCompensation(model)
    P = poses(nominal, 3 * n)
    P = P[model.in_workspace(P)][:n]
    rigid, compensated = [], []
    for p in P:
        st = model.statics(p)
        for out, q in ((rigid, model.inverse_kinematics(p).actuators), (compensated, comp.actuator_positions(p, st.tensions))):
            sim.set_configuration(p)
            sim.command(q, effort=st.actuator_forces)
            sim.settle(max_time=SETTLE, velocity=1e-7)
            out.append(np.linalg.norm(sim.state().ee_position - p))
    r, c = 1e3 * np.array(rigid), 1e3 * np.array(compensated)
    print(f"robot {as_built} ({nominal.name} as built), controller's model {model_path or nominal.name}: "
          f"{len(P)} random feasible poses, settle <= {SETTLE} s (mm: median / worst)")
    print(f"rigid IK {np.median(r):8.4f} / {r.max():8.4f}   compensated {np.median(c):8.5f} / {c.max():8.5f}")


def main(argv: list[str]) -> None:
    argv = list(argv)
    as_built, model = option(argv, "--as-built"), option(argv, "--model")
    n = int(argv[0]) if argv and argv[0].isdigit() else 10
    if as_built is not None:
        return as_built_main(n, as_built, model)
    names = [a for a in argv if not a.isdigit()] or DEFAULT
    print(f"static end-effector error, {n} random feasible poses, settle <= {SETTLE} s (mm: median / worst)")
    for name in names:
        mech = load_mechanism(name)
        sim = Simulator(mech)
        comp = StretchCompensation(mech, elastic_lengths=[c.elastic_length for c in sim.cables])
        rigid, compensated = [], []
        for p in poses(mech, n):
            T = mech.statics(p).tensions
            rigid.append(error(sim, p, mech.inverse_kinematics(p).actuators))
            compensated.append(error(sim, p, comp.actuator_positions(p, T)))
        r, c = 1e3 * np.array(rigid), 1e3 * np.array(compensated)
        print(f"{name:22s} rigid IK {np.median(r):8.4f} / {r.max():8.4f}   compensated {np.median(c):8.5f} / {c.max():8.5f}")


if __name__ == "__main__":
    main(sys.argv[1:])
