"""The analysis registry, results, option parsing and shared plotting of ``cableloop_sim.report``.

An *analysis* is a function ``fn(spec, opts, progress) -> Result``: ``spec`` says which mechanism
to load with which parameters (the thesis's for that figure, then the user's overrides), ``opts``
holds the analysis's own options, already checked. It returns a matplotlib figure and the
numbers behind it. Analyses register themselves with :func:`analysis`, under a name that says
what they show and with the thesis figure they correspond to.
"""
from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
from matplotlib.figure import Figure

from ..errors import CableloopError, InputError
from ..mechanism import Mechanism
from .mechanisms import applicable, load_any
from .progress import Progress

SQRT2 = math.sqrt(2.0)


# ----------------------------------------------------------------------------- options
@dataclass(frozen=True)
class Option:
    """One analysis option; on the command line ``--<name with dashes>``.

    ``kind``: ``float``, ``int``, ``floats`` (comma-separated list), ``str``, ``bool``,
    ``points`` (``x,y;x,y`` poses). ``inf`` is accepted where ``allow_inf`` (e.g. kr/f_o = inf
    for f_o = 0); NaN never.
    """

    name: str
    default: Any
    help: str
    kind: str = "float"
    choices: tuple[str, ...] = ()
    allow_inf: bool = False
    minimum: float | None = None

    @property
    def flag(self) -> str:
        return "--" + self.name.replace("_", "-")


def _number(text: Any, opt: Option) -> float:
    if isinstance(text, bool):
        raise InputError(f"{opt.flag}: expected a number, got {text!r}")
    if isinstance(text, str):
        t = text.strip().lower()
        named = {"inf": math.inf, "+inf": math.inf, "-inf": -math.inf, "sqrt2": SQRT2, "-sqrt2": -SQRT2}
        if t in named:
            value = named[t]
        else:
            try:
                value = float(t)
            except ValueError:
                raise InputError(f"{opt.flag}: expected a number, got {text!r}") from None
    else:
        try:
            value = float(text)
        except (TypeError, ValueError):
            raise InputError(f"{opt.flag}: expected a number, got {text!r}") from None
    if math.isnan(value):
        raise InputError(f"{opt.flag}: NaN is not a valid value")
    if math.isinf(value) and not opt.allow_inf:
        raise InputError(f"{opt.flag}: must be finite, got {text!r}")
    if opt.minimum is not None and value < opt.minimum:
        raise InputError(f"{opt.flag}: must be >= {opt.minimum}, got {value}")
    return value


def coerce_option(opt: Option, value: Any) -> Any:
    """Check and convert one option value (from the CLI: a string; from Python: a value)."""
    kind = opt.kind
    if kind == "float":
        return _number(value, opt)
    if kind == "int":
        v = _number(value, opt)
        if v != int(v):
            raise InputError(f"{opt.flag}: expected an integer, got {value!r}")
        return int(v)
    if kind == "floats":
        items = value.split(",") if isinstance(value, str) else list(np.atleast_1d(value))
        items = [i for i in items if not (isinstance(i, str) and not i.strip())]
        if not items:
            raise InputError(f"{opt.flag}: expected a comma-separated list of numbers, got {value!r}")
        return [_number(i, opt) for i in items]
    if kind == "points":
        if isinstance(value, str):
            rows = [r for r in value.split(";") if r.strip()]
            pts = [[_number(c, opt) for c in r.split(",")] for r in rows]
        else:
            pts = [[_number(c, opt) for c in np.atleast_1d(r)] for r in value]
        if not pts or len({len(p) for p in pts}) != 1:
            raise InputError(f"{opt.flag}: expected poses 'x,y;x,y' (all of one dimension), got {value!r}")
        return pts
    if kind == "str":
        value = str(value)
        if opt.choices and value not in opt.choices:
            raise InputError(f"{opt.flag}: expected one of {', '.join(opt.choices)}, got {value!r}")
        return value
    if kind == "bool":
        if isinstance(value, bool):
            return value
        t = str(value).strip().lower()
        if t in ("1", "true", "yes", "on"):
            return True
        if t in ("0", "false", "no", "off"):
            return False
        raise InputError(f"{opt.flag}: expected true or false, got {value!r}")
    raise InputError(f"unknown option kind {kind!r}")




# ----------------------------------------------------------------------------- mechanisms
#: The thesis's normalised parameters (r = a = 1, f_o = 1, m_p = 1, constant-force springs,
#: massless actuators and carriages, f_min = 0), by mechanism. Each analysis adds its own.
THESIS_UNIT: dict[str, dict[str, Any]] = {
    "planar_symmetric": dict(half_side=1.0, preload=1.0, stiffness=0.0, end_effector_mass=1.0,
                             actuator_mass=0.0, carriage_mass=0.0, min_tension=0.0),
    "planar_nonsymmetric": dict(half_side=1.0, preload=1.0, stiffness=0.0, end_effector_mass=1.0,
                                actuator_mass=0.0, carriage_mass=0.0, min_tension=0.0),
    "planar_simple_spool": dict(half_side=1.0, preload=1.0, stiffness=0.0, end_effector_mass=1.0,
                                actuator_mass=0.0, carriage_mass=0.0, min_tension=0.0),
    "spatial_symmetric": dict(circumradius=1.0, preload=1.0, stiffness=0.0, end_effector_mass=1.0,
                              actuator_mass=0.0, carriage_mass=0.0, min_tension=0.0),
    "planar_four_spool": dict(half_side=1.0, min_tension=0.0, max_tension=1.0, end_effector_mass=1.0),
    "spatial_six_spool": dict(circumradius=1.0, min_tension=0.0, max_tension=1.0, end_effector_mass=1.0),
    "planar_three_loop": {},
    "planar_three_loop_thesis": {},
    "planar_decoupled": {},
}


@dataclass
class MechSpec:
    """Which mechanism an analysis loads: ``name``, the figure's thesis parameters ``thesis`` and
    the user's ``user`` overrides (which win), and ``case`` values per panel (which win over both:
    a panel that varies kr/f_o sets the stiffness)."""

    name: str
    thesis: dict[str, Any] = field(default_factory=dict)
    user: dict[str, Any] = field(default_factory=dict)

    def params(self, **case: Any) -> dict[str, Any]:
        return {**self.thesis, **self.user, **case}

    def load(self, **case: Any) -> Mechanism:
        return load_any(self.name, **self.params(**case))

    def companion(self, name: str, thesis: dict[str, Any] | None = None, **case: Any) -> Mechanism:
        """Another mechanism of the same figure (the spool of a loop/spool comparison): its own
        thesis parameters, and the user's overrides that apply to it."""
        base = dict(THESIS_UNIT.get(name, {}))
        base.update(thesis or {})
        shared = {k: v for k, v in self.user.items() if applicable(name, k)}
        return load_any(name, **{**base, **shared, **case})


# ----------------------------------------------------------------------------- results
@dataclass
class Result:
    """What an analysis produces: the figure and the numbers behind it.

    ``data`` is JSON-able after :func:`jsonable` (arrays become lists, NaN becomes null);
    ``tables`` maps a name to (header, rows) written as CSV; ``summary`` holds a few headline
    numbers (shown in the report).
    """

    analysis: str
    figure_ref: str
    title: str
    figure: Figure
    data: dict[str, Any]
    tables: dict[str, tuple[list[str], list[list[Any]]]] = field(default_factory=dict)
    summary: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def save(self, out_dir: str | Path, stem: str | None = None, dpi: int = 110) -> dict[str, Path]:
        """Write ``<stem>.png``, ``<stem>.json`` and one CSV per table; returns the paths."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        stem = stem or self.analysis
        paths: dict[str, Path] = {}
        png = out / f"{stem}.png"
        self.figure.savefig(png, dpi=dpi)
        paths["png"] = png
        doc = {"analysis": self.analysis, "figure": self.figure_ref, "title": self.title,
               "summary": self.summary, "notes": self.notes, "data": self.data}
        js = out / f"{stem}.json"
        js.write_text(json.dumps(jsonable(doc, digits=10), separators=(",", ":"), allow_nan=False))
        paths["json"] = js
        for i, (name, (header, rows)) in enumerate(self.tables.items()):
            path = out / (f"{stem}.csv" if i == 0 else f"{stem}_{name}.csv")
            with path.open("w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(header)
                for row in rows:
                    w.writerow([_csv_cell(v) for v in row])
            paths[f"csv:{name}"] = path
        return paths


def _csv_cell(v: Any) -> Any:
    if isinstance(v, (float, np.floating)):
        return "" if not math.isfinite(float(v)) else f"{float(v):.10g}"
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.bool_,)):
        return bool(v)
    return v


def jsonable(obj: Any, digits: int | None = None) -> Any:
    """numpy -> lists, non-finite floats -> None, recursively (floats rounded to ``digits``
    significant digits if given)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v, digits) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist(), digits)
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        if not math.isfinite(f):
            return None
        return float(f"{f:.{digits}g}") if digits else f
    return obj


def long_table(grid_axes: Sequence[np.ndarray], names: Sequence[str], **fields: np.ndarray) -> tuple[list[str], list[list[Any]]]:
    """A long-form CSV table of gridded fields: one row per grid point."""
    mesh = np.meshgrid(*grid_axes, indexing="ij")
    cols = [m.ravel() for m in mesh] + [np.asarray(v).ravel() for v in fields.values()]
    return list(names) + list(fields), [list(r) for r in zip(*cols)]


# ----------------------------------------------------------------------------- registry
AnalysisFn = Callable[[MechSpec, dict[str, Any], Progress], Result]


@dataclass(frozen=True)
class Analysis:
    """A registered analysis: ``name``, the thesis ``figure`` it corresponds to, its chapter,
    what it computes, the mechanisms it accepts (first = default), the thesis parameters for
    them, its options, and the option values for a quick run (tests, ``report --quick``)."""

    name: str
    figure: str
    chapter: int
    summary: str
    mechanisms: tuple[str, ...]
    thesis: dict[str, Any]
    options: tuple[Option, ...]
    quick: dict[str, Any]
    fn: AnalysisFn
    as_configured: bool = False  # True: the shipped robot's config, not the thesis's normalised units

    def option(self, name: str) -> Option:
        for o in self.options:
            if o.name == name:
                return o
        raise InputError(f"analysis {self.name!r} has no option {name!r} "
                         f"(options: {', '.join(o.name for o in self.options) or 'none'})")


REGISTRY: dict[str, Analysis] = {}


def analysis(name: str, figure: str, chapter: int, summary: str, mechanisms: Sequence[str],
             thesis: dict[str, Any] | None = None, options: Sequence[Option] = (),
             quick: dict[str, Any] | None = None, as_configured: bool = False) -> Callable[[AnalysisFn], AnalysisFn]:
    """Register ``fn`` as analysis ``name`` (decorator). ``as_configured`` analyses start from the
    mechanism's own config (a desk-sized robot with its limits) instead of the thesis's units."""
    def deco(fn: AnalysisFn) -> AnalysisFn:
        if name in REGISTRY:
            raise ValueError(f"analysis {name!r} registered twice")
        REGISTRY[name] = Analysis(name, figure, chapter, summary, tuple(mechanisms), dict(thesis or {}),
                                  tuple(options), dict(quick or {}), fn, as_configured)
        return fn
    return deco


# ----------------------------------------------------------------------------- plotting
def new_figure(ncols: int = 1, nrows: int = 1, size: tuple[float, float] = (4.6, 4.3),
               projection: str | None = None, squeeze: bool = False) -> tuple[Figure, np.ndarray]:
    """A headless figure (no pyplot, Agg on save) with a grid of axes."""
    fig = Figure(figsize=(size[0] * ncols, size[1] * nrows), layout="constrained")
    kw = {} if projection is None else {"projection": projection}
    if projection == "3d":
        import mpl_toolkits.mplot3d  # noqa: F401  (registers the projection)
    axes = np.empty((nrows, ncols), dtype=object)
    for i in range(nrows):
        for j in range(ncols):
            axes[i, j] = fig.add_subplot(nrows, ncols, i * ncols + j + 1, **kw)
    return fig, (axes.ravel() if not squeeze else axes)


def suptitle(fig: Figure, text: str, size: float = 11.0) -> None:
    """A figure title wrapped to the figure's width (long parameter lists stay readable)."""
    import textwrap
    width = max(40, int(fig.get_figwidth() * 72 / (0.55 * size)))
    fig.suptitle("\n".join(textwrap.wrap(text, width)), fontsize=size)


def fmt(v: float, digits: int = 4) -> str:
    if isinstance(v, (int, np.integer)):
        return str(v)
    if not math.isfinite(v):
        return "inf" if v > 0 else ("-inf" if v < 0 else "nan")
    if abs(v - SQRT2) < 1e-9:
        return "sqrt2"
    if abs(v + SQRT2) < 1e-9:
        return "-sqrt2"
    return f"{v:.{digits}g}"


def pulley_labels(mech: Mechanism) -> list[str]:
    names = getattr(mech, "cable_names", [])
    anchors = np.asarray(getattr(mech, "anchors", np.zeros((0, mech.dof))))
    if len(anchors) == 6 and mech.dof == 2:  # three-loop: A_ij
        return [f"A{i + 1}{j + 1}" for i in range(3) for j in range(2)]
    if len(names) == len(anchors):
        return [n.upper() for n in names]
    return [f"P{i + 1}" for i in range(len(anchors))]


def draw_footprint(ax: Any, mech: Mechanism, labels: bool = True, color: str = "0.25") -> None:
    """The footprint polygon and the fixed pulleys (planar), axes in metres."""
    V = mech.footprint.vertices
    loop = np.vstack([V, V[:1]])
    ax.plot(loop[:, 0], loop[:, 1], "-", color=color, lw=1.0, label="footprint")
    anchors = np.asarray(getattr(mech, "anchors", mech.footprint.pulleys))
    ax.plot(anchors[:, 0], anchors[:, 1], "o", ms=6, mfc="white", mec="k", mew=1.2, label="pulleys", zorder=5)
    if labels:
        c = anchors.mean(axis=0)
        scale = mech.footprint.scale
        seen: dict[tuple[float, float], int] = {}
        for lab, a in zip(pulley_labels(mech), anchors):
            key = (round(a[0], 9), round(a[1], 9))
            k = seen.get(key, 0)
            seen[key] = k + 1
            d = a - c
            d = d / (np.linalg.norm(d) + 1e-300)
            pos = a + d * 0.06 * scale + np.array([0.0, -0.05 * scale * k])
            ax.annotate(lab, pos, ha="center", va="center", fontsize=8, color="0.2")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    lo, hi = mech.footprint.lower, mech.footprint.upper
    pad = 0.14 * (hi - lo)
    ax.set_xlim(lo[0] - pad[0], hi[0] + pad[0])
    ax.set_ylim(lo[1] - pad[1], hi[1] + pad[1])


def section_polygon(mech: Mechanism, normal_axis: int, offset: float) -> np.ndarray:
    """The polygon where the plane {p[normal_axis] = offset} cuts a spatial footprint, in the
    plane's two remaining coordinates (ordered round its centre)."""
    V = mech.footprint.vertices
    pts = []
    for i in range(len(V)):
        for j in range(i + 1, len(V)):
            a, b = V[i], V[j]
            da, db = a[normal_axis] - offset, b[normal_axis] - offset
            if abs(da) < 1e-12:
                pts.append(a)
            if da * db < 0:
                pts.append(a + (b - a) * da / (da - db))
    keep = [i for i in range(3) if i != normal_axis]
    if not pts:
        return np.zeros((0, 2))
    P = np.array(pts)
    P = P[mech.footprint.margin(P) >= -1e-9 * mech.footprint.scale][:, keep]
    if len(P) < 3:
        return P
    from scipy.spatial import ConvexHull
    try:
        hull = ConvexHull(P)
    except Exception:  # a degenerate section (a point or a segment)
        return P
    return P[hull.vertices]


def draw_section(ax: Any, mech: Mechanism, normal_axis: int, offset: float) -> None:
    poly = section_polygon(mech, normal_axis, offset)
    names = "xyz"
    keep = [i for i in range(3) if i != normal_axis]
    if len(poly) >= 3:
        loop = np.vstack([poly, poly[:1]])
        ax.plot(loop[:, 0], loop[:, 1], "-", color="0.25", lw=1.0, label="octahedron section")
    anchors = np.asarray(mech.anchors)
    on = np.abs(anchors[:, normal_axis] - offset) < 1e-9
    if np.any(on):
        ax.plot(anchors[on][:, keep[0]], anchors[on][:, keep[1]], "o", ms=6, mfc="white", mec="k", mew=1.2,
                label="pulleys", zorder=5)
    ax.set_xlabel(f"{names[keep[0]]} (m)")
    ax.set_ylabel(f"{names[keep[1]]} (m)")
    ax.set_aspect("equal")
    s = mech.footprint.upper[keep] * 1.12
    ax.set_xlim(-s[0], s[0])
    ax.set_ylim(-s[1], s[1])


def draw_octahedron(ax: Any, mech: Mechanism) -> None:
    """Wireframe of a spatial footprint (edges between vertices at the shortest distance)."""
    V = mech.footprint.vertices
    D = np.linalg.norm(V[:, None] - V[None], axis=2)
    dmin = np.min(D[D > 1e-12])
    for i in range(len(V)):
        for j in range(i + 1, len(V)):
            if D[i, j] <= dmin * (1 + 1e-9):
                ax.plot(*zip(V[i], V[j]), color="0.4", lw=0.7)
    ax.scatter(*V.T, color="k", s=12)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    a = float(np.max(np.abs(V)))
    for setter in (ax.set_xlim, ax.set_ylim, ax.set_zlim):
        setter(-a, a)
    ax.set_box_aspect((1, 1, 1))


def zero_contour(ax: Any, X: np.ndarray, Y: np.ndarray, Z: np.ndarray, **kw: Any) -> bool:
    """Draw the zero level of Z (NaN outside) if it has one; returns whether it did (matplotlib
    warns on a level that is not crossed, and the tests turn warnings into errors)."""
    finite = np.isfinite(Z)
    if not np.any(finite):
        return False
    zmin, zmax = np.nanmin(Z[finite]), np.nanmax(Z[finite])
    tol = 1e-9 * max(abs(zmin), abs(zmax))
    if not (zmin < -tol and zmax > tol):
        return False
    ax.contour(X, Y, np.ma.masked_invalid(Z), levels=[0.0], **kw)
    return True


def level_contour(ax: Any, X: np.ndarray, Y: np.ndarray, Z: np.ndarray, level: float, **kw: Any) -> bool:
    return zero_contour(ax, X, Y, Z - level, **kw)


def legend_proxy(ax: Any, handles: list[tuple[str, dict[str, Any]]], **kw: Any) -> None:
    """A legend for contour lines (which have no automatic legend entries)."""
    from matplotlib.lines import Line2D
    proxies = [Line2D([], [], **style) for _, style in handles]
    existing, labels = ax.get_legend_handles_labels()
    ax.legend(existing + proxies, labels + [n for n, _ in handles], fontsize=7, **kw)


CABLE_COLORS = {"a1": "tab:blue", "b1": "tab:orange", "a2": "tab:green", "b2": "tab:red",
                "a3": "tab:purple", "b3": "tab:brown"}


def cable_color(name: str, i: int = 0) -> str:
    return CABLE_COLORS.get(name, f"C{i % 10}")


def describe(mech: Mechanism, keys: Sequence[str] = ("preload", "stiffness")) -> str:
    """A short parameter string for titles: sizes, f_o, k, kr/f_o."""
    parts = []
    cfg = mech.config
    if cfg.get("half_width") is not None:
        w, h = float(cfg["half_width"]), float(cfg["half_height"])
        parts.append(f"r = {fmt(w)} m" if w == h else f"x_b2 = {fmt(w)} m, y_b2 = {fmt(h)} m")
    if cfg.get("circumradius") is not None:
        parts.append(f"a = {fmt(float(cfg['circumradius']))} m")
    fo = cfg.get("preload")
    k = cfg.get("stiffness")
    if "preload" in keys and fo is not None:
        parts.append(f"f_o = {fmt(float(fo))} N")
    if "stiffness" in keys and k is not None:
        parts.append(f"k = {fmt(float(k))} N/m")
        size = getattr(mech, "size", None)
        if fo and size:
            parts.append(f"kr/f_o = {fmt(float(k) * size / float(fo))}")
    return ", ".join(parts)


def catch(fn: Callable[[], Any], default: Any = math.nan) -> Any:
    """Run a library call that may legitimately fail at an extreme point (returns default)."""
    try:
        with np.errstate(all="ignore"):
            out = fn()
    except (CableloopError, ValueError, ZeroDivisionError):
        return default
    if isinstance(out, float) and not math.isfinite(out):
        return default
    return out
