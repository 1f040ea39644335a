"""``cableloop calibrate BAG --mechanism NAME [--estimate ...] [--out calibrated.yaml]`` (issue 12 §2).

Reads a recorded run (best: ``cableloop run --goals calibration``, or a hardware run of the same
path), takes the static samples of its dwells from what a robot measures (the encoders of
``/cableloop/joint_states``, the load cells of ``/cableloop/cable_tensions``; the target of
``/cableloop/target`` marks the dwells) and, unless ``--no-ee``, the external measurement
``/cableloop/ee_position`` when the bag has it; then :func:`cableloop_sim.calibration.calibrate`.
Prints each estimate with its standard deviation, the residual RMS before and after and the
parameters the data cannot identify; writes the calibrated mechanism YAML (``--mechanism
calibrated.yaml`` and the controller accept it) and a figure of the residuals before and after.
"""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from .cli_common import UsageError, check_figure_path, positive_seconds

TOPICS = ("/cableloop/joint_states", "/cableloop/cable_tensions", "/cableloop/ee_position", "/cableloop/target")


def read_series(bag: str, mech: Any) -> dict[str, Any]:
    """Time series of a bag on the driver's stamps: encoders, load cells, ee_position (or None),
    and the target in force at each stamp."""
    from msgs_py.convert import joint_state_arrays, point_array, time_ns

    from .bag.reader import iter_decoded
    js: dict[int, np.ndarray] = {}
    ten: dict[int, np.ndarray] = {}
    ee: dict[int, np.ndarray] = {}
    tgt: list[tuple[int, np.ndarray]] = []
    names = [*mech.actuator_names, *mech.spring_names]
    for m in iter_decoded(bag, topics=list(TOPICS)):
        msg = m.message
        stamp = time_ns(msg.header.stamp)
        if m.topic == TOPICS[0]:
            js[stamp] = joint_state_arrays(msg, names).position
        elif m.topic == TOPICS[1]:
            ten[stamp] = joint_state_arrays(msg, mech.cable_names).effort
        elif m.topic == TOPICS[2]:
            ee[stamp] = point_array(msg, mech.dof, frame_ids=None)
        else:
            tgt.append((stamp, point_array(msg, mech.dof, frame_ids=None)))
    stamps = sorted(set(js) & set(ten))
    if not stamps:
        raise UsageError(f"{bag}: no encoder and load-cell readings of one stamp (/cableloop/joint_states and "
                         "/cableloop/cable_tensions) to calibrate from")
    if not tgt:
        raise UsageError(f"{bag}: no /cableloop/target: the dwells of the run cannot be found")
    tgt.sort(key=lambda r: r[0])
    t_stamps = np.array([s for s, _ in tgt])
    t_values = np.array([v for _, v in tgt])
    idx = np.clip(np.searchsorted(t_stamps, stamps, side="right") - 1, 0, len(tgt) - 1)
    Y = np.array([js[s] for s in stamps])
    n = len(mech.actuator_names)
    have_ee = all(s in ee for s in stamps)
    return {"t": np.array(stamps) * 1e-9, "target": t_values[idx], "q": Y[:, :n],
            "delta": Y[:, n:] if mech.spring_names else None, "T": np.array([ten[s] for s in stamps]),
            "ee": np.array([ee[s] for s in stamps]) if have_ee else None}


def residual_figure(result: Any, path: str, title: str) -> str:
    """Residuals of every sample before and after, one panel per group (the README figure)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    groups = list(result.rms_after)
    fig, axes = plt.subplots(1, len(groups), figsize=(3.6 * len(groups), 3.4))
    units = {"encoders": ("um", 1e6), "mocap": ("mm", 1e3), "force_balance": ("N", 1.0), "springs": ("N", 1.0)}
    for ax, g in zip(np.atleast_1d(axes), groups):
        unit, scale = units[g]
        k = np.arange(result.samples)
        before = np.linalg.norm(result.residuals_before[g], axis=1) * scale
        after = np.linalg.norm(result.residuals_after[g], axis=1) * scale
        ax.semilogy(k, np.maximum(before, 1e-12), "o-", ms=3, label=f"nominal (rms {result.rms_before[g] * scale:.3g})")
        ax.semilogy(k, np.maximum(after, 1e-12), "s-", ms=3, label=f"calibrated (rms {result.rms_after[g] * scale:.3g})")
        ax.set_title(g.replace("_", " "))
        ax.set_xlabel("static sample")
        ax.set_ylabel(f"|residual| ({unit})")
        ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def cmd_calibrate(args: argparse.Namespace) -> int:
    from cableloop_sim import load_mechanism
    from cableloop_sim.calibration import GROUPS, calibrate, dwell_samples
    from cableloop_sim.compensation import simulated_elastic_lengths

    estimate = [g.strip() for g in args.estimate.split(",") if g.strip()]
    bad = [g for g in estimate if g not in GROUPS]
    if bad or not estimate:
        raise UsageError(f"--estimate {args.estimate}: unknown group {bad[0]!r} (known: {', '.join(GROUPS)})"
                         if bad else "--estimate: name at least one group")
    out = Path(args.out)
    if out.is_dir():
        raise UsageError(f"--out {args.out}: is a directory; give a file name such as calibrated.yaml")
    figure = args.figure or str(out.with_suffix(".png"))
    check_figure_path(figure)
    if not Path(args.bag).exists():
        raise UsageError(f"bag {args.bag!r} does not exist")
    mech = load_mechanism(args.mechanism)
    series = read_series(args.bag, mech)
    ee = None if args.no_ee else series["ee"]
    samples = dwell_samples(series["t"], series["target"], series["q"], series["delta"], series["T"], ee,
                            min_dwell=args.min_dwell, average=args.average)
    print(f"cableloop calibrate: {mech.name} from {args.bag}: {len(samples)} static samples; "
          f"{'with' if samples.ee_position is not None else 'without'} an external measurement (ee_position); "
          f"estimating {', '.join(estimate)}", flush=True)
    result = calibrate(mech, samples, estimate, elastic_lengths=simulated_elastic_lengths(mech), refresh_lengths=True)
    print(result.report())
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(result.to_yaml(str(args.bag)))
    residual_figure(result, figure, f"{mech.name}: residuals before and after calibration ({args.bag})")
    print(f"calibrated mechanism: {out}  (use it: cableloop run --mechanism {out})\nfigure: {figure}")
    return 0


def register_cli(sub: argparse._SubParsersAction) -> None:
    from cableloop_sim.calibration import DEFAULT, GROUPS
    cal = sub.add_parser("calibrate", help="identify the robot's elasto-geometric parameters from a recorded run "
                                           "(cableloop run --goals calibration)")
    cal.add_argument("bag", help="the run's bag directory (or .mcap file)")
    cal.add_argument("--mechanism", required=True, help="the nominal mechanism (name or YAML path) to calibrate")
    cal.add_argument("--estimate", default=",".join(DEFAULT),
                     help=f"comma-separated parameter groups among {', '.join(GROUPS)} (default: {','.join(DEFAULT)}; "
                          "groups that do not apply to the mechanism are skipped)")
    cal.add_argument("--out", default="calibrated.yaml", help="calibrated mechanism YAML to write (default: calibrated.yaml)")
    cal.add_argument("--figure", help="residuals figure (default: --out with .png)")
    cal.add_argument("--no-ee", action="store_true", help="ignore /cableloop/ee_position (calibrate from encoders and "
                                                          "load cells alone, as a robot without motion capture)")
    cal.add_argument("--min-dwell", type=positive_seconds, default=1.5, metavar="S",
                     help="shortest rest of the target that counts as a dwell (default 1.5 s)")
    cal.add_argument("--average", type=positive_seconds, default=0.8, metavar="S",
                     help="the readings averaged at the end of each dwell (default 0.8 s)")
    cal.set_defaults(func=cmd_calibrate)
