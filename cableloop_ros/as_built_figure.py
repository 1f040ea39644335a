"""The README figure "Simulating the robot you built": tracking error of the nominal model
driving the nominal robot and a robot as built, through the whole suite (``cableloop run
--fast``, the same goals, one run each), read back from the two bags.

    python -m cableloop_ros.as_built_figure [--as-built FILE] [--goals circle] [--out PNG]
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path
from typing import Sequence

import numpy as np

from cableloop_sim.as_built import EXAMPLE
from msgs_py import topics

README_FIGURE = Path(__file__).resolve().parent.parent / "cableloop_sim" / "report" / "readme" / "as_built_tracking.png"


def tracking_error(bag: Path, dof: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(t, |target - measured| at each measured stamp, measured path, target path) of a bag."""
    from msgs_py.convert import time_ns

    from .bag.reader import iter_decoded
    series: dict[str, list] = {topics.TARGET.name: [], topics.EE_POSITION.name: []}
    for m in iter_decoded(bag, topics=list(series)):
        p = m.message.point
        series[m.topic].append([time_ns(m.message.header.stamp) * 1e-9, p.x, p.y, p.z][: dof + 1])
    target, measured = (np.array(series[t]) for t in (topics.TARGET.name, topics.EE_POSITION.name))
    measured = measured[measured[:, 0] >= target[0, 0]]
    tgt = np.stack([np.interp(measured[:, 0], target[:, 0], target[:, 1 + j]) for j in range(dof)], axis=1)
    return measured[:, 0], np.linalg.norm(tgt - measured[:, 1:], axis=1), measured[:, 1:], target[:, 1:]


def main(argv: Sequence[str] | None = None) -> int:
    from cableloop_sim import load_mechanism
    from cableloop_sim.as_built import as_built_mechanism, config_differences, load_as_built

    from .cli import main as cableloop

    ap = argparse.ArgumentParser(prog="python -m cableloop_ros.as_built_figure", description=__doc__.split("\n\n")[0])
    ap.add_argument("--as-built", default=str(EXAMPLE), help="as-built file (default: the shipped example)")
    ap.add_argument("--goals", default="circle")
    ap.add_argument("--out", default=str(README_FIGURE))
    args = ap.parse_args(argv)
    as_built = load_as_built(args.as_built)
    nominal = load_mechanism(as_built.mechanism or "planar_symmetric")
    robot = as_built_mechanism(nominal, as_built)
    runs = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, extra in (("nominal robot", []), ("robot as built", ["--as-built", args.as_built])):
            run_id = "asbuilt" if extra else "nominal"
            code = cableloop(["run", "--fast", "--mechanism", nominal.name, "--goals", args.goals, "--bag", tmp,
                              "--run-id", run_id, *extra])
            if code:
                return code
            runs[label] = tracking_error(Path(tmp) / run_id, nominal.dof)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.6), gridspec_kw={"width_ratios": [1, 1.7]})
    for (label, (t, err, _, _)), style in zip(runs.items(), ("C0-", "C3-")):
        rms, worst = float(np.sqrt(np.mean(err**2))), float(err.max())
        print(f"{label}: tracking error rms {rms * 1e3:.3f} mm, max {worst * 1e3:.3f} mm")
        bx.plot(t - t[0], err * 1e3, style, lw=1.2, label=f"{label}: rms {rms * 1e3:.2f} mm, max {worst * 1e3:.2f} mm")
    _, _, path, target = runs["robot as built"]
    ax.plot(target[:, 0], target[:, 1], "C0-", lw=1, label="target")
    ax.plot(path[:, 0], path[:, 1], "C3--", lw=1, label="robot as built")
    ax.plot(*nominal.anchors[:, :2].T, "ks", ms=6, label="pulleys (nominal)")
    exaggerated = nominal.anchors + 20 * (robot.anchors - nominal.anchors)  # mm offsets, visible
    ax.plot(*exaggerated[:, :2].T, "r+", ms=10, mew=1.5, label="pulleys as built (offsets x20)")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="center", fontsize=7)
    ax.set_title(f"{nominal.name}, goals {args.goals}")
    bx.set_xlabel("time [s]")
    bx.set_ylabel("|target - end-effector| [mm]")
    bx.set_title("tracking error of the nominal model's controller")
    changed = sorted({k.split(".")[1] for k, _, _ in config_differences(nominal.config.to_dict(), robot.config.to_dict())})
    rows = [", ".join(changed[i:i + 5]) for i in range(0, len(changed), 5)]
    bx.text(0.01, 0.02, "\n".join([f"as built: {Path(args.as_built).name}, differs in", *rows]),
            transform=bx.transAxes, va="bottom", fontsize=7)
    bx.set_ylim(bottom=-0.35 * max(float(r[1].max()) for r in runs.values()) * 1e3)
    bx.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=100)
    plt.close(fig)
    print(f"figure: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
