"""One symbolic leg: kinematics of the coupling point and Lagrange dynamics of the serial chain.

All legs share the chain (symmetric PKM), so this is derived once, in the leg base frame A, with
generic joint symbols q1..qn, rates qd1..qdn and accelerations qdd1..qddn (Job 2018, §3.2.2, §3.3.2):

- coupling point x_K(q) = origin of MDH frame ``coupling_joint`` and its Jacobian J = ∂x_K/∂q,
- J̇ q̇ (time derivative of the *non-inverted* Jacobian, eq. 3.43),
- M(q) = Σ_k (J_vkᵀ m J_vk + J_ωkᵀ S(h) J_vk − J_vkᵀ S(h) J_ωk + J_ωkᵀ I_o J_ωk)  (eq. 3.19 with
  DynPar 2: first moment h = m·r_S and inertia about the body frame origin),
- c(q, q̇) from the Christoffel symbols of M (eq. 3.20), g(q) = ∂U/∂q (eq. 3.21).
"""

from dataclasses import dataclass

import sympy as sp

from pkm_dynamics.definition.parameters import body_names


@dataclass
class LegModel:
    q: list
    qd: list
    qdd: list
    g_leg: list                # gravity in the leg base frame (3 symbols)
    coupling_point: sp.Matrix  # 3x1, frame A
    jacobian: sp.Matrix        # 3xn, frame A
    jacobian_dot_qd: sp.Matrix  # 3x1, frame A
    mass_matrix: sp.Matrix     # nxn
    coriolis: sp.Matrix        # nx1
    gravity: sp.Matrix         # nx1
    jacobian_det: object = None  # simplified det J (square leg Jacobians)


def mdh_transform(row, q):
    """Rotation and origin of frame j in frame j-1 for one MDH row (q added to theta or r)."""
    gamma, b, alpha, d = row["gamma"], row["b"], row["alpha"], row["d"]
    theta = row["theta"] + (q if row["type"] == "R" else 0)
    r = row["r"] + (q if row["type"] == "P" else 0)

    def rz(a):
        return sp.Matrix([[sp.cos(a), -sp.sin(a), 0], [sp.sin(a), sp.cos(a), 0], [0, 0, 1]])

    def rx(a):
        return sp.Matrix([[1, 0, 0], [0, sp.cos(a), -sp.sin(a)], [0, sp.sin(a), sp.cos(a)]])

    ez = sp.Matrix([0, 0, 1])
    r_gb = rz(gamma)
    r_gba = r_gb * rx(alpha)
    rot = r_gba * rz(theta)
    origin = r_gb * ez * b + r_gba * sp.Matrix([d, 0, 0]) + rot * ez * r
    return rot, origin


def skew(v):
    return sp.Matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def build_leg_model(rows, n, symbol):
    """``rows``: MDH rows 1..coupling_joint as dicts of SymPy numbers/symbols plus 'type'.

    ``symbol(name)`` returns the SymPy symbol of a run-time parameter (DynPar 2 names).
    """
    q = list(sp.symbols(f"q1:{n + 1}"))
    qd = list(sp.symbols(f"qd1:{n + 1}"))
    qdd = list(sp.symbols(f"qdd1:{n + 1}"))
    g_leg = [symbol("gA_x"), symbol("gA_y"), symbol("gA_z")]
    g_vec = sp.Matrix(g_leg)
    ez = sp.Matrix([0, 0, 1])

    rot0, pos0 = sp.eye(3), sp.zeros(3, 1)        # frame k in A
    w, v = sp.zeros(3, 1), sp.zeros(3, 1)         # body velocities in frame k
    mass_matrix = sp.zeros(n, n)
    potential = sp.Integer(0)
    for k in range(1, n + 1):
        row = rows[k - 1]
        rot, origin = mdh_transform(row, q[k - 1])
        revolute = row["type"] == "R"
        v = rot.T * (v + w.cross(origin)) + (0 if revolute else qd[k - 1]) * ez
        w = rot.T * w + (qd[k - 1] if revolute else 0) * ez
        pos0 = pos0 + rot0 * origin
        rot0 = rot0 * rot
        m, mx, my, mz, ixx, iyy, izz, ixy, ixz, iyz = (symbol(nm) for nm in body_names(k))
        h = sp.Matrix([mx, my, mz])
        inertia = sp.Matrix([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        jv = v.jacobian(qd)
        jw = w.jacobian(qd)
        sh = skew(h)
        mass_matrix += m * jv.T * jv + jw.T * sh * jv - jv.T * sh * jw + jw.T * inertia * jw
        potential -= m * (g_vec.T * pos0)[0] + (g_vec.T * rot0 * h)[0]

    rot_c, origin_c = mdh_transform(rows[n], 0)
    coupling_point = pos0 + rot0 * origin_c
    jacobian = coupling_point.jacobian(q)
    jqd = jacobian * sp.Matrix(qd)
    jacobian_dot_qd = sp.zeros(3, 1)
    for k in range(n):
        jacobian_dot_qd += jqd.diff(q[k]) * qd[k]

    dm = [mass_matrix.diff(q[k]) for k in range(n)]
    coriolis = sp.zeros(n, 1)
    for i in range(n):
        coriolis[i] = sum((dm[kk][i, j] - sp.Rational(1, 2) * dm[i][j, kk]) * qd[j] * qd[kk]
                          for j in range(n) for kk in range(n))
    gravity = sp.Matrix([potential.diff(q[i]) for i in range(n)])
    model = LegModel(q, qd, qdd, g_leg, coupling_point, jacobian, jacobian_dot_qd, mass_matrix, coriolis, gravity)
    if jacobian.rows == jacobian.cols:
        # det J of the generic leg simplifies a lot (planar R-R: l1·l2·sin q3); the leg functions
        # use it instead of the expanded determinant of the staged entries
        model.jacobian_det = sp.factor(sp.trigsimp(jacobian.det(method="berkowitz")))
    return model
