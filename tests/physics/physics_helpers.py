"""Helpers of the physics tests (importable as ``physics_helpers``)."""
from __future__ import annotations

import numpy as np

SPRING_LOADED = ["planar_symmetric", "planar_nonsymmetric", "spatial_symmetric", "planar_simple_spool"]
ALL_MECHANISMS = SPRING_LOADED + ["planar_four_spool", "spatial_six_spool", "planar_three_loop", "planar_decoupled"]


def network_stiffness(sim, servo_kp: float | None = None, tensions=None, cable_stiffness=None) -> np.ndarray:
    """Stiffness at the end-effector of the simulated robot's cable network in its present state,
    from geometry alone (MuJoCo's site positions and Jacobians, not its dynamics):

        K = sum_j (EA/L)_j g_j g_j^T + sum_j T_j sum_segments (I - u u^T)/l   (over all joints)

    with g_j = dL_j/dq the gradient of cable j's length (the sum of its segments' unit vectors
    u mapped through the end points' Jacobians, the ``(EA/L) u u^T`` of a single span) and the
    second term the tensions turning with their segments (``(T/L)(I - u u^T)``), plus the servo
    stiffness ``servo_kp`` on each actuator joint (in series with the cables) and the spring
    stiffness on each carriage; every joint but the end-effector's is then eliminated (static
    condensation). ``tensions``/``cable_stiffness`` default to the simulated tensions and EA/L."""
    import mujoco

    m, d = sim.model, sim.data
    mujoco.mj_forward(m, d)
    nv = m.nv
    T = sim.tensions() if tensions is None else np.asarray(tensions, float)
    k = np.array([c.stiffness for c in sim.cables]) if cable_stiffness is None else np.asarray(cable_stiffness, float)
    K = np.zeros((nv, nv))
    jac = {}

    def site(s):
        if s not in jac:
            J = np.zeros((3, nv))
            mujoco.mj_jacSite(m, d, J, None, s)
            jac[s] = (d.site_xpos[s].copy(), J)
        return jac[s]

    for j, name in enumerate(sim.cable_names):
        t = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, f"cable_{name}")
        adr, num = m.tendon_adr[t], m.tendon_num[t]
        assert all(m.wrap_type[adr + i] == mujoco.mjtWrap.mjWRAP_SITE for i in range(num))
        sites = [int(m.wrap_objid[adr + i]) for i in range(num)]
        g = np.zeros(nv)
        for a, b in zip(sites[:-1], sites[1:]):
            (xa, Ja), (xb, Jb) = site(a), site(b)
            r = xb - xa
            length = np.linalg.norm(r)
            u = r / length
            dJ = Jb - Ja
            g += u @ dJ
            K += T[j] * dJ.T @ ((np.eye(3) - np.outer(u, u)) / length) @ dJ
        K += k[j] * np.outer(g, g)
    kp = sim.kp if servo_kp is None else servo_kp
    for a in sim.actuator_names:
        i = sim._v_act[sim.actuator_names.index(a)]
        K[i, i] += kp
    for i in sim._v_spring:
        K[i, i] += sim.mech.stiffness
    P = sim._v_ee
    R = np.setdiff1d(np.arange(nv), P)
    return K[np.ix_(P, P)] - K[np.ix_(P, R)] @ np.linalg.solve(K[np.ix_(R, R)], K[np.ix_(R, P)])


def simulated_stiffness(sim, p, force: float) -> np.ndarray:
    """Stiffness at the end-effector measured on the simulated robot at pose ``p``: the robot
    is reset there (servo set-points and feed-forward of the unloaded pose, left unchanged), a
    force of +-``force`` is applied along each axis in turn and the settled displacements give
    the compliance by central differences."""
    n = sim.dof
    C = np.zeros((n, n))
    for i in range(n):
        x = []
        for s in (1.0, -1.0):
            f = np.zeros(n)
            f[i] = s * force
            sim.apply_force(np.zeros(n))
            st0 = sim.reset(p)
            sim.apply_force(f)
            sim.settle(max_time=6.0, velocity=1e-7)
            x.append(sim.state().ee_position - st0.ee_position)
        C[:, i] = (x[0] - x[1]) / (2 * force)
    sim.apply_force(np.zeros(n))
    sim.reset()
    return np.linalg.inv(0.5 * (C + C.T))
