"""Thesis numbers of the report's table that the project's other tests do not cover."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cableloop_sim import load_mechanism
from cableloop_sim.analysis.cables import cable_boundary_along
from cableloop_sim.report import printed

SPATIAL = dict(circumradius=1.0, preload=1.0, stiffness=0.0, end_effector_mass=1.0, actuator_mass=0.0,
               carriage_mass=0.0)


def sweep(mech, direction, amplitude, omega, n=4001):
    th = np.linspace(0, 2 * np.pi, n)
    d = np.asarray(direction, dtype=float)
    d /= np.linalg.norm(d)
    s, c = np.sin(th)[:, None], np.cos(th)[:, None]
    return mech.dynamics(amplitude * s * d, amplitude * omega * c * d, -amplitude * omega**2 * s * d)


@pytest.mark.parametrize("q_f", [0.38, 0.4, 0.45])
def test_eq4_41_z_axis_boundary_sign(q_f):
    """(4.41) printed q_f = -a/(2 sqrt(a^2 + z^2)) has no solution for q_f > 0; with the sign fixed
    |z_lim| = a sqrt(1/(4 q_f^2) - 1) is where f_b1 vanishes on the z axis (inside only for q_f > 1/(2 sqrt2))."""
    mech = load_mechanism("spatial_symmetric", **SPATIAL)
    z = cable_boundary_along(mech, [0.0, 0.0, 1.0], "b1", f_ext_box=q_f)
    assert z == pytest.approx(math.sqrt(1 / (4 * q_f**2) - 1), abs=1e-9)
    assert printed.eq4_41_qf(z) < 0  # the printed form cannot give a positive q_f
    assert math.isnan(cable_boundary_along(mech, [0.0, 0.0, 1.0], "b1", f_ext_box=0.3))  # outside: no boundary


@pytest.mark.parametrize("d, m_m", [(0.0, 1.0), (1.0, 0.5), (0.5, 2.0), (1.4, 0.0)])
def test_eq6_28_actuator_force_along_x(d, m_m):
    """|f_m1| along x at omega_max and sin(wt) = 1 is (f_o/2)(1 + dc/4) + ((4 + dc)/10) m_m f_o/m_p (the
    notes' reading of 6.27/6.28), not (6.28); it is the maximum over the period for light sliders (the
    table's case d = 0, m_m = m_p), while heavy sliders peak inside the period."""
    mech = load_mechanism("planar_symmetric", half_side=1.0, preload=1.0, stiffness=d, end_effector_mass=1.0,
                          actuator_mass=m_m, carriage_mass=0.0)
    w = mech.max_trajectory_frequency([1.0, 0.0], 1.0)
    fm = np.abs(sweep(mech, [1.0, 0.0], 1.0, w).actuator_forces[:, 0])  # th[1000] = pi/2
    notes = printed.eq6_28_corrected_fm_max(1, 1, m_m, d, 1)
    assert fm[1000] == pytest.approx(notes, rel=1e-6)
    assert fm.max() >= notes - 1e-8
    if m_m <= 1.0:
        assert fm.max() == pytest.approx(notes, rel=1e-5)
    if m_m > 0:
        assert abs(fm[1000] - printed.eq6_28_fm_max(1, 1, m_m, d, 1)) > 0.05


def test_eq6_45_vertex_direction_stiffness_limit():
    """f_a2 = f_b2 at (x, 0, 0) vanish at ka/f_o = 2/(1 - sqrt(1 + x^2/a^2)): -12.928 at x = a/sqrt3."""
    x = 1 / math.sqrt(3)
    limit = printed.eq6_45_threshold(x)
    assert limit == pytest.approx(-12.928203, abs=1e-6)
    for k, positive in ((limit + 0.01, True), (limit - 0.01, False)):
        t = load_mechanism("spatial_symmetric", **{**SPATIAL, "stiffness": k}).statics([x, 0.0, 0.0]).tensions
        assert t[2] == pytest.approx(t[3], abs=1e-12)
        assert bool(t[2] > 0) is positive


@pytest.mark.parametrize("rho, expect", [(0.0, 1.37139), (-2.0, 1.34278)])
def test_eq6_54_actuator_force_towards_a_vertex(rho, expect):
    mech = load_mechanism("spatial_symmetric", **{**SPATIAL, "stiffness": rho, "actuator_mass": 1.0})
    w = mech.max_trajectory_frequency([1.0, 0.0, 0.0], 0.4)
    fm = np.abs(sweep(mech, [1.0, 0.0, 0.0], 0.4, w).actuator_forces[:, 0]).max()
    assert fm == pytest.approx(expect, abs=1e-5)
    assert fm == pytest.approx(printed.eq6_54_fm1_max(1, 1, 1, 1, 0.4, rho), rel=1e-6)


def test_sec5_3_1_table_is_an_unweighted_polar_mean():
    """The table of Sec. 5.3.1 (0.6660, 0.7144 spool; 0.4749, 0.5168 loop) is an unweighted mean over a
    polar grid of 10 radii from 0 to rho r x 36 angles (f_min = 0.1, f_o = 2, k = 0): 0.6692, 0.7172,
    0.4834, 0.5248, within 0.4-1.8 %. Every area-weighted scheme is 9-21 % lower (the issue said 13-21 %: spool rho = 0.8 is 9-10 %), and the schemes agree
    with each other; the disk samples are recomputed here from their definition."""
    from cableloop_sim.analysis.force import disk_samples
    from cableloop_sim.report.ch5 import SEC5_3_1, SEC5_3_1_SCHEME, sec5_3_1_values
    pts, w = disk_samples(0.9, 2, "unweighted_polar", 10, angles=36)
    r = np.round(np.linalg.norm(pts, axis=1), 12)
    assert len(pts) == 360 and np.allclose(w, 1 / 360)
    assert sorted(set(r)) == pytest.approx(np.linspace(0, 0.9, 10))
    assert np.count_nonzero(r == 0) == 36  # the centre, 36 times: not an area mean
    vals = sec5_3_1_values(**SEC5_3_1_SCHEME)
    expect = {("spool", 0.9): 0.6692, ("spool", 0.8): 0.7172, ("spring-loaded", 0.9): 0.4834,
              ("spring-loaded", 0.8): 0.5248}
    for key, thesis in SEC5_3_1.items():
        assert vals[key] == pytest.approx(expect[key], abs=5e-5)
        assert abs(vals[key] / thesis - 1) <= 0.018
    area = {s: sec5_3_1_values(scheme=s, n=48) for s in ("polar", "grid", "random")}
    for key, thesis in SEC5_3_1.items():
        for s in area:
            assert 0.09 <= 1 - area[s][key] / thesis <= 0.215, (s, key)
        assert max(a[key] for a in area.values()) - min(a[key] for a in area.values()) < 0.01
