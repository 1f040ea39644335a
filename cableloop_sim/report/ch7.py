"""Chapter 7: the decoupled mechanism: stiffness against geometry, motions and actuator force of the
compliant model (Eqs. 7.32-7.39, Figs. 7.5-7.9)."""
from __future__ import annotations

from typing import Any

import numpy as np

from ..families.decoupled import axis_stiffness
from ..families.decoupled_dynamics import MODELS, THESIS_FIGURES, THESIS_OMEGA, CompliantAxis
from .core import analysis, fmt, MechSpec, new_figure, Option, Result, suptitle
from .progress import Progress

MODEL_STYLE = {"as_printed": "-", "corrected": "--"}
LINES = {"P": "k", "A2": "C0", "S4": "C1", "C4": "C2", "S3": "C3", "C3": "C4"}


@analysis("decoupled_stiffness", "Eqs. 7.32-7.39", 7,
          "axis stiffness k_y of the decoupled mechanism against the drive-routing geometry (7.32) and the assist "
          "length (7.39), as printed and corrected", ["planar_decoupled"],
          options=[Option("k", 1e5, "cable EA k, N", minimum=1e-9),
                   Option("k2", 2e4, "assist stiffness k_2, N/m (panel a)", minimum=1e-9),
                   Option("lengths", "0.3,0.7,0.4", "l_11, l_12, l_13 of the marked example, m", "floats", minimum=1e-9),
                   Option("l12", "0.25,0.5,1", "l_12 values of panel (b), m", "floats", minimum=1e-9)],
          quick={"l12": "0.5"})
def decoupled_stiffness(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    from ..errors import InputError
    if len(opts["lengths"]) != 3:
        raise InputError(f"--lengths expects l_11,l_12,l_13, got {opts['lengths']}")
    k, k2 = opts["k"], opts["k2"]
    l11, l12, l13 = opts["lengths"]
    l1 = l11 + l12 + l13
    share = np.linspace(0.02, 0.98, 200)
    fig, axes = new_figure(2, 1, size=(5.0, 4.2))
    progress.total = 2
    ax = axes[0]
    data: dict[str, Any] = {"share": share, "l_1": l1}
    rows = []
    for model in MODELS:
        L12 = share * l1
        side = (l1 - L12) / 2
        ky = axis_stiffness(side, L12, side, k, k2, model)
        ax.plot(share, ky / 1e3, MODEL_STYLE[model], color="C0" if model == "as_printed" else "C1",
                label=f"{model}, l_11 = l_13")
        data[f"k_y_{model}"] = ky
        ex = float(axis_stiffness(l11, l12, l13, k, k2, model))
        ax.plot([l12 / l1], [ex / 1e3], "o", color="C0" if model == "as_printed" else "C1",
                label=f"example l = ({fmt(l11)}, {fmt(l12)}, {fmt(l13)}) m: {ex:.2f} N/m ({model})")
        data[f"example_{model}"] = ex
        rows += [[model, "share", s, l1, k, k2, v] for s, v in zip(share, ky)]
    ax.set_xlabel("l_12 / l_1 (drive routing share between the connectors)")
    ax.set_ylabel("k_y (kN/m)")
    ax.set_title(f"(a) Eq. 7.32: l_1 = {fmt(l1)} m, k = EA = {fmt(k)} N, k_2 = {fmt(k2)} N/m", fontsize=8)
    ax.legend(fontsize=6)
    progress.update()
    ax = axes[1]
    l2 = np.linspace(0.1, 2.0, 200)
    for i, L12 in enumerate(opts["l12"]):
        for model in MODELS:
            ky = axis_stiffness(L12 / 2, L12, L12 / 2, k, k / l2, model)  # l_12 = l_11 + l_13, k_2 = k/l_2 (7.38)
            ax.plot(l2, ky / 1e3, MODEL_STYLE[model], color=f"C{i}",
                    label=f"l_12 = {fmt(L12)} m ({model})")
            rows += [[model, "l2", x, L12, k, k / x, v] for x, v in zip(l2, ky)]
        data[f"l12={L12}"] = {m: axis_stiffness(L12 / 2, L12, L12 / 2, k, k / l2, m) for m in MODELS}
    ex39 = float(axis_stiffness(0.25, 0.5, 0.25, k, k / 0.5))
    ax.plot([0.5], [ex39 / 1e3], "ko", label=f"Eq. 7.39, l_12 = l_2 = 0.5 m: {ex39:.0f} N/m")
    ax.set_xlabel("l_2 (assist half length, m), k_2 = k/l_2")
    ax.set_ylabel("k_y (kN/m)")
    ax.set_yscale("log")
    ax.set_title(f"(b) Eqs. 7.36/7.39: k_y = 8k/(l_12 + l_2) as printed; k = {fmt(k)} N", fontsize=8)
    ax.legend(fontsize=6, ncol=2)
    data["l2"] = l2
    data["eq7_39_example"] = ex39
    progress.update()
    suptitle(fig, "Stiffness of one axis of the decoupled mechanism (Sec. 7.2): as printed (solid, last member of "
                 "7.31) and corrected (dashed, first member)")
    return Result("decoupled_stiffness", "Eqs. 7.32-7.39", "Decoupled axis stiffness", fig, data,
                  {"stiffness": (["model", "sweep", "value", "l_12_or_l_1", "k_N", "k2_N_per_m", "k_y_N_per_m"], rows)},
                  {"k_y example (as printed, corrected)": (round(data["example_as_printed"], 2),
                                                           round(data["example_corrected"], 2)),
                   "Eq. 7.39 example": round(ex39, 2)})


def _axes_for(spec: MechSpec, figure: str, model: str, source: str) -> CompliantAxis:
    if source == "config":
        return spec.load().compliant_axis("y", model)
    return CompliantAxis(THESIS_FIGURES[figure], model=model)


def _figure_label(fig: str) -> str:
    p = THESIS_FIGURES[fig]
    c = p.c_assist
    return f"k = {fmt(p.k_assist)} N/m" + (f", c = {fmt(c)} N s/m" if c else ", undamped")


COMMON = [Option("models", "as_printed,corrected", "models drawn (as_printed solid, corrected dashed)", "str"),
          Option("omega", THESIS_OMEGA, "trajectory frequency w, rad/s (y_p = Y sin(wt))", minimum=0.0),
          Option("amplitude", 1.0, "trajectory amplitude Y, m"),
          Option("t_end", 2.0, "time span, s", minimum=1e-6),
          Option("samples", 400, "time samples", "int", minimum=8),
          Option("source", "thesis", "parameters: the thesis's (THESIS_FIGURES) or the mechanism config", "str",
                 choices=("thesis", "config"))]


def _models(text: str) -> list[str]:
    from ..errors import InputError
    out = [m.strip() for m in text.split(",") if m.strip()]
    bad = [m for m in out if m not in MODELS]
    if bad or not out:
        raise InputError(f"--models expects a list of {', '.join(MODELS)}, got {text!r}")
    return out


def _harmonic_panels(spec: MechSpec, opts: dict[str, Any], progress: Progress, figures: list[str], what: str,
                     name: str, ref: str) -> Result:
    models = _models(opts["models"])
    t = np.linspace(0.0, opts["t_end"], opts["samples"])
    fig, axes = new_figure(len(figures), 1, size=(4.8, 3.8))
    progress.total = len(figures) * len(models)
    data: dict[str, Any] = {"t": t, "omega": opts["omega"], "amplitude": opts["amplitude"], "figures": {}}
    rows = []
    summary = {}
    for ax, f in zip(axes, figures):
        data["figures"][f] = {}
        for model in models:
            chain = _axes_for(spec, f, model, opts["source"])
            sol = chain.harmonic(opts["omega"], opts["amplitude"])
            if what == "motions":
                Z = sol.displacements(t)
                ax.plot(t, sol.end_effector(t), MODEL_STYLE[model], color="k", lw=1.0,
                        label="P (prescribed)" if model == models[0] else None)
                for j, body in enumerate(chain.body_names):
                    ax.plot(t, Z[:, j], MODEL_STYLE[model], color=LINES.get(body, f"C{j}"), lw=1.2,
                            label=f"{body} ({model})")
                data["figures"][f][model] = {"bodies": list(chain.body_names), "displacements": Z,
                                             "amplitudes": sol.amplitudes, "phases": sol.phases}
                rows += [[f, model, ti, *zi] for ti, zi in zip(t, Z)]
                summary[f"Fig. {f} {model}: amplitudes {'/'.join(chain.body_names)} (m)"] = \
                    [round(float(v), 5) for v in sol.amplitudes]
            else:
                F = sol.actuator_force(t)
                ax.plot(t, F, MODEL_STYLE[model], lw=1.4, label=f"f_a2 ({model}), amplitude {float(sol.force_amplitude):.2f} N")
                data["figures"][f][model] = {"force": F, "amplitude": float(sol.force_amplitude),
                                             "phase": float(sol.force_phase)}
                rows += [[f, model, ti, fi] for ti, fi in zip(t, F)]
                summary[f"Fig. {f} {model}: actuator force amplitude (N)"] = round(float(sol.force_amplitude), 4)
            progress.update()
        ax.set_xlabel("t (s)")
        ax.set_ylabel("displacement (m)" if what == "motions" else "actuator force f_a2 (N)")
        src = _figure_label(f) if opts["source"] == "thesis" else "config parameters"
        ax.set_title(f"Fig. {f}: {src}, masses 1 kg\ny_p = {fmt(opts['amplitude'])} sin({fmt(opts['omega'])} t) m",
                     fontsize=8)
        ax.legend(fontsize=6, ncol=2)
    header = (["figure", "model", "t_s"] + ["A2", "S4", "C4", "S3", "C3"]) if what == "motions" else \
        ["figure", "model", "t_s", "f_a2_N"]
    title = "Motions of the bodies" if what == "motions" else "Actuator force"
    suptitle(fig, f"{title} of the compliant y axis ({ref}): harmonic steady state; solid as printed (7.61-7.77), "
                 "dashed corrected")
    return Result(name, ref, title, fig, data, {what: (header, rows)}, summary)


@analysis("decoupled_motions", "Figs. 7.5, 7.6, 7.8", 7,
          "steady-state motions of the actuator, sliders and connectors of the compliant y axis for y_p = sin(2 pi t): "
          "k = 1e4 N/m, 300 N/m, and 300 N/m with damping", ["planar_decoupled"],
          options=COMMON + [Option("figures", "7.5,7.6,7.8", "thesis parameter sets (7.5, 7.6, 7.8)", "str")],
          quick={"samples": 20, "figures": "7.6"})
def decoupled_motions(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    return _harmonic_panels(spec, opts, progress, _figures(opts["figures"], ("7.5", "7.6", "7.8")), "motions",
                            "decoupled_motions", "Figs. 7.5, 7.6, 7.8")


@analysis("decoupled_actuator_force", "Figs. 7.7, 7.9", 7,
          "actuator force f_a2 of the compliant y axis along y_p = sin(2 pi t), undamped (7.7) and damped (7.9)",
          ["planar_decoupled"],
          options=COMMON + [Option("figures", "7.7,7.9", "thesis parameter sets (7.7, 7.9)", "str")],
          quick={"samples": 20, "figures": "7.9"})
def decoupled_actuator_force(spec: MechSpec, opts: dict[str, Any], progress: Progress) -> Result:
    return _harmonic_panels(spec, opts, progress, _figures(opts["figures"], ("7.7", "7.9", "7.5", "7.6", "7.8")),
                            "force", "decoupled_actuator_force", "Figs. 7.7, 7.9")


def _figures(text: str, allowed: tuple[str, ...]) -> list[str]:
    from ..errors import InputError
    out = [f.strip() for f in text.split(",") if f.strip()]
    bad = [f for f in out if f not in allowed]
    if bad or not out:
        raise InputError(f"--figures expects a list of {', '.join(allowed)}, got {text!r}")
    return out
