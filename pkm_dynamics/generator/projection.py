"""Platform dynamics in quasi-coordinates and the projection of the legs (Job 2018, §3.3.2).

Per leg j (right-to-left, generation-notes.md): r = R_P p_j, coupling point velocity and
acceleration v_K = v + ω×r, a_K = a + ω̇×r + ω×(ω×r); with B = S_t R_A J (the free translational
rows of the leg Jacobian in frame 0, square by the method's restriction):
q̇ = B⁻¹ S_t v_K, q̈ = B⁻¹ S_t (a_K − R_A J̇ q̇)   (no derivative of an inverse, eq. 3.43),
τ_j = M_j q̈ + c_j + g_j, coupling force f = S_tᵀ B⁻ᵀ τ_j, and the leg's share of the platform
wrench is E ᵀ[f; r × f] = J_s^{qj ᵀ} τ_j (eq. 3.48). The active row of J_s^{qj} is
e_aᵀ B⁻¹ S_t [I, −S(r)] E = [u, r×u] E with u = e_aᵀ B⁻¹ S_t (eq. 3.45/3.46).
"""

import sympy as sp

from pkm_dynamics.generator.leg_model import skew

STATE_NAMES = ([f"r{i}{j}" for i in range(3) for j in range(3)]
               + ["vx", "vy", "vz", "wx", "wy", "wz", "ax", "ay", "az", "dwx", "dwy", "dwz"])
TWIST_AXES = ("x", "y", "z", "rx", "ry", "rz")


class State:
    """Symbols of one platform state (X vector), with the reduced-DOF structural zeros."""

    def __init__(self, platform_dof):
        syms = {n: sp.Symbol(n) for n in STATE_NAMES}
        free = set(platform_dof)
        rot_free = {"rx", "ry", "rz"} & free
        r = sp.Matrix(3, 3, [syms[f"r{i}{j}"] for i in range(3) for j in range(3)])
        if not rot_free:
            r = sp.eye(3)
        elif rot_free == {"rz"}:
            r = sp.Matrix([[r[0, 0], r[0, 1], 0], [r[1, 0], r[1, 1], 0], [0, 0, 1]])
        self.rotation = r

        def vec(prefix, kinds):
            return sp.Matrix([syms[prefix + a] if k in free else 0 for a, k in zip("xyz", kinds)])

        self.v = vec("v", ("x", "y", "z"))
        self.w = vec("w", ("rx", "ry", "rz"))
        self.a = vec("a", ("x", "y", "z"))
        self.dw = vec("dw", ("rx", "ry", "rz"))
        self.free = [TWIST_AXES.index(c) for c in platform_dof]
        self.translational = [i for i in self.free if i < 3]
        self.loads = {syms[n]: f"X[{i}]" for i, n in enumerate(STATE_NAMES)}

    def reduce(self, six):
        """E ᵀ · (6-vector): the free rows in the order x, y, z, rx, ry, rz."""
        return [six[i] for i in self.free]


def platform_body(p):
    """First moment h, inertia about the origin (frame P) and gravity (frame 0) symbols."""
    h = sp.Matrix([p("mxP"), p("myP"), p("mzP")])
    inertia = sp.Matrix([[p("IxxP"), p("IxyP"), p("IxzP")], [p("IxyP"), p("IyyP"), p("IyzP")],
                         [p("IxzP"), p("IyzP"), p("IzzP")]])
    return h, inertia, sp.Matrix([p("g_x"), p("g_y"), p("g_z")])


def _platform_motion(block, st, grav):
    """ω, ω̇ and the acceleration of the origin minus gravity, in frame P (staged)."""
    rt = st.rotation.T
    return block.let_matrix(rt * st.w), block.let_matrix(rt * st.dw), block.let_matrix(rt * (st.a - grav))


def platform_wrench_block(block, st, p):
    """Newton–Euler of the platform about its origin, in frame P then rotated to frame 0."""
    h, inertia, grav = platform_body(p)
    w, dw, a = _platform_motion(block, st, grav)
    force = p("mP") * a + dw.cross(h) + w.cross(block.let_matrix(w.cross(h)))
    moment = inertia * dw + w.cross(block.let_matrix(inertia * w)) + h.cross(a)
    force = block.let_matrix(st.rotation * block.let_matrix(force))
    moment = block.let_matrix(st.rotation * block.let_matrix(moment))
    return st.reduce(list(force) + list(moment))


def platform_terms_block(block, st, p):
    """M_P, c_P, g_P of the platform in quasi-coordinates (frame 0), reduced to the free rows."""
    r = st.rotation
    h_p, i_p, grav = platform_body(p)
    h0 = block.let_matrix(r * h_p)
    i0 = block.let_matrix(r * block.let_matrix(i_p * r.T))
    m6 = sp.zeros(6, 6)
    m6[:3, :3] = p("mP") * sp.eye(3)
    m6[:3, 3:] = -skew(h0)
    m6[3:, :3] = skew(h0)
    m6[3:, 3:] = i0
    c6 = list(st.w.cross(st.w.cross(h0))) + list(st.w.cross(block.let_matrix(i0 * st.w)))
    g6 = list(-p("mP") * grav) + list(-h0.cross(grav))
    mass = [[m6[i, j] for j in st.free] for i in st.free]
    return mass, st.reduce(c6), st.reduce(g6)


def _inverse(block, m, det_simplified=None):
    """Explicit inverse of a 2x2 or 3x3 matrix through staged entries and one staged 1/det.

    Entries whose cofactor equals ±det or 0 (structural, e.g. a prismatic joint's column of the
    leg Jacobian) become ±1 or 0 instead of a product with 1/det.
    """
    m = block.let_matrix(m)
    adj = m.adjugate()
    det = sp.expand(m.det(method="berkowitz"))
    inv_det = block.let(1 / (det if det_simplified is None else det_simplified))

    def entry(a):
        a = sp.expand(a)
        if a == 0:
            return sp.Integer(0)
        if sp.expand(a - det) == 0:
            return sp.Integer(1)
        if sp.expand(a + det) == 0:
            return sp.Integer(-1)
        return block.let(a * inv_det)

    return adj.applyfunc(entry)


def leg_inverse_symbols(n):
    """B⁻¹ of one leg as input symbols ``Bi_rc`` (n×n) and how generated code reads them (``B[k]``,
    row-major): the evaluator passes the numeric inverse its IK formed for the condition check."""
    m = sp.Matrix(n, n, [sp.Symbol(f"Bi_{r}{c}") for r in range(n) for c in range(n)])
    return m, {m[r, c]: f"B[{r * n + c}]" for r in range(n) for c in range(n)}


class LegFrame:
    """Leg kinematics staged into a block, for one leg at given q.

    B = S_t R_A J maps leg joint rates to the free translational rows of the coupling point
    velocity in frame 0. ``b_inv`` given (input symbols, :func:`leg_inverse_symbols`): B⁻¹ comes
    from the IK, nothing is inverted here (the evaluator's hot path: one leg inverse per call).
    Otherwise it is formed symbolically; with three translational DOF the work is then done in
    the leg base frame A (only J⁻¹ is formed, vectors are rotated), cheaper than B⁻¹ = J⁻¹ R_Aᵀ.
    """

    def __init__(self, block, st, leg, lp, b_inv=None):
        self.st, self.leg, self.block = st, leg, block
        self.r_a = sp.Matrix(3, 3, [lp(f"RA_{i}{j}") for i in range(3) for j in range(3)])
        self.r = block.let_matrix(st.rotation * sp.Matrix([lp("pK_x"), lp("pK_y"), lp("pK_z")]))
        self.rows = st.translational
        self.in_leg_frame = b_inv is None and len(self.rows) == 3
        if b_inv is not None:
            self.b_inv = b_inv
            return
        jac = block.let_matrix(leg.jacobian)
        if self.in_leg_frame:
            self.j_inv = _inverse(block, jac, leg.jacobian_det)
        else:
            self.b_inv = _inverse(block, (self.r_a * jac).extract(self.rows, list(range(jac.cols))))

    def select(self, vec3):
        return sp.Matrix([vec3[i] for i in self.rows])

    def expand(self, vec_t):
        """S_tᵀ: free translational rows back to a 3-vector in frame 0."""
        out = sp.zeros(3, 1)
        for k, i in enumerate(self.rows):
            out[i] = vec_t[k]
        return out

    def joint_rates(self, vec0, jdot_qd=None):
        """B⁻¹ S_t (vec0 − R_A J̇q̇): leg joint rates (or accelerations) for a frame-0 vector."""
        b = self.block
        if self.in_leg_frame:
            va = self.r_a.T * vec0
            if jdot_qd is not None:
                va = va - jdot_qd
            return b.let_matrix(self.j_inv * b.let_matrix(va))
        if jdot_qd is not None:
            vec0 = vec0 - self.r_a * jdot_qd
        return b.let_matrix(self.b_inv * b.let_matrix(self.select(vec0)))

    def coupling_force(self, tau):
        """f = S_tᵀ B⁻ᵀ τ: the force in frame 0 at the coupling point that is worth τ."""
        b = self.block
        if self.in_leg_frame:
            return b.let_matrix(self.r_a * b.let_matrix(self.j_inv.T * tau))
        return b.let_matrix(self.expand(self.b_inv.T * tau))

    def active_row(self, active_joint):
        """u with e_aᵀ B⁻¹ S_t x = u·x: the active joint's row as a frame-0 3-vector."""
        if self.in_leg_frame:
            return self.block.let_matrix(self.r_a * self.j_inv[active_joint - 1, :].T)
        return self.expand(self.b_inv[active_joint - 1, :].T)

    def twist_row(self, u3):
        """[u, r × u] E: a 1×n row of J_s^{qj} for a frame-0 row vector u (as a 3-vector)."""
        return self.st.reduce(list(u3) + list(self.r.cross(u3)))


def _rates_and_accelerations(block, st, leg, lf):
    r = lf.r
    v_k = st.v + st.w.cross(r)
    a_k = st.a + st.dw.cross(r) + st.w.cross(block.let_matrix(st.w.cross(r)))
    qd = lf.joint_rates(v_k)
    subs_qd = dict(zip(leg.qd, qd))
    jdot_qd = block.let_matrix(leg.jacobian_dot_qd.xreplace(subs_qd))
    qdd = lf.joint_rates(a_k, jdot_qd)
    return qd, qdd, {**subs_qd, **dict(zip(leg.qdd, qdd))}


def leg_wrench_block(block, st, leg, lp, b_inv=None):
    """The leg's share of τ_s and its joint rates/accelerations, for the leg joints q (and B⁻¹)."""
    lf = LegFrame(block, st, leg, lp, b_inv)
    qd, qdd, subs = _rates_and_accelerations(block, st, leg, lf)
    tau = block.let_matrix((leg.mass_matrix * sp.Matrix(leg.qdd) + leg.coriolis + leg.gravity).xreplace(subs))
    return lf.twist_row(lf.coupling_force(tau)), list(qd), list(qdd)


def leg_jacobian_row_block(block, st, leg, lp, active_joint, b_inv=None):
    """Row of the inverse Jacobian J_s^{qa} for this leg's active joint (1-based); with B⁻¹ given
    it is that row, rotated into the twist: no leg joint enters."""
    lf = LegFrame(block, st, leg, lp, b_inv)
    return lf.twist_row(lf.active_row(active_joint))


def leg_terms_block(block, st, leg, lp):
    """The leg's shares of M, c, g in quasi-coordinates: Kᵀ M_j K, Kᵀ(M_j q̈|s̈=0 + c_j), Kᵀ g_j."""
    lf = LegFrame(block, st, leg, lp)
    n = len(st.free)
    # K = B⁻¹ S_t [I, −S(r)] E: column k is the leg joint rate for a unit quasi-velocity k
    cols = []
    for k in range(n):
        unit = [0] * 6
        unit[st.free[k]] = 1
        v_k = sp.Matrix(unit[:3]) + sp.Matrix(unit[3:]).cross(lf.r)
        cols.append(lf.joint_rates(v_k))
    kmat = sp.Matrix.hstack(*cols)
    qd = block.let_matrix(kmat * sp.Matrix([st.v, st.w]).extract(st.free, [0]))
    subs_qd = dict(zip(leg.qd, qd))
    jdot_qd = block.let_matrix(leg.jacobian_dot_qd.xreplace(subs_qd))
    centripetal = st.w.cross(block.let_matrix(st.w.cross(lf.r)))
    qdd0 = lf.joint_rates(centripetal, jdot_qd)
    q_subs = {**subs_qd, **dict(zip(leg.qdd, qdd0))}
    mj = block.let_matrix(leg.mass_matrix)
    mk = block.let_matrix(mj * kmat)
    mass = (kmat.T * mk).applyfunc(block.let)
    cor = block.let_matrix(kmat.T * block.let_matrix(
        mj * qdd0 + leg.coriolis.xreplace(q_subs)))
    grav = block.let_matrix(kmat.T * block.let_matrix(leg.gravity))
    return mass, list(cor), list(grav)


def leg_regressor_block(block, st, leg, lp, params):
    """The leg's columns of the regressor Y (τ_s = Y p): J_s^{qj ᵀ} ∂τ_j/∂p for the link parameters.

    τ_j is linear in the DynPar 2 link parameters, so the columns are its coefficients; the
    rates and accelerations (parameter-free) stay staged, the parameter-linear part does not.
    """
    lf = LegFrame(block, st, leg, lp)
    _, _, subs = _rates_and_accelerations(block, st, leg, lf)
    tau = (leg.mass_matrix * sp.Matrix(leg.qdd) + leg.coriolis + leg.gravity).xreplace(subs)
    ycols = tau.jacobian(params)
    columns = []
    for k in range(len(params)):
        columns.append(lf.twist_row(lf.coupling_force(block.let_matrix(ycols[:, k]))))
    return [[columns[k][i] for k in range(len(params))] for i in range(len(st.free))]


def platform_regressor_block(block, st, p, params):
    """The platform's columns of Y: coefficients of the Newton–Euler wrench in its 10 parameters."""
    h, inertia, grav = platform_body(p)
    w, dw, a = _platform_motion(block, st, grav)
    force = p("mP") * a + dw.cross(h) + w.cross(w.cross(h))
    moment = inertia * dw + w.cross(inertia * w) + h.cross(a)
    six = sp.Matrix([force, moment]).jacobian(params)
    columns = []
    for k in range(len(params)):
        f = block.let_matrix(st.rotation * six[:3, k])
        m = block.let_matrix(st.rotation * six[3:, k])
        columns.append(st.reduce(list(f) + list(m)))
    return [[columns[k][i] for k in range(len(params))] for i in range(len(st.free))]
