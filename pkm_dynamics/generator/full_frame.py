"""Projection of full-frame legs (robot-definition.md ``coupling_euler``; method.md "Beyond the
restriction"), symbolic like projection.py.

The last chain frame of such a leg is fixed to the platform, so its twist is the rigid-body
transfer of the platform's, t_B = [v + ω × r; ω] = G ṡ (r = R_P p_j, frame 0), and
q̇ = J_B⁺ t_B with J_B the 6 × n geometric Jacobian of that frame (all n chain joints). The
evaluator's IK passes J_B⁺ (input symbols ``Ki_rc``, read as ``B[6 r + c]``) as it passes B⁻¹ for
the other robots. Differentiating J_B q̇ = G ṡ gives q̈ = J_B⁺ (a_B − J̇_B q̇) with
a_B = [a + ω̇ × r + ω × (ω × r); ω̇]. Joints 1 .. m = coupling_joint-1 carry the leg's mass
(τ_j from the leg model of leg_model.py); the rows after them carry none, so the leg's share of
τ_s is Gᵀ K_mᵀ τ_j with K_m the first m rows of J_B⁺ (eq. 3.48 with J_s^{qj} = J_B⁺ G).
"""

from dataclasses import dataclass

import sympy as sp

from pkm_dynamics.generator.leg_model import mdh_transform

FRAME_ROWS = 6


@dataclass
class FrameKinematics:
    q: list                    # q1..qn (the leg model's q1..qm are the first m)
    qd: list
    jacobian: sp.Matrix        # 6 x n, frame A: linear velocity of B_i; angular velocity
    jacobian_dot_qd: sp.Matrix  # 6 x 1, frame A: J̇_B q̇


def frame_kinematics(rows, m):
    """J_B and J̇_B q̇ of the last frame of ``rows`` (all chain rows) at the point B_i = origin of
    frame m, in the leg base frame A."""
    n = len(rows)
    q = list(sp.symbols(f"q1:{n + 1}"))
    qd = list(sp.symbols(f"qd1:{n + 1}"))
    rot, pos = sp.eye(3), sp.zeros(3, 1)
    axes, origins = [], []
    for k in range(n):
        r, o = mdh_transform(rows[k], q[k])
        pos = pos + rot * o
        rot = rot * r
        axes.append(rot[:, 2])
        origins.append(pos)
    point = origins[m - 1]
    cols = []
    for k in range(n):
        z = axes[k]
        cols.append(sp.Matrix([z.cross(point - origins[k]), z]) if rows[k]["type"] == "R"
                    else sp.Matrix([z, sp.zeros(3, 1)]))
    jac = sp.Matrix.hstack(*cols)
    jqd = jac * sp.Matrix(qd)
    jdot_qd = sp.zeros(FRAME_ROWS, 1)
    for k in range(n):
        jdot_qd += jqd.diff(q[k]) * qd[k]
    return FrameKinematics(q, qd, jac, jdot_qd)


def frame_inverse_symbols(n):
    """J_B⁺ of one leg as input symbols ``Ki_rc`` (n × 6) and how generated code reads them."""
    m = sp.Matrix(n, FRAME_ROWS, [sp.Symbol(f"Ki_{r}_{c}") for r in range(n) for c in range(FRAME_ROWS)])
    return m, {m[r, c]: f"B[{r * FRAME_ROWS + c}]" for r in range(n) for c in range(FRAME_ROWS)}


class FullFrameLeg:
    """One full-frame leg staged into a block: r, the transfer G and J_B⁺."""

    def __init__(self, block, st, frame, lp, k_inv):
        self.block, self.st, self.frame, self.k = block, st, frame, k_inv
        self.r_a = sp.Matrix(3, 3, [lp(f"RA_{i}{j}") for i in range(3) for j in range(3)])
        self.r = block.let_matrix(st.rotation * sp.Matrix([lp("pK_x"), lp("pK_y"), lp("pK_z")]))

    def transfer(self, lin, ang):
        """G applied to a platform motion: [lin + ang × r; ang] (6 × 1, frame 0)."""
        return sp.Matrix([lin + ang.cross(self.r), ang])

    def rates(self, six):
        return self.block.let_matrix(self.k * self.block.let_matrix(six))

    def frame_jdot_qd(self, qd):
        """R_A J̇_B q̇ (frame 0) at the chain joint rates ``qd``."""
        jdq = self.block.let_matrix(self.frame.jacobian_dot_qd.xreplace(dict(zip(self.frame.qd, qd))))
        return sp.Matrix([self.r_a * jdq[:3, 0], self.r_a * jdq[3:, 0]])

    def wrench(self, tau, m):
        """Gᵀ K_mᵀ τ: the leg's share of the platform wrench for torques τ of joints 1..m."""
        f6 = self.block.let_matrix(self.k[:m, :].T * tau)
        force, moment = f6[:3, 0], f6[3:, 0]
        return self.st.reduce(list(force) + list(moment + self.r.cross(force)))

    def twist_row(self, joint):
        """Row ``joint`` (0-based) of J_s^{qj} = J_B⁺ G: u G with u the row of J_B⁺."""
        u = self.k[joint, :]
        lin, ang = sp.Matrix(u[:3]), sp.Matrix(u[3:])
        return self.st.reduce(list(lin) + list(self.r.cross(lin) + ang))


def _motion(block, st, leg, lf, m):
    """(q̇ of all chain joints, q̈ of joints 1..m, substitutions of the leg model's q̇, q̈)."""
    r = lf.r
    qd = lf.rates(lf.transfer(st.v, st.w))
    a_b = lf.transfer(st.a + st.w.cross(block.let_matrix(st.w.cross(r))), st.dw)
    qdd = lf.rates(a_b - lf.frame_jdot_qd(list(qd)))
    return qd, qdd, {**dict(zip(leg.qd, list(qd)[:m])), **dict(zip(leg.qdd, list(qdd)[:m]))}


def leg_wrench_block(block, st, leg, frame, lp, k_inv):
    """The leg's share of τ_s and the rates/accelerations of joints 1..m (as projection.leg_wrench_block)."""
    lf = FullFrameLeg(block, st, frame, lp, k_inv)
    m = len(leg.q)
    qd, qdd, subs = _motion(block, st, leg, lf, m)
    tau = block.let_matrix((leg.mass_matrix * sp.Matrix(leg.qdd) + leg.coriolis + leg.gravity).xreplace(subs))
    return lf.wrench(tau, m), list(qd)[:m], list(qdd)[:m]


def leg_jacobian_row_block(block, st, frame, lp, k_inv, active_joint):
    """Row of J_s^{qa} for this leg's active joint (1-based)."""
    return FullFrameLeg(block, st, frame, lp, k_inv).twist_row(active_joint - 1)


def leg_terms_block(block, st, leg, frame, lp, k_inv):
    """The leg's shares of M, c, g in quasi-coordinates: K_sᵀ M_j K_s, K_sᵀ(M_j q̈|s̈=0 + c_j), K_sᵀ g_j
    with K_s = (J_B⁺ G)[:m]."""
    lf = FullFrameLeg(block, st, frame, lp, k_inv)
    m, free = len(leg.q), st.free
    cols = []
    for k in free:
        unit = [0] * 6
        unit[k] = 1
        cols.append(lf.rates(lf.transfer(sp.Matrix(unit[:3]), sp.Matrix(unit[3:]))))
    k_full = sp.Matrix.hstack(*cols)
    qd = block.let_matrix(k_full * sp.Matrix([st.v, st.w]).extract(free, [0]))
    a_b0 = lf.transfer(block.let_matrix(st.w.cross(block.let_matrix(st.w.cross(lf.r)))), sp.zeros(3, 1))
    qdd0 = lf.rates(a_b0 - lf.frame_jdot_qd(list(qd)))
    subs = {**dict(zip(leg.qd, list(qd)[:m])), **dict(zip(leg.qdd, list(qdd0)[:m]))}
    kmat = k_full[:m, :]
    mj = block.let_matrix(leg.mass_matrix)
    mass = (kmat.T * block.let_matrix(mj * kmat)).applyfunc(block.let)
    cor = block.let_matrix(kmat.T * block.let_matrix(mj * sp.Matrix(list(qdd0)[:m]) + leg.coriolis.xreplace(subs)))
    grav = block.let_matrix(kmat.T * block.let_matrix(leg.gravity))
    return mass, list(cor), list(grav)


def leg_regressor_block(block, st, leg, frame, lp, k_inv, params):
    """The leg's columns of the regressor Y: Gᵀ K_mᵀ ∂τ_j/∂p for the link parameters."""
    lf = FullFrameLeg(block, st, frame, lp, k_inv)
    m = len(leg.q)
    _, _, subs = _motion(block, st, leg, lf, m)
    ycols = (leg.mass_matrix * sp.Matrix(leg.qdd) + leg.coriolis + leg.gravity).xreplace(subs).jacobian(params)
    columns = [lf.wrench(block.let_matrix(ycols[:, k]), m) for k in range(len(params))]
    return [[columns[k][i] for k in range(len(params))] for i in range(len(st.free))]
