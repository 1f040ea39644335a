"""Chapter 7: the decoupled non-redundant slider mechanism, one test per equation or property."""
from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from cableloop_sim import (ConfigError, InputError, NotApplicableError, SolverError, WorkspaceError,
                           load_mechanism)
from cableloop_sim.config import MECHANISM_DIR
from cableloop_sim.families.decoupled import (DEFAULT_CABLE_NAMES, DecoupledSlider, axis_stiffness,
                                              compliance_matrix, structure_matrix)
from cableloop_sim.families.decoupled_dynamics import (MODELS, THESIS_FIGURES, THESIS_OMEGA, ChainParameters,
                                                       CompliantAxis)

SHIPPED_YAML = MECHANISM_DIR / "planar_decoupled.yaml"
L_EX = (0.3, 0.7, 0.4)  # thesis-notes' example: l_11, l_12, l_13
PIECES_EX = [0.15, 0.15, 0.35, 0.35, 0.4]  # the same as five pieces (A2S4 + S4C4 = l_11, ...)

ch7 = settings(max_examples=40, deadline=None, derandomize=True)  # seeded; not a global profile

coord = st.floats(-0.249, 0.249)
force = st.floats(-100.0, 100.0)


@pytest.fixture(scope="module")
def mech() -> DecoupledSlider:
    return load_mechanism("planar_decoupled")


@pytest.fixture(scope="module")
def ex() -> DecoupledSlider:
    return example()


def example(**kw) -> DecoupledSlider:
    """The thesis-notes' numbers on both axes: l = (0.3, 0.7, 0.4), k = EA = 1e5, k_2 = EA/l_2 = 2e4."""
    base = dict(drive_lengths_x=PIECES_EX, drive_lengths_y=PIECES_EX, assist_length_x=5.0, assist_length_y=5.0,
                cable_stiffness=1e5, drive_preload=20.0, assist_preload=30.0, min_tension=0.0, max_tension=1e4,
                max_actuator_force=1e3)
    base.update(kw)
    return load_mechanism("planar_decoupled", **base)


def unit_masses(**kw) -> DecoupledSlider:
    return example(end_effector_mass=1.0, actuator_mass=1.0, slider_mass=1.0, connector_mass=1.0, **kw)


def by_name(m: DecoupledSlider, tensions: np.ndarray) -> dict[str, np.ndarray]:
    return {n: tensions[..., i] for i, n in enumerate(m.cable_names)}


def thesis_residuals(m: DecoupledSlider, T: dict, f_a: np.ndarray, a: np.ndarray, f_e: np.ndarray) -> np.ndarray:
    """Eqs. (7.40)-(7.51) transcribed from the thesis, with the tensions looked up by name."""
    mp, ma = m.end_effector_mass, m.actuator_mass
    ms, mc = float(m.config["slider_mass"]), float(m.config["connector_mass"])
    ax, ay, fex, fey, fa1, fa2 = a[..., 0], a[..., 1], f_e[..., 0], f_e[..., 1], f_a[..., 0], f_a[..., 1]
    f1p, f2p, f3p, f4p = T["y_ps1"], T["y_ps2"], T["x_ps3"], T["x_ps4"]
    c1A1, c1s1, c2s1, c2s2, A1s2 = T["x_c1a1"], T["x_s1c1"], T["x_c2s1"], T["x_s2c2"], T["x_a1s2"]
    c3A2, c3s3, c4s3, c4s4, A2s4 = T["y_c3a2"], T["y_s3c3"], T["y_c4s3"], T["y_s4c4"], T["y_a2s4"]
    return np.stack([
        mp * ax - (2 * f3p - 2 * f4p + fex),  # 7.40
        mp * ay - (2 * f1p - 2 * f2p + fey),  # 7.41
        -mc * ax - (f3p + c1A1 - c1s1 - f4p),  # 7.42
        -mc * ax - (f3p + c2s1 - c2s2 - f4p),  # 7.43
        -mc * ay - (f1p + c3s3 - c3A2 - f2p),  # 7.44
        -mc * ay - (f1p + c4s4 - c4s3 - f2p),  # 7.45
        ms * ax - (c2s1 - c1s1),  # 7.46
        ms * ax - (A1s2 - c2s2),  # 7.47
        ms * ay - (c3s3 - c4s3),  # 7.48
        ms * ay - (c4s4 - A2s4),  # 7.49
        ma * ax - (fa1 + c1A1 - A1s2),  # 7.50
        ma * ay - (fa2 + A2s4 - c3A2),  # 7.51
    ], axis=-1)


def loop_closure(m: DecoupledSlider, tensions: np.ndarray) -> np.ndarray:
    """(7.16) and (7.20): assist halves share 2 f_o2, belt elongations sum to zero, per axis."""
    f_o1, f_o2 = float(m.config["drive_preload"]), float(m.config["assist_preload"])
    out = []
    for k, key in ((0, "drive_lengths_x"), (7, "drive_lengths_y")):
        L = np.array(m.config[key])
        out.append((tensions[..., k:k + 5] - f_o1) @ L)
        out.append(tensions[..., k + 5] + tensions[..., k + 6] - 2 * f_o2)
    return np.stack(out, axis=-1)


# ----------------------------------------------------------------------------- kinematics
@ch7
@given(coord, coord)
def test_7_5_7_6_inverse_kinematics(mech, x, y):
    m = mech
    kin = m.inverse_kinematics([x, y])
    np.testing.assert_array_equal(kin.actuators, [x, y])  # d_1 = x, d_2 = y
    np.testing.assert_allclose(m.body_displacements([x, y]), [x, y, x, x, y, y, -x, -x, -y, -y])
    with pytest.raises(NotApplicableError):
        kin.springs


@ch7
@given(coord, coord)
def test_7_1_to_7_4_span_changes(mech, x, y):
    m = mech
    p = np.array([x, y])
    spans = np.linalg.norm(m.slider_positions(p) - p, axis=1)  # |PS_1| ... |PS_4|
    spans0 = np.linalg.norm(m.slider_positions([0.0, 0.0]), axis=1)
    d1, d2 = m.inverse_kinematics(p).actuators
    np.testing.assert_allclose(spans - spans0, [-d2, d2, -d1, d1], atol=1e-15)
    lengths = dict(zip(m.cable_names, m.inverse_kinematics(p).cable_lengths))
    np.testing.assert_allclose([lengths[n] for n in ("y_ps1", "y_ps2", "x_ps3", "x_ps4")], spans)
    np.testing.assert_allclose(lengths["y_c4s3"], 0.6)  # drive pieces keep their lengths


def test_7_11_jacobian_is_identity_against_finite_differences(mech):
    rng = np.random.default_rng(7)
    P = rng.uniform(-0.2, 0.2, (25, 2))
    h = 1e-6
    fd = np.stack([(mech.inverse_kinematics(P + h * e).actuators - mech.inverse_kinematics(P - h * e).actuators) / (2 * h)
                   for e in np.eye(2)], axis=-1)
    np.testing.assert_allclose(mech.jacobian(P), fd, atol=1e-9)
    np.testing.assert_array_equal(mech.jacobian(P[0]), np.eye(2))


def test_forward_kinematics_single_assembly_mode(mech):
    np.testing.assert_allclose(mech.forward_kinematics([0.1, -0.2]), [[0.1, -0.2]])
    sols = mech.forward_kinematics([[0.0, 0.0], [0.4, 0.0]])
    assert sols[0].shape == (1, 2) and sols[1].shape == (0, 2)  # outside the footprint: none


# ----------------------------------------------------------------------------- statics
@ch7
@given(coord, coord, force, force, st.floats(-1, 1), st.floats(-1, 1))
def test_7_13_actuator_force_and_virtual_work(mech, x, y, fx, fy, vx, vy):
    m = mech
    s = m.statics([x, y], [fx, fy])
    np.testing.assert_allclose(s.actuator_forces, [-fx, -fy], atol=1e-12)
    v = np.array([vx, vy])
    q_dot = m.jacobian([x, y]) @ v
    assert abs(s.actuator_forces @ q_dot + np.array([fx, fy]) @ v) <= 1e-9  # f_m q_dot + f_ext p_dot = 0


@ch7
@given(force, force)
def test_7_17_7_18_7_26_assist_tensions(mech, fx, fy):
    m = mech
    T = by_name(m, m.statics([0.05, -0.1], [fx, fy]).tensions)
    np.testing.assert_allclose([T["y_ps1"], T["y_ps2"]], [30 - fy / 4, 30 + fy / 4], atol=1e-12)
    np.testing.assert_allclose(T["x_ps4"] - T["x_ps3"], fx / 2, atol=1e-12)  # (7.40) at rest


@ch7
@given(coord, coord, force, force)
def test_7_24_7_27_7_28_static_equilibrium_of_every_body(mech, x, y, fx, fy):
    m = mech
    s = m.statics([x, y], [fx, fy])
    res = thesis_residuals(m, by_name(m, s.tensions), s.actuator_forces, np.zeros(2), np.array([fx, fy]))
    np.testing.assert_allclose(res, 0.0, atol=1e-10)
    np.testing.assert_allclose(loop_closure(m, s.tensions), 0.0, atol=1e-10)


@ch7
@given(st.floats(0.05, 2.0), st.floats(0.05, 2.0), st.floats(0.05, 2.0))
def test_7_30_C_is_the_inverse_of_B(l11, l12, l13):
    B, C = structure_matrix(l11, l12, l13), compliance_matrix(l11, l12, l13)
    np.testing.assert_allclose(C @ B, np.eye(3), atol=1e-9)
    np.testing.assert_allclose(C, np.linalg.inv(B), rtol=1e-9, atol=1e-12)


def test_7_30_drive_deformations_of_the_mechanism():
    m = example()
    k, f = 1e5, 10.0
    T = by_name(m, m.statics([0, 0], [0, f]).tensions)
    l11, l12, l13 = L_EX
    l1 = sum(L_EX)
    dl = np.array([(T["y_a2s4"] - 20) * l11, (T["y_c4s3"] - 20) * l12, (T["y_c3a2"] - 20) * l13]) / k
    printed = f / (2 * l1 * k) * np.array([l11 * (l12 + 2 * l13), l12 * (l13 - l11), -l13 * (2 * l11 + l12)])
    np.testing.assert_allclose(dl, printed, rtol=1e-12)
    np.testing.assert_allclose(dl, compliance_matrix(*L_EX) @ [0, f / (2 * k), f / (2 * k)], rtol=1e-12)
    np.testing.assert_allclose([T["y_a2s4"], T["y_c4s3"]], [T["y_s4c4"], T["y_s3c3"]])  # through the sliders


def test_7_31_members_disagree_and_corrected_is_the_first():
    l11, l12, l13 = L_EX
    k, k2, f = 1e5, 2e4, 10.0
    l1 = sum(L_EX)
    dl11, dl12, dl13 = f / (2 * l1 * k) * np.array([l11 * (l12 + 2 * l13), l12 * (l13 - l11), -l13 * (2 * l11 + l12)])
    dy1 = -f / (4 * k2)
    first = 0.5 * (dl11 - dl13) - 0.5 * dy1
    second = -0.5 * dl12 - 0.5 * dy1
    last = f / (4 * l1 * k) * l12 * (l11 + l13) + f / (8 * k2)
    np.testing.assert_allclose([first, second, last], [7.98214e-5, 6.125e-5, 7.125e-5], rtol=1e-5)
    assert axis_stiffness(*L_EX, k, k2) == pytest.approx(f / last, rel=1e-12)
    assert axis_stiffness(*L_EX, k, k2, model="corrected") == pytest.approx(f / first, rel=1e-12)


def test_7_32_stiffness_example_and_static_displacement():
    assert axis_stiffness(*L_EX, 1e5, 2e4) == pytest.approx(140350.88, abs=0.01)
    m = example()
    np.testing.assert_allclose(m.stiffness(), [140350.877193, 140350.877193], rtol=1e-9)
    f = np.array([[10.0, -20.0], [3.0, 4.0]])
    np.testing.assert_allclose(m.static_displacement(f), f / 140350.877193, rtol=1e-9)
    np.testing.assert_allclose(m.stiffness_matrix() @ m.static_displacement(f[0]), f[0])  # (7.14)


def test_7_33_7_34_tension_limits():
    m = example(assist_preload=30.0)  # 4 f_o2 = 120 N: the drive loop limits
    lim = m.force_limits()
    np.testing.assert_allclose(lim.drive[1], [-37.333333, 43.076923], rtol=1e-6)
    np.testing.assert_allclose(lim.drive[0], [-43.076923, 37.333333], rtol=1e-6)  # x mirrors y
    np.testing.assert_allclose(lim.assist, [[-120, 120], [-120, 120]])
    lo, hi = lim.drive[1]
    assert m.statics([0, 0], [0, hi * (1 - 1e-9)]).feasible and not m.statics([0, 0], [0, hi * (1 + 1e-6)]).feasible
    assert m.statics([0, 0], [0, lo * (1 - 1e-9)]).feasible and not m.statics([0, 0], [0, lo * (1 + 1e-6)]).feasible
    T = by_name(m, m.statics([0, 0], [0, hi]).tensions)
    assert T["y_c3a2"] == pytest.approx(0.0, abs=1e-9)  # C3A2 (l_13) slackens first at +f_ey
    T = by_name(m, m.statics([0, 0], [lim.drive[0][1], 0]).tensions)
    assert T["x_a1s2"] == pytest.approx(0.0, abs=1e-9)  # x: the A1 piece through S2 at +f_ex
    m2 = example(assist_preload=5.0)  # 4 f_o2 = 20 N < 37 N: the assist loop limits (7.33)
    np.testing.assert_allclose(m2.force_limits().tension, [[-20, 20], [-20, 20]])
    T = by_name(m2, m2.statics([0, 0], [0, 20.0]).tensions)
    assert T["y_ps1"] == pytest.approx(0.0, abs=1e-12)


def test_7_34_with_f_min_and_rating():
    m = example(assist_preload=30.0, max_tension=31.0)
    lim = m.force_limits(f_min=2.0)
    l11, l12, l13 = L_EX
    l1 = sum(L_EX)
    c1, c3 = (l12 + 2 * l13) / (2 * l1), -(2 * l11 + l12) / (2 * l1)  # f_y1, f_y3 per newton (7.30)
    np.testing.assert_allclose(lim.drive[1], [max(-18 / c1, 11 / c3), min(11 / c1, -18 / c3)])
    np.testing.assert_allclose(lim.assist[1], [-4 * (31 - 30), 4 * (31 - 30)])
    assert m.force_limits(f_min=2.0, f_max=math.inf).assist[1] == pytest.approx([-4 * 28, 4 * 28])
    with pytest.raises(InputError):
        m.force_limits(f_min=5.0, f_max=1.0)


@ch7
@given(st.floats(0.05, 1.0), st.floats(0.05, 1.0), st.floats(1e3, 1e6), st.floats(1e2, 1e6))
def test_7_35_7_36_when_l12_is_l11_plus_l13(l11, l13, k, k2):
    l12 = l11 + l13
    ky = axis_stiffness(l11, l12, l13, k, k2)
    assert ky == pytest.approx(8 * k2 * k / (l12 * k2 + k), rel=1e-12)  # (7.36)
    assert 1 / ky == pytest.approx((l12 / k + 1 / k2) / 8, rel=1e-12)  # (7.35), per newton


def test_7_35_symmetric_limits_balance_at_f_o1_twice_f_o2(mech):
    lim = mech.force_limits()  # shipped: l_11 = l_13, l_12 = l_11 + l_13, f_o1 = 60 = 2 f_o2
    np.testing.assert_allclose(lim.drive, [[-120, 120], [-120, 120]])  # -2 f_o1 < f_e < 2 f_o1
    np.testing.assert_allclose(lim.assist, lim.drive)


@ch7
@given(force, force)
def test_7_37_actuator_force_from_drive_tensions(ex, fx, fy):
    m = ex
    T = by_name(m, m.statics([0, 0], [fx, fy]).tensions)
    assert T["y_c3a2"] - T["y_a2s4"] == pytest.approx(-fy, abs=1e-9)  # f_y3 - f_y1 = -f_ey


def test_7_39_stiffness_with_equal_cables():
    assert axis_stiffness(0.25, 0.5, 0.25, 1e5, 1e5 / 0.5) == pytest.approx(8e5, rel=1e-12)
    m = load_mechanism("planar_decoupled")  # shipped: 8 EA/(l_12 + l_2) = 1.6e5/2.4
    np.testing.assert_allclose(m.stiffness(), 8 * 2e4 / (1.2 + 1.2), rtol=1e-12)


# ----------------------------------------------------------------------------- rigid dynamics
def test_7_60_mass_is_six_kilograms_for_unit_masses():
    m = unit_masses()
    assert m.rigid_mass == 6.0
    np.testing.assert_array_equal(m.mass_matrix(), 6.0 * np.eye(2))
    d = m.dynamics([0.1, 0.1], [0, 0], [1.0, -2.0], [0.5, 0.0])
    np.testing.assert_allclose(d.actuator_forces, [6.0 - 0.5, -12.0])  # M p_ddot = f_a + f_e
    res = thesis_residuals(m, by_name(m, d.tensions), d.actuator_forces, np.array([1.0, -2.0]), np.array([0.5, 0.0]))
    np.testing.assert_allclose(res, 0.0, atol=1e-12)


@ch7
@given(coord, coord, st.floats(-50, 50), st.floats(-50, 50), force, force)
def test_7_60_newton_residual_of_the_rigid_model(mech, x, y, ax, ay, fx, fy):
    m = mech
    a, f = np.array([ax, ay]), np.array([fx, fy])
    d = m.dynamics([x, y], [0.3, -0.2], a, f)
    np.testing.assert_allclose(d.actuator_forces, m.rigid_mass * a - f, atol=1e-10)  # (7.58)/(7.59)
    res = thesis_residuals(m, by_name(m, d.tensions), d.actuator_forces, a, f)
    np.testing.assert_allclose(res, 0.0, atol=1e-10)  # every body of (7.40)-(7.51)
    np.testing.assert_allclose(loop_closure(m, d.tensions), 0.0, atol=1e-9)


def test_7_60_batched_dynamics_flags_slack(mech):
    P = np.zeros((3, 2))
    A = np.array([[0, 0], [0, 100.0], [0, 1000.0]])
    d = mech.dynamics(P, 0.0 * P, A, f_min=1.0)
    assert d.tensions.shape == (3, 14) and list(d.feasible) == [True, True, False]
    assert mech.cable_names[int(np.argmax(d.slack[2]))].startswith("y_")


def test_rigid_tensions_are_the_stiff_limit_of_the_corrected_compliant_model():
    m = load_mechanism("planar_decoupled", cable_stiffness=1e9)
    w, Y = 30.0, 0.01
    for i, axis in enumerate("xy"):
        ax = m.compliant_axis(axis, "corrected")
        sol = ax.harmonic(w, Y)
        a = np.zeros(2)
        a[i] = -(w**2) * Y  # peak acceleration, when sin(wt) = 1
        rigid = m.dynamics([0, 0], [0, 0], a).tensions
        rigid = rigid[:7] if axis == "x" else rigid[7:]
        np.testing.assert_allclose(ax.preloads + sol.tension_phasors.real, rigid, rtol=1e-5)
        np.testing.assert_allclose(sol.tension_phasors.imag, 0.0, atol=1e-3)  # damping: in phase
        assert sol.force_phasor.real == pytest.approx(m.rigid_mass * a[i], rel=1e-5)
        assert np.abs(sol.tension_phasors.real).max() > 1.0  # the inertial loads are not negligible


# ----------------------------------------------------------------------------- vibration, capability
def test_natural_frequencies_position_held(mech):
    om = mech.natural_frequencies([[0, 0], [0.1, 0.2]])
    np.testing.assert_allclose(om.omega2, np.tile(mech.stiffness() / mech.rigid_mass, (2, 1)))
    m = example(drive_lengths_x=[0.3, 0.3, 0.7, 0.7, 0.8])  # a softer x axis comes first
    w2, modes = m.natural_frequencies([0, 0])
    np.testing.assert_allclose(w2, np.sort(m.stiffness() / m.rigid_mass))
    np.testing.assert_array_equal(modes, np.eye(2))
    assert m.natural_frequencies([0, 0], include_inertia=False).omega2[0] == pytest.approx(m.stiffness()[0] / 0.5)


def test_max_trajectory_frequency_against_closed_form(mech):
    A = 0.1
    mp, ms, mc = 0.5, 0.03, 0.01
    # y drive belt: offsets of (7.44)-(7.49) and the closure (7.20); assist: f_1p = f_o2 + m_p a/4.
    h = mp / 2
    o = np.cumsum([0, ms, mc + h, ms, mc + h])
    L = np.array([0.3, 0.3, 0.6, 0.6, 0.6])
    t = -(o @ L) / L.sum() + o  # tension per unit acceleration
    w_drive = math.sqrt((60 - 1) / (np.abs(t).max() * A))
    w_assist = math.sqrt((30 - 1) / (mp / 4 * A))
    expected = min(w_drive, w_assist)
    assert mech.max_trajectory_frequency([0, 1], A, f_min=1.0) == pytest.approx(expected, rel=1e-7)
    assert mech.max_trajectory_frequency([1, 0], A, f_min=1.0) == pytest.approx(expected, rel=1e-7)
    m = load_mechanism("planar_decoupled", drive_preload=190.0)
    assert m.max_trajectory_frequency([0, 1], A, f_min=1.0) == pytest.approx(w_assist, rel=1e-7)


def test_available_force_set_is_the_limit_box(mech):
    V = mech.available_force_set([0.1, 0.0], f_min=1.0)  # actuators: |f| <= 100 < 116
    np.testing.assert_allclose(np.sort(V, axis=0), [[-100, -100], [-100, -100], [100, 100], [100, 100]])
    assert mech.max_isotropic_force([0, 0], f_min=1.0) == pytest.approx(100.0)
    m = load_mechanism("planar_decoupled", max_actuator_force=500.0)
    assert m.max_isotropic_force([0.2, -0.2], f_min=1.0) == pytest.approx(4 * (30 - 1))  # (7.33)
    assert m.max_isotropic_force([0, 0], f_min=31.0) == 0.0  # the assist halves are slack at rest
    ex = example(assist_preload=30.0)
    r = ex.max_isotropic_force(np.zeros((4, 2)))
    np.testing.assert_allclose(r, 37.333333, rtol=1e-6)  # the nearer bound of (7.34)
    box = ex.force_limits().box
    assert ex.in_workspace([0, 0], [[box[0, 0], box[1, 0]], [box[0, 1], box[1, 1]]])
    assert not ex.in_workspace([0, 0], [0, 40.0])  # -37.3 < f_ey needed both ways


# ----------------------------------------------------------------------------- compliant model
@pytest.mark.parametrize("model", MODELS)
def test_7_81_undamped_real_solve_matches_the_harmonic_solution(model):
    ax = CompliantAxis(THESIS_FIGURES["7.6"], model)
    D, y_d = ax.thesis_undamped_system(THESIS_OMEGA, 0.7)
    sol = ax.harmonic(THESIS_OMEGA, 0.7)
    np.testing.assert_allclose(np.linalg.solve(D, y_d), sol.phasors.real, rtol=1e-12)
    np.testing.assert_allclose(sol.phasors.imag, 0.0, atol=1e-14)
    printed = (-sum(ax.params.k_drive[i] for i in (0, 4)) * sol.phasors[0] + ax.params.k_drive[0] * sol.phasors[1]
               + ax.params.k_drive[4] * sol.phasors[4] + ax.params.m_a * sol.phasors[0] * THESIS_OMEGA**2)
    assert sol.force_phasor == pytest.approx(-printed, rel=1e-12)  # (7.83) prints minus (7.78)'s force


@pytest.mark.parametrize("model", MODELS)
def test_7_84_damped_ten_equations_match_the_complex_solve(model):
    ax = CompliantAxis(THESIS_FIGURES["7.8"], model)
    A, u = ax.thesis_damped_system(THESIS_OMEGA, 1.0)
    v = np.linalg.solve(A, u)
    Z = ax.harmonic(THESIS_OMEGA).phasors[[0, 2, 4, 1, 3]]  # (a2, c4, c3, s4, s3)
    np.testing.assert_allclose(v[:5], Z.imag, atol=1e-12)  # y_o sin(phi)
    np.testing.assert_allclose(v[5:], Z.real, atol=1e-12)  # y_o cos(phi)
    assert np.any(np.abs(Z.imag) > 1e-4)  # damping does shift the phases


def test_7_73_to_7_77_equations_of_motion_as_printed():
    p = ChainParameters((1.0, 2.0, 3.0, 4.0, 5.0), 6.0, (0.1, 0.2, 0.3, 0.4, 0.5), 0.6, 1.5, 2.5, 3.5, 4.5)
    ax = CompliantAxis(p, "as_printed")
    rng = np.random.default_rng(3)
    z, zd = rng.normal(size=6), rng.normal(size=6)
    y, ya2, ys4, yc4, ys3, yc3 = z
    vy, va2, vs4, vc4, vs3, vc3 = zd
    k1, k2, k3, k4, k5 = p.k_drive
    c1, c2, c3, c4, c5 = p.c_drive
    K2, C2 = p.k_assist, p.c_assist
    printed = np.array([  # forces other than inertia in (7.73), (7.74), (7.75), (7.76), (7.77), order z
        4 * K2 * (yc4 + yc3 - y) + 4 * C2 * (vc4 + vc3 - vy),
        np.nan,
        (-k2 - k1) * ys4 + k2 * yc4 + k1 * ya2 + (-c2 - c1) * vs4 + c2 * vc4 + c1 * va2,
        (-k3 - k2 - 2 * K2) * yc4 + k3 * ys3 + k2 * ys4 - 2 * K2 * yc3 + 2 * K2 * y
        - (c3 + c2 + 2 * C2) * vc4 + c3 * vs3 + c2 * vs4 - 2 * C2 * vc3 + 2 * C2 * vy,
        (-k4 - k3) * ys3 + k4 * yc3 + k3 * yc4 + (-c4 - c3) * vs3 + c4 * vc3 + c3 * vc4,
        (-k5 - k4 - 2 * K2) * yc3 + k5 * ya2 + k4 * ys3 - 2 * K2 * yc4 + 2 * K2 * y
        - (c5 + c4 + 2 * C2) * vc3 + c5 * va2 + c4 * vs3 - 2 * C2 * vc4 + 2 * C2 * vy,
    ])
    model = -(ax.K @ z + ax.C @ zd)
    keep = [0, 2, 3, 4, 5]
    np.testing.assert_allclose(model[keep], printed[keep], rtol=1e-12)
    T = dict(zip(ax.cable_names, ax.tensions(z, zd)))  # (7.61)-(7.67), no preload here
    assert T["y_ps1"] == pytest.approx(K2 * (yc4 + yc3 - y) + C2 * (vc4 + vc3 - vy))
    assert T["y_s4c4"] == pytest.approx(k2 * (yc4 - ys4) + c2 * (vc4 - vs4))
    assert T["y_c3a2"] == pytest.approx(k5 * (ya2 - yc3) + c5 * (va2 - vc3))
    # (7.78): m_a y_a2'' = f_a2 + f_A2s4 - f_c3A2
    zdd = rng.normal(size=6)
    assert ax.actuator_force(z, zd, zdd) == pytest.approx(p.m_a * zdd[1] - T["y_a2s4"] + T["y_c3a2"])


def test_compliant_model_reciprocity():
    for model, symmetric in (("as_printed", False), ("corrected", True)):
        ax = CompliantAxis(THESIS_FIGURES["7.8"], model)
        assert np.allclose(ax.K, ax.K.T) is symmetric
        assert np.allclose(ax.C, ax.C.T) is symmetric
    ax = CompliantAxis(THESIS_FIGURES["7.6"], "as_printed")
    assert ax.K[0, 3] == -4 * 300 and ax.K[3, 0] == -2 * 300  # P sees 4 k_2 per y_c, C4 2 k_2 per y


@pytest.mark.parametrize("model,body,mass", [("as_printed", 0.5, 3.5), ("corrected", 1.0, 6.0)])
def test_rigid_limit_of_the_compliant_model(model, body, mass):
    """k -> infinity: corrected gives (7.6) and (7.60); as printed every body at y/2 and 3.5 kg."""
    for c in (0.0, 1.0):
        ax = CompliantAxis(ChainParameters.uniform(1e4, c=c).scaled(1e7, 1e7), model)
        sol = ax.harmonic(THESIS_OMEGA, 0.3)
        np.testing.assert_allclose(sol.phasors, body * 0.3, rtol=1e-6)
        assert sol.force_phasor == pytest.approx(-mass * THESIS_OMEGA**2 * 0.3, rel=1e-6)


@pytest.mark.parametrize("model,factor", [("as_printed", 2.0), ("corrected", 1.0)])
def test_static_limit_of_the_compliant_model_against_7_31(model, factor):
    m = example()
    ax = m.compliant_axis("y", model)
    assert ax.static_compliance() == pytest.approx(factor / m.stiffness("corrected")[1], rel=1e-12)
    assert ax.static_compliance() != pytest.approx(1 / m.stiffness("as_printed")[1], rel=1e-3)


@pytest.mark.parametrize("model", MODELS)
def test_harmonic_solution_against_time_integration_after_transients(model):
    params = ChainParameters.uniform(300.0, c=5.0)  # damping strong enough to settle in 30 s
    ax = CompliantAxis(params, model)
    w = THESIS_OMEGA
    t = np.linspace(29.0, 30.0, 101)
    sim = ax.simulate(w, 1.0, t_end=30.0, initial="rest", t_eval=np.concatenate([[0.0], t]))
    sol = ax.harmonic(w, 1.0)
    np.testing.assert_allclose(sim.end_effector[1:], sol.end_effector(t), atol=1e-6)
    np.testing.assert_allclose(sim.bodies[1:], sol.displacements(t), atol=1e-6)
    np.testing.assert_allclose(sim.actuator_force[1:], sol.actuator_force(t), atol=1e-3)
    np.testing.assert_allclose(sim.tensions[1:], sol.tensions(t), atol=1e-3)
    early = ax.simulate(w, 1.0, t_end=1.0, initial="rest", t_eval=[1.0])
    assert abs(early.end_effector[0] - sol.end_effector([1.0])[0]) > 1e-3  # the transient is real


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("figure", ["7.6", "7.8"])
def test_harmonic_solution_is_a_trajectory_of_the_time_integration(model, figure):
    ax = CompliantAxis(THESIS_FIGURES[figure], model)  # undamped: no transient ever decays
    t = np.linspace(0.0, 2.0, 81)
    sim = ax.simulate(THESIS_OMEGA, 1.0, t_end=2.0, initial="steady", t_eval=t)
    sol = ax.harmonic(THESIS_OMEGA, 1.0)
    np.testing.assert_allclose(sim.end_effector, np.sin(THESIS_OMEGA * t), atol=1e-7)
    np.testing.assert_allclose(sim.bodies, sol.displacements(t), atol=1e-7)
    np.testing.assert_allclose(sim.actuator_force, sol.actuator_force(t), atol=1e-4)


def test_harmonic_solution_is_vectorised_over_frequency():
    ax = CompliantAxis(THESIS_FIGURES["7.8"], "corrected")
    w = np.array([1.0, THESIS_OMEGA, 20.0])
    sol = ax.harmonic(w)
    assert sol.phasors.shape == (3, 5) and sol.force_phasor.shape == (3,) and sol.tension_phasors.shape == (3, 7)
    np.testing.assert_allclose(sol.phasors[1], ax.harmonic(THESIS_OMEGA).phasors)
    assert sol.displacements(np.zeros(4)).shape == (3, 4, 5) and sol.tensions([0.0]).shape == (3, 1, 7)


def test_x_axis_chain_mirrors_the_y_axis(mech):
    """Same bodies' motion; the tension increments change sign (x' = -x, module docstring)."""
    hx = mech.compliant_axis("x", "corrected").harmonic(40.0, 0.01)
    hy = mech.compliant_axis("y", "corrected").harmonic(40.0, 0.01)
    np.testing.assert_allclose(hx.phasors, hy.phasors)
    np.testing.assert_allclose(hx.force_phasor, hy.force_phasor)
    tx, ty = dict(zip(hx.cable_names, hx.tension_phasors)), dict(zip(hy.cable_names, hy.tension_phasors))
    assert tx["x_ps4"] == pytest.approx(-ty["y_ps1"]) and tx["x_c1a1"] == pytest.approx(-ty["y_c3a2"])
    assert hx.cable_names == tuple(mech.cable_names[:7])


def test_chain_natural_frequencies(mech):
    ax = CompliantAxis(THESIS_FIGURES["7.6"], "corrected")
    w2 = ax.natural_frequencies()
    assert w2.shape == (5,) and np.all(w2 > 0) and np.all(np.diff(w2) > 0)
    lumped = mech.natural_frequencies([0, 0], model="corrected").omega2[0]
    exact = mech.compliant_axis("y", "corrected").natural_frequencies()[0]
    assert 0.5 * lumped < exact < 2.0 * lumped  # the lumped estimate is the right order only


# ----------------------------------------------------------------------------- bad input
def write(tmp_path, **changes):
    data = yaml.safe_load(SHIPPED_YAML.read_text())
    for dotted, value in changes.items():
        section, key = dotted.split(".")
        if value is None:
            del data[section][key]
        else:
            data[section][key] = value
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("changes,words", [
    ({"routing.drive_lengths_y": [0.3, 0.3, -0.6, 0.6, 0.6]}, ["routing.drive_lengths_y", "> 0"]),
    ({"routing.drive_lengths_x": [0.3, 0.3, 0.6]}, ["routing.drive_lengths_x", "5 items"]),
    ({"routing.assist_length_y": 0.9}, ["routing.assist_length_y", "4 s_y"]),
    ({"routing.cable_names": ["a"] * 14}, ["routing.cable_names", "distinct"]),
    ({"preloads.drive_preload": 0.5}, ["preloads.drive_preload", "min_tension"]),
    ({"preloads.assist_preload": 250.0}, ["preloads.assist_preload", "max_tension"]),
    ({"preloads.assist_preload": -1.0}, ["preloads.assist_preload", "> 0"]),
    ({"geometry.half_width": 0.0}, ["geometry.half_width"]),
    ({"masses.slider_mass": None}, ["masses.slider_mass", "missing"]),
    ({"masses.connector_mass": "heavy"}, ["masses.connector_mass", "number"]),
])
def test_config_errors_name_file_and_key(tmp_path, changes, words):
    path = write(tmp_path, **changes)
    with pytest.raises(ConfigError) as err:
        load_mechanism(path)
    for w in [str(path)] + words:
        assert w in str(err.value)


def test_cable_names_come_from_the_config(tmp_path):
    names = [f"c{i}" for i in range(14)]
    m = load_mechanism(write(tmp_path, **{"routing.cable_names": names}))
    assert m.cable_names == names
    assert load_mechanism(write(tmp_path, **{"routing.cable_names": None})).cable_names == DEFAULT_CABLE_NAMES


def test_bad_input_raises_project_errors(mech):
    with pytest.raises(WorkspaceError):
        mech.statics([0.3, 0.0])
    with pytest.raises(InputError):
        mech.inverse_kinematics([np.nan, 0.0])
    with pytest.raises(InputError):
        mech.dynamics([0, 0], [0, 0], [0, 0, 0])
    with pytest.raises(InputError):
        mech.stiffness("thesis")
    with pytest.raises(InputError):
        mech.compliant_axis("z")
    with pytest.raises(InputError):
        mech.static_displacement([[1.0, np.inf]])
    ax = mech.compliant_axis("y")
    with pytest.raises(InputError):
        ax.harmonic(-1.0)
    with pytest.raises(InputError):
        ax.simulate(1.0, t_end=0.0)
    with pytest.raises(InputError):
        ChainParameters.uniform(-1.0)
    with pytest.raises(InputError):
        ChainParameters((1.0,) * 4, 1.0)
    with pytest.raises(ConfigError):
        load_mechanism("planar_decoupled", preload=3.0)  # f_o of the spring families does not apply


def test_singular_frequency_is_a_solver_error():
    from scipy.optimize import brentq

    ax = CompliantAxis(ChainParameters.uniform(300.0), "corrected")
    det = lambda w: np.linalg.det(ax.thesis_undamped_system(w)[0])  # noqa: E731
    grid = np.linspace(0.1, 80.0, 800)
    vals = np.array([det(w) for w in grid])
    i = int(np.nonzero(np.sign(vals[1:]) != np.sign(vals[:-1]))[0][0])
    w = brentq(det, grid[i], grid[i + 1], xtol=1e-14)
    with pytest.raises(SolverError):
        ax.harmonic(w)
    ax.harmonic(w * 1.01)  # a little away from it the chain follows again
