"""The run summary figure (``summary.png``): legends never hide a pulley, every cable has its own
colour, and spatial robots are drawn in the xz and yz planes too. Checked on the figure itself
(display coordinates after drawing), for a synthetic run of each kind of robot."""
from __future__ import annotations

import numpy as np
import pytest

from cableloop_sim import load_mechanism
from cableloop_ros.summary import RunData, write_figure


def synthetic_run(mech) -> RunData:
    """A small circle about the footprint's centre, with a lag, and smooth tensions."""
    t = np.linspace(0.0, 4.0, 200)
    centre = mech.footprint.vertices.mean(axis=0)[: mech.dof]
    radius = 0.25 * np.ptp(mech.footprint.vertices[:, 0])
    path = np.tile(centre, (len(t), 1))
    path[:, 0] += radius * np.cos(t)
    path[:, 1] += radius * np.sin(t)
    n = len(mech.cable_names)
    tensions = 5.0 + np.sin(t[:, None] + np.arange(n)[None, :])
    return RunData(t, path, t, path + 1e-3, t, tensions)


@pytest.fixture
def drawn(monkeypatch, tmp_path):
    """The matplotlib Figure ``write_figure`` made (kept from its ``plt.close``)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    kept = []
    real_close = plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: kept.append(fig))

    def draw(name: str):
        mech = load_mechanism(name)
        write_figure(synthetic_run(mech), mech, 0.5, tmp_path / f"{name}.png")
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000
        fig = kept[-1]
        fig.canvas.draw()
        return mech, fig
    yield draw
    for fig in kept:
        real_close(fig)


def _path_axes(fig):
    return [ax for ax in fig.axes if ax.get_title().startswith("end-effector path")]


def _tension_axes(fig):
    [ax] = [ax for ax in fig.axes if ax.get_title() == "cable tensions"]
    return ax


@pytest.mark.parametrize("name", ["planar_symmetric", "planar_decoupled", "spatial_symmetric"])
def test_no_legend_hides_a_pulley(drawn, name):
    mech, fig = drawn(name)
    renderer = fig.canvas.get_renderer()
    legends = [leg.get_window_extent(renderer) for ax in fig.axes
               for leg in [ax.get_legend()] if leg is not None]
    assert legends
    for ax in _path_axes(fig):
        [pulleys] = [line for line in ax.lines if line.get_label() == "pulleys"]
        points = ax.transData.transform(np.column_stack(pulleys.get_data()))
        for box in legends:
            hidden = [p for p in points if box.contains(*p)]
            assert not hidden, f"a legend covers pulleys at {hidden} in {ax.get_title()}"


@pytest.mark.parametrize("name", ["planar_symmetric", "planar_decoupled", "spatial_symmetric"])
def test_every_cable_has_its_own_colour(drawn, name):
    mech, fig = drawn(name)
    cables = [line for line in _tension_axes(fig).lines if line.get_label() in mech.cable_names]
    assert [line.get_label() for line in cables] == list(mech.cable_names)
    colours = [tuple(np.round(matplotlib_rgba(line.get_color()), 3)) for line in cables]
    assert len(set(colours)) == len(colours), f"repeated colours among {len(colours)} cables"


def matplotlib_rgba(colour):
    from matplotlib.colors import to_rgba
    return to_rgba(colour)


def test_spatial_robots_are_drawn_in_three_planes(drawn):
    mech, fig = drawn("spatial_symmetric")
    planes = sorted((ax.get_xlabel(), ax.get_ylabel()) for ax in _path_axes(fig))
    assert planes == [("x [m]", "y [m]"), ("x [m]", "z [m]"), ("y [m]", "z [m]")]
    for ax in _path_axes(fig):  # each view shows the path's extent in its own plane
        [target] = [line for line in ax.lines if line.get_label() == "target"]
        x, y = target.get_data()
        i, j = ("xyz".index(ax.get_xlabel()[0]), "xyz".index(ax.get_ylabel()[0]))
        run = synthetic_run(mech)
        np.testing.assert_allclose(x, run.target[:, i])
        np.testing.assert_allclose(y, run.target[:, j])


def test_planar_robots_keep_one_view(drawn):
    mech, fig = drawn("planar_symmetric")
    assert [(ax.get_xlabel(), ax.get_ylabel()) for ax in _path_axes(fig)] == [("x [m]", "y [m]")]
