"""Issue 12 §3 targets, as figures (simulator and suite; the truth is each robot's as-built description).

    .venv/bin/python benchmarks/calibration.py [--quick] [--no-suite]

1. True parameters in the model, sensor noise off: static error of stretch-compensated set-points
   (target <= 0.01 mm), and with EA off by 20 % the error as a fraction of the stretch (target 0.2).
2. The §3 robot (pulleys up to 5 mm off, EA -30 %, preload -10 %, 8 mm pulleys, noisy sensors),
   one calibration run each with 5 sensor seeds: pulley errors (target within 3 std and 0.5 mm),
   reported std against the spread over the seeds (target within a factor 1.5), static error at 20
   random feasible poses with the nominal and the calibrated model (target <= 0.1 mm).
3. Circle tracking through the suite (cableloop run --fast), nominal against calibrated model
   (target at least 3x smaller rms); skipped with --no-suite.
"""
from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from cableloop_sim import load_mechanism
from cableloop_sim.as_built import as_built_mechanism
from cableloop_sim.calibration import calibrate, excitation_poses, residual_as_built, samples_from_simulation
from cableloop_sim.compensation import StretchCompensation
from cableloop_sim.sensors import Sensors

SECTION3 = {  # issue 12 §3's robot as built
    "mechanism": "planar_symmetric",
    "pulley_offsets": {"A1": [0.005, -0.003], "B1": [-0.002, 0.004], "A2": [0.001, 0.0035], "B2": [-0.004, -0.002]},
    "pulley_radius": 0.008, "cable_stiffness": 14000.0, "preload": 36.0, "stiffness": 44.0,
    "encoder_noise": 2.0e-6, "encoder_resolution": 1.0e-6, "load_cell_noise": 0.05, "load_cell_bias": 0.2,
    "sensor_seed": 1,
}


def poses(mech, n: int, seed: int = 12, *others) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo, hi = mech.footprint.lower, mech.footprint.upper
    P = mech.home + 0.9 * (rng.uniform(lo, hi, size=(60 * n, mech.dof)) - mech.home)
    P = P[mech.footprint.margin(P) > 1e-3 * mech.footprint.scale]
    ok = mech.in_workspace(P)
    for m in others:
        ok &= m.in_workspace(P)
    return P[ok][:n]


def static_errors(sim, model, P) -> np.ndarray:
    comp = StretchCompensation(model)
    out = []
    for p in P:
        st = model.statics(p)
        sim.set_configuration(p)
        sim.command(comp.actuator_positions(p, st.tensions), effort=st.actuator_forces)
        sim.settle(max_time=4.0, velocity=1e-7)
        out.append(np.linalg.norm(sim.state().ee_position - p))
    return np.array(out)


def truth(robot, name):
    cfg = robot.config
    if name.startswith("pulleys."):
        _, pulley, axis = name.split(".")
        return float(cfg["pulley_offsets"].get(pulley, [0.0, 0.0])["xy".index(axis)])
    return float(cfg[name])


def main(argv: list[str]) -> int:
    from cableloop_sim.physics import Simulator
    quick = "--quick" in argv
    nominal = load_mechanism("planar_symmetric")
    robot = as_built_mechanism(nominal, SECTION3)
    quiet = as_built_mechanism(nominal, {k: v for k, v in SECTION3.items() if not k.startswith(("encoder", "load_cell", "sensor"))})
    sim = Simulator(robot)
    n_static = 8 if quick else 20
    P = poses(nominal, n_static)

    # 1. the compensation with the true model
    t0 = time.perf_counter()
    e_true = static_errors(sim, quiet, P[:6])
    stiff = as_built_mechanism(nominal, {**{k: v for k, v in SECTION3.items() if k != "mechanism"},
                                         "cable_stiffness": SECTION3["cable_stiffness"] / 0.8})
    ratio = []
    for p in P[:4]:
        st = quiet.statics(p)
        sim.set_configuration(p)
        sim.command(quiet.inverse_kinematics(p).actuators, effort=st.actuator_forces)
        sim.settle(max_time=4.0, velocity=1e-7)
        e_rigid = sim.state().ee_position - p
        sim.set_configuration(p)
        sim.command(StretchCompensation(stiff).actuator_positions(p, st.tensions), effort=st.actuator_forces)
        sim.settle(max_time=4.0, velocity=1e-7)
        ratio.append(np.linalg.norm(sim.state().ee_position - p) / np.linalg.norm(e_rigid))
    print(f"1. true model, compensated: static error median {np.median(e_true) * 1e3:.5f} / worst {e_true.max() * 1e3:.5f} mm "
          f"(target <= 0.01); EA off by 20 %: error / stretch {np.mean(ratio):.3f} (target 0.2)  [{time.perf_counter() - t0:.0f} s]")

    # 2. calibration from one run, 5 noise seeds
    t0 = time.perf_counter()
    X = excitation_poses(nominal)
    results = []
    for seed in range(1, 3 if quick else 6):
        sensors = Sensors.from_config({**{k: SECTION3[k] for k in SECTION3 if k.startswith(("encoder", "load_cell"))},
                                       "sensor_seed": seed}, robot.cable_names)
        S = samples_from_simulation(sim, X, sensors=sensors, compensation=StretchCompensation(nominal), controller=nominal)
        results.append(calibrate(nominal, S))
    names = [p.name for p in results[0].parameters]
    values = np.array([[r.parameter(n).value for n in names] for r in results])
    stds = np.array([[r.parameter(n).std for n in names] for r in results])
    spread = values.std(axis=0, ddof=1)
    print(f"2. calibration of the §3 robot, {len(results)} seeds, {len(X)} dwells each  [{time.perf_counter() - t0:.0f} s]")
    print(f"   {'parameter':18s} {'truth':>10s} {'estimate':>10s} {'std':>9s} {'|err|/std':>9s} {'spread':>9s} {'std/spread':>10s}")
    for j, n in enumerate(names):
        tv = truth(robot, n)
        print(f"   {n:18s} {tv:10.6g} {values[0, j]:10.6g} {stds[0, j]:9.2g} {abs(values[0, j] - tv) / stds[0, j]:9.2f} "
              f"{spread[j]:9.2g} {np.mean(stds[:, j]) / spread[j]:10.2f}")
    pul = [j for j, n in enumerate(names) if n.startswith("pulleys.")]
    errs = np.abs(values[:, pul] - np.array([truth(robot, names[j]) for j in pul]))
    print(f"   pulleys: largest error {errs.max() * 1e3:.4f} mm (target < 0.5), within 3 std in "
          f"{np.mean(errs <= 3 * stds[:, pul]) * 100:.0f} % of {errs.size}")
    print(f"   residual RMS (seed 1) before -> after: "
          + ", ".join(f"{g} {results[0].rms_before[g]:.3g} -> {results[0].rms_after[g]:.3g}" for g in results[0].rms_after))

    calibrated = results[0].calibrated_mechanism()
    t0 = time.perf_counter()
    P = poses(nominal, n_static, 12, calibrated)
    e_nom, e_cal = static_errors(sim, nominal, P), static_errors(sim, calibrated, P)
    print(f"   static error at {len(P)} random feasible poses, median / worst: nominal {np.median(e_nom) * 1e3:.3f} / "
          f"{e_nom.max() * 1e3:.3f} mm, calibrated {np.median(e_cal) * 1e3:.4f} / {e_cal.max() * 1e3:.4f} mm (target <= 0.1)  "
          f"[{time.perf_counter() - t0:.0f} s]")

    if "--no-suite" in argv:
        return 0
    # 3. the circle through the suite
    import yaml
    from cableloop_ros.as_built_figure import tracking_error
    from cableloop_ros.cli import main as cableloop
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        model_path = Path(tmp) / "calibrated.yaml"
        model_path.write_text(results[0].to_yaml("benchmark"))
        loaded = load_mechanism(str(model_path))
        built = {"nominal": SECTION3, "calibrated": residual_as_built(loaded, robot)}
        rms = {}
        for label, mech_arg in (("nominal", "planar_symmetric"), ("calibrated", str(model_path))):
            ab = Path(tmp) / f"{label}_as_built.yaml"
            ab.write_text(yaml.safe_dump(built[label]))
            code = cableloop(["run", "--fast", "--mechanism", mech_arg, "--as-built", str(ab), "--goals", "circle",
                              "--bag", tmp, "--run-id", label])
            if code:
                return code
            _, err, _, _ = tracking_error(Path(tmp) / label, nominal.dof)
            rms[label] = float(np.sqrt(np.mean(err ** 2)))
    print(f"3. circle (cableloop run --fast) on the §3 robot: rms tracking error nominal {rms['nominal'] * 1e3:.3f} mm, "
          f"calibrated {rms['calibrated'] * 1e3:.3f} mm: {rms['nominal'] / rms['calibrated']:.1f}x smaller (target >= 3x)  "
          f"[{time.perf_counter() - t0:.0f} s]")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
