"""ParaDyn-style projection through the implicit constraints (Job 2018, §3.2, eq. 3.12–3.36).

Minimal coordinates z = (free components of r_P, free Euler angles φ): for 3T3R robots the three
angles of the convention (R = R_a1(φ1) R_a2(φ2) R_a3(φ3), moving axes), for rz-only robots the one
angle of R = Rz(φ), none for 3T0R. Velocities are ż (Euler-angle rates, never ω).

Per leg j, with the coupling point reached along both ways (Job 2018, §2.1):
    h_j(z, q_j) = S_t [ r_P + R(φ) p_j − r_Aj − R_Aj x_K(q_j) ] = 0
(S_t: the free translational rows; B square by the method's restriction), so
    A = ∂h/∂z = [I, S_t ∂(R p_j)/∂φ],   B = ∂h/∂q = −S_t R_A J(q),   J_z^{qj} = −B⁻¹A,
    q̇_j = −B⁻¹A ż,   q̈_j = −B⁻¹(A z̈ + Ȧ ż + Ḃ q̇_j)   (the second time derivative of h),
where A ż = ż_t + S_t Ṙ p_j and A z̈ + Ȧ ż = z̈_t + S_t R̈ p_j, with Ṙ = Σ ∂R/∂φ_k φ̇_k and R̈ its
time derivative (symbolic differentiation of R(φ), staged once for all legs), and
Ḃ q̇ = −S_t R_A Σ_k ∂(J q̇)/∂q_k q̇_k (no derivative of an inverse).
Leg dynamics τ_j = M_j q̈_j + c_j + g_j (the leg Lagrange model shared by all methods, §3.2.2).
Platform: Newton–Euler with ω = T(φ) φ̇ and ω̇ = T φ̈ + Ṫ φ̇ (Ṫφ̇ by differentiating T φ̇ w.r.t. φ;
in frame P with T_b = Rᵀ T for three angles, in frame 0 for rz only), transformed to z:
τ_P,z = Hᵀ [F; M], H = diag(I, T) reduced to the free rows.
Projection (3.26): τ_z = τ_P,z + Σ_j J_z^{qjᵀ} τ_j, evaluated right to left as Aᵀ (K⁻ᵀ τ_j) with
K = −B; the rotational rows Σ_j (∂R/∂φ_k p_j)ᵀ u_j are contracted once from Σ_j u_j p_jᵀ.
J_z^{qa}: row e_aᵀ J_z^{qj} of every leg (3.32/3.33). τ_a = (J_z^{qa})⁻ᵀ τ_z at run time.

Generated functions (X = (z, ż, z̈), Q the leg joints, P the main model's parameter vector):
``tau`` → τ_z (n), ``jacobian`` → J_z^{qa} (n×n, row-major), and with ``terms=True``
``dynamics_terms`` → M_z (n×n, row-major), c_z, g_z with τ_z = M_z z̈ + c_z + g_z (3.25–3.29; z̈ in
X is not used).

Full-frame legs (robot-definition.md ``coupling_euler``: the last chain frame n is fixed to the
platform, joints 1..m = coupling_joint−1 carry mass, the coupling rows after them none). The
closure of leg j then has six rows, the coupling point and the frame's orientation,
    h_j(z, q_j) = [r_P + R(φ) p_j − r_Aj − R_Aj x_B(q_j);  R(φ) R_Cj = R_Aj R_0n(q_j)] = 0,
and ParaDyn's elimination is done on all six. Their velocity form is A_j ż = C_j q̇_j with
    A_j ż = [ż_t + Ṙ p_j;  T(φ) φ̇],     C_j = −∂h_j/∂q_j = [R_A ∂x_B/∂q, 0;  R_A J_ω(q)]  (6 × n),
ż_t the free translations placed in their rows, x_B depending on joints 1..m only, and
ω_n = J_ω q̇ the angular velocity of R_0n from differentiating the chain's rotation
(:class:`FrameRotation`); R_Cj is constant and drops out. C_j has full column rank n and, on the
platform's DOF manifold, A_j ż lies in its range, so with C_j⁺ any left inverse (the
Moore–Penrose one, computed at run time from the generated ``leg_frames``)
    q̇_j = C_j⁺ A_j ż =: J_z^{qj} ż,     q̈_j = C_j⁺ (A_j z̈ + Ȧ_j ż − Ċ_j q̇_j)
(the second time derivative of h_j: R̈ p_j and T φ̈ + Ṫ φ̇ on the left, Ċ q̇ from the symbolic
time derivatives of ∂x_B/∂q q̇ and J_ω q̇). The six Lagrange multipliers λ_j of the closure enter
the leg as −C_jᵀ λ_j and the platform as A_jᵀ λ_j; the orthogonal complement of the constraint
Jacobian, ẏ = (ż, J_z^{q1} ż, ...), eliminates them and gives
    τ_z = τ_P,z + Σ_j A_jᵀ C_j⁺ᵀ τ̃_j,     τ̃_j = [τ_j; 0]   (no torque on the massless coupling rows).
The part of λ_j that no joint feels, ker C_jᵀ (the leg's structural constraint wrench, e.g. the
couple that keeps a 4-RUU platform level), does no work on ż (A_jᵀ ker C_jᵀ = 0 on the
manifold), which is why the choice of left inverse does not matter. J_z^{qa}: row e_aᵀ C_j⁺ A_j
of every leg. M_z, c_z, g_z as above with J_z^{qj} = (C_j⁺ A_j)[:m].
The generated ``leg_frames(sin, cos, sqrt, X, Q, P)`` returns C_j of every leg (row-major, legs
concatenated; Q holds all n chain joints), and ``tau``, ``jacobian`` and ``dynamics_terms`` take a
seventh argument K, each leg's C_j⁺ (n × 6, row-major).

3T2R platforms (full-frame legs, the rotation about the tool axis fixed by the legs): z holds
all three angles of a convention whose last axis is z, so φ3 is the rotation about the tool axis,
and the code above is generated for the six coordinates; ``closure_terms`` returns per leg A_j
(6 × 6, row-major) and A_j z̈ + Ȧ_j ż − Ċ_j q̇_j at z̈ = 0 (6), from which methods/dependent.py
solves the dependent φ̇3, φ̈3 and reduces τ_z, J_z^{qa} (and M_z, c_z, g_z) to the five free
coordinates (T = ∂ż/∂ż_f: τ_f = Tᵀ τ_z, M_f = Tᵀ M_z T).

Asymmetric PKMs: the leg model, ∂x_K/∂q, J̇q̇ and the simplified inverse are derived once per leg
structure (:class:`_GenericLeg`), and each leg substitutes its joints and its own chain and link
symbols (``LegSymbols.own``); the elimination above is the same for every leg.
"""

import sympy as sp

from pkm_dynamics.generator.codegen import Block
from pkm_dynamics.generator.leg_model import build_leg_model, mdh_transform
from pkm_dynamics.generator.methods.algebra import embed, inverse, simplified_inverse, staged_inverse


def _axis(c):
    return sp.Matrix([1 if c == a else 0 for a in "xyz"])


def _rot(c, a):
    ca, sa = sp.cos(a), sp.sin(a)
    return {"x": sp.Matrix([[1, 0, 0], [0, ca, -sa], [0, sa, ca]]),
            "y": sp.Matrix([[ca, 0, sa], [0, 1, 0], [-sa, 0, ca]]),
            "z": sp.Matrix([[ca, -sa, 0], [sa, ca, 0], [0, 0, 1]])}[c]


def parametrisation(rot_free, euler, phi):
    """R(φ) and T(φ) (ω = T φ̇ in frame 0) for the free rotations; unstaged expressions."""
    if not rot_free:
        return sp.eye(3), sp.zeros(3, 0)
    if rot_free == [2]:
        return _rot("z", phi[0]), _axis("z")
    r1 = _rot(euler[0], phi[0])
    r12 = r1 * _rot(euler[1], phi[1])
    rot = r12 * _rot(euler[2], phi[2])
    t = sp.Matrix.hstack(_axis(euler[0]), r1 * _axis(euler[1]), r12 * _axis(euler[2]))
    return rot, t


def _time_derivative(expr, coords, rates):
    """d/dt of an expression of ``coords`` (one time derivative along ``rates``)."""
    out = sp.zeros(*expr.shape)
    for c, r in zip(coords, rates):
        out += expr.diff(c) * r
    return out


# Code-shape choices (all give the same τ_z and J; weighted ops of the 6UPS with the shared codegen
# of 2026-12-13, re-measure when codegen changes):
# - simplified generic leg-Jacobian inverse: smaller J (1144 -> 994) but larger τ (4129 -> 4333:
#   the raw adjugate shares subexpressions with J̇q̇ and M_j), so in J only;
# - Σ_j u_j p_jᵀ accumulated before contracting with ∂R/∂φ_k: never larger (5118 -> 4920 before
#   the codegen's factor_terms);
# - platform Newton–Euler in frame P for three rotations (4217 -> 4129), in frame 0 for rz only
#   (3RRR 865 -> 857).
OPTIONS = {"simplify_inverse": ("jacobian",), "accumulate_moments": True, "platform_frame": None}


def body_rate_matrix(rot_free, euler, phi):
    """T_b(φ) = R(φ)ᵀ T(φ): ω in frame P, ω_P = T_b φ̇ (columns (R_{k+1}..R_3)ᵀ e_ak)."""
    if not rot_free:
        return sp.zeros(3, 0)
    if rot_free == [2]:
        return _axis("z")
    r2, r3 = _rot(euler[1], phi[1]), _rot(euler[2], phi[2])
    return sp.Matrix.hstack((r2 * r3).T * _axis(euler[0]), r3.T * _axis(euler[1]), _axis(euler[2]))


class _GenericLeg:
    """What the method derives once per leg structure on its generic leg (joint symbols q1..qn, the
    structure's parameter symbols): the Lagrange leg model, the coupling-point Jacobian ∂x_K/∂q
    (frame A), J̇q̇, τ_j = M q̈ + c + g, the simplified inverse of ∂x_K/∂q (three translational DOF)
    and the frame rotation (full-frame legs). A leg evaluates them at its :meth:`substitution`."""

    def __init__(self, setup, structure, n_tr):
        leg = build_leg_model(structure.rows, setup.n_t, structure.symbol)
        self.leg = leg
        self.jac_generic = leg.coupling_point.jacobian(leg.q)                     # ∂x_K/∂q in frame A
        # Ḃq̇ = −S_t R_A (J̇q̇)
        self.jdot_qd_generic = _time_derivative(self.jac_generic * sp.Matrix(leg.qd), leg.q, leg.qd)
        self.dyn_generic = leg.mass_matrix * sp.Matrix(leg.qdd) + leg.coriolis + leg.gravity
        if n_tr == 3 and not setup.full_frame:
            self.adj, self.det = simplified_inverse(self.jac_generic)
        if setup.full_frame:
            self.frame = FrameRotation(structure.frame_rows)

    def substitution(self, ls):
        """The generic joints by leg ``ls``'s and the structure's own chain and link symbols by its."""
        return {**dict(zip(self.leg.q, ls.q)), **ls.own}


class _ConstraintKinematics:
    """What every block of the constraint method shares: the parametrisation R(φ) with its time
    derivatives, the generic leg of every leg structure, and K⁻¹ per leg."""

    def __init__(self, setup, euler):
        n, trans = setup.n, setup.trans
        self.setup, self.n, self.n_t, self.trans, self.n_tr = setup, n, setup.n_t, trans, len(trans)
        self.z = [sp.Symbol(f"z{k}") for k in range(n)]
        self.zd = [sp.Symbol(f"zd{k}") for k in range(n)]
        self.zdd = [sp.Symbol(f"zdd{k}") for k in range(n)]
        setup.loads.update({s: f"X[{k + m * n}]" for m, group in enumerate((self.z, self.zd, self.zdd))
                            for k, s in enumerate(group)})
        self.phi, self.phid, self.phidd = self.z[self.n_tr:], self.zd[self.n_tr:], self.zdd[self.n_tr:]
        self.rot_raw, self.t_raw = parametrisation(setup.rot, euler, self.phi)
        self.tb_raw = body_rate_matrix(setup.rot, euler, self.phi)
        # ∂R/∂φ_k, and the first and second time derivatives of R(φ): d/dt h = A ż + B q̇ needs
        # A_rot ż_rot = S_t Ṙ p_j, and d²/dt² h needs A_rot z̈_rot + Ȧ_rot ż_rot = S_t R̈ p_j.
        self.d_rot_raw = [self.rot_raw.diff(f) for f in self.phi]
        rdot_raw = sp.zeros(3, 3)
        for dr, r in zip(self.d_rot_raw, self.phid):
            rdot_raw += dr * r
        rddot_raw = _time_derivative(rdot_raw, self.phi, self.phid)
        for dr, r in zip(self.d_rot_raw, self.phidd):
            rddot_raw += dr * r
        self.rdot_raw, self.rddot_raw = rdot_raw, rddot_raw
        self.generic_g = [sp.Symbol("gA_x"), sp.Symbol("gA_y"), sp.Symbol("gA_z")]
        self.generic = [_GenericLeg(setup, structure, self.n_tr) for structure in setup.structures]

    def of(self, ls):
        """The generic leg of leg ``ls``'s structure."""
        return self.generic[ls.group]

    def k_inverse(self, b, ls, qmap, simplified):
        """K⁻¹, K = −B = S_t R_A J (B⁻¹ = −K⁻¹)."""
        gl = self.of(ls)
        if self.n_tr == 3 and simplified:     # K⁻¹ = J⁻¹ R_Aᵀ, J⁻¹ the generic simplified one at this leg
            return b.let_matrix(staged_inverse(b, gl.adj, gl.det, qmap) * ls.rotation.T)
        jac = b.let_matrix(gl.jac_generic.xreplace(qmap))
        if self.n_tr == 3:                    # K⁻¹ = J⁻¹ R_Aᵀ: invert the leg Jacobian, R_A kept apart
            return b.let_matrix(inverse(b, jac) * ls.rotation.T)
        return inverse(b, (ls.rotation * jac).extract(self.trans, list(range(self.n_t))))

    def select(self, vec3):
        return vec3.extract(self.trans, [0])


def generate(setup, euler, terms=False):
    """Python source of ``tau`` and ``jacobian`` (and ``dynamics_terms`` with ``terms``)."""
    kin = _ConstraintKinematics(setup, euler)
    if setup.full_frame:
        return generate_full_frame(kin, terms)
    py_tau = setup.emit("tau", *_tau_block(kin))
    py_jac = setup.emit("jacobian", *_jacobian_block(kin))
    if not terms:
        return py_tau + "\n\n" + py_jac
    return py_tau + "\n\n" + py_jac + "\n\n" + setup.emit("dynamics_terms", *_terms_block(kin))


def _platform_tau(kin, b):
    """τ_P,z of the platform (Newton–Euler, in frame P for three angles, else frame 0)."""
    setup, phi, trans = kin.setup, kin.phi, kin.trans
    rot = b.let_matrix(kin.rot_raw)
    acc = sp.zeros(3, 1)
    for k, i in enumerate(trans):
        acc[i] = kin.zdd[k]
    m, h, inertia = setup.body("P")
    frame = OPTIONS["platform_frame"] or ("P" if len(phi) == 3 else "0")
    if frame == "P":
        # Newton–Euler in frame P: ω_P = T_b φ̇, ω̇_P = T_b φ̈ + Ṫ_b φ̇; τ_P,z = [(R F_P)_t; T_bᵀ M_P]
        rates = kin.tb_raw
        ag = b.let_matrix(rot.T * (acc - setup.gravity()))
        h_f, i_f = h, inertia
    else:
        # Newton–Euler in frame 0: ω = T φ̇, ω̇ = T φ̈ + Ṫ φ̇, h and I rotated; τ_P,z = [F_t; Tᵀ M]
        rates = kin.t_raw
        ag = acc - setup.gravity()
        h_f = b.let_matrix(rot * h)
        i_f = b.let_matrix(rot * b.let_matrix(inertia * rot.T))
    if phi:
        rd_raw = rates * sp.Matrix(kin.phid)
        w = b.let_matrix(rd_raw)
        dw = b.let_matrix(rates * sp.Matrix(kin.phidd) + _time_derivative(rd_raw, phi, kin.phid))
    else:
        w = dw = sp.zeros(3, 1)
    force = b.let_matrix(m * ag + dw.cross(h_f) + w.cross(b.let_matrix(w.cross(h_f))))
    moment = b.let_matrix(i_f * dw + w.cross(b.let_matrix(i_f * w)) + h_f.cross(ag))
    if frame == "P":
        force = b.let_matrix(rot * force)
    return list(kin.select(force)) + list(rates.T * moment)


def _tau_block(kin):
    """τ_z = τ_P,z + Σ_j J_z^{qjᵀ} τ_j (3.26), right to left: u_j = −B⁻ᵀ τ_j, then Aᵀ u_j."""
    b = Block("p")
    tau_z = _platform_tau(kin, b)
    n_tr, phi = kin.n_tr, kin.phi
    rdot = b.let_matrix(kin.rdot_raw)
    rddot = b.let_matrix(kin.rddot_raw)
    d_rot = [b.let_matrix(dr) for dr in kin.d_rot_raw]
    zd_t, zdd_t = sp.Matrix(kin.zd[:n_tr]), sp.Matrix(kin.zdd[:n_tr])
    moments = sp.zeros(3, 3)       # Σ_j u_j p_jᵀ: the rotational rows of Σ_j A_jᵀ u_j
    for ls in kin.setup.legs:
        gl = kin.of(ls)
        leg, qmap = gl.leg, gl.substitution(ls)
        k_inv = kin.k_inverse(b, ls, qmap, "tau" in OPTIONS["simplify_inverse"])
        qd = b.let_matrix(k_inv * (zd_t + kin.select(rdot * ls.coupling)))           # −B⁻¹ A ż
        subs_qd = {**dict(zip(leg.qd, qd)), **qmap}
        kdot_qd = kin.select(ls.rotation * b.let_matrix(gl.jdot_qd_generic.xreplace(subs_qd)))
        qdd = b.let_matrix(k_inv * (zdd_t + kin.select(rddot * ls.coupling) - kdot_qd))  # −B⁻¹(A z̈ + Ȧż + Ḃq̇)
        subs = {**subs_qd, **dict(zip(leg.qdd, qdd)), **dict(zip(kin.generic_g, ls.gravity))}
        tau_j = b.let_matrix(gl.dyn_generic.xreplace(subs))
        u = b.let_matrix(k_inv.T * tau_j)                                # −B⁻ᵀ τ_j
        tau_z[:n_tr] = [acc_k + s for acc_k, s in zip(tau_z, list(u))]   # translational rows: Iᵀ u
        if phi and not OPTIONS["accumulate_moments"]:
            for k, dr in enumerate(d_rot):
                tau_z[n_tr + k] += (u.T * kin.select(b.let_matrix(dr * ls.coupling)))[0]
        elif phi:
            u3 = sp.zeros(3, 1)
            for k, i in enumerate(kin.trans):
                u3[i] = u[k]
            moments += u3 * ls.coupling.T
    if phi and OPTIONS["accumulate_moments"]:
        # rotational rows of Σ_j A_jᵀ u_j: Σ_j u_jᵀ (∂R/∂φ_k) p_j = Σ_ab (∂R/∂φ_k)_ab W_ab,
        # W = Σ_j u_j p_jᵀ
        w_acc = b.let_matrix(moments)
        for k, dr in enumerate(d_rot):
            tau_z[n_tr + k] += sum(dr[i, j] * w_acc[i, j] for i in range(3) for j in range(3))
    return b, tau_z


def _jacobian_block(kin):
    """J_z^{qa} = −B⁻¹ A, the active row of every leg (3.32/3.33)."""
    b = Block("p")
    d_rot = [b.let_matrix(dr) for dr in kin.d_rot_raw]
    rows = []
    for ls in kin.setup.legs:
        qmap = kin.of(ls).substitution(ls)
        row = kin.k_inverse(b, ls, qmap, "jacobian" in OPTIONS["simplify_inverse"])[ls.active, :]
        rows += list(row)
        if kin.phi:
            r3 = sp.zeros(3, 1)
            for k, i in enumerate(kin.trans):
                r3[i] = row[k]
            rows += [(r3.T * b.let_matrix(dr * ls.coupling))[0] for dr in d_rot]
    return b, rows


def _platform_terms(kin, b):
    """M_P,z, c_P,z, g_P,z of the platform in frame P (linear in z̈ and in g): the columns of M
    from unit z̈, c from ż, g from g."""
    setup, phi, n = kin.setup, kin.phi, kin.n
    rot = b.let_matrix(kin.rot_raw)
    m, h, inertia = setup.body("P")
    grav = setup.gravity()
    acc = sp.zeros(3, 1)
    for k, i in enumerate(kin.trans):
        acc[i] = kin.zdd[k]
    if phi:
        w_raw = kin.tb_raw * sp.Matrix(kin.phid)
        dw_raw = kin.tb_raw * sp.Matrix(kin.phidd) + _time_derivative(w_raw, phi, kin.phid)
    else:
        w_raw = dw_raw = sp.zeros(3, 1)
    w = b.let_matrix(w_raw)
    wh = b.let_matrix(w.cross(h))
    iw = b.let_matrix(inertia * w)

    def platform(ag_, dw_, with_velocity):
        f = m * ag_ + dw_.cross(h) + (w.cross(wh) if with_velocity else sp.zeros(3, 1))
        mo = inertia * dw_ + (w.cross(iw) if with_velocity else sp.zeros(3, 1)) + h.cross(ag_)
        return list(kin.select(rot * f)) + list(kin.tb_raw.T * mo)

    zero_zdd = {s_: 0 for s_ in kin.zdd}
    mass = [[0] * n for _ in range(n)]
    for k in range(n):
        unit = {s_: (1 if j == k else 0) for j, s_ in enumerate(kin.zdd)}
        col = platform((rot.T * acc).xreplace(unit), dw_raw.xreplace(unit) - dw_raw.xreplace(zero_zdd), False)
        for i in range(n):
            mass[i][k] = col[i]
    cor = platform(sp.zeros(3, 1), dw_raw.xreplace(zero_zdd), True)
    grv = platform(b.let_matrix(-rot.T * grav), sp.zeros(3, 1), False)
    return mass, cor, grv, zero_zdd


def _add_shares(b, terms, shares):
    """M += M_share, c += c_share, g += g_share, each entry staged (one leg's part of M_z, c_z, g_z)."""
    (mass, cor, grv), (m_share, c_share, g_share) = terms, shares
    for i in range(len(cor)):
        for k in range(len(cor)):
            mass[i][k] += b.let(m_share[i, k])
        cor[i] += b.let(c_share[i])
        grv[i] += b.let(g_share[i])


def _terms_block(kin):
    """M_z, c_z, g_z (3.27–3.29), τ_z = M_z z̈ + c_z + g_z: platform plus J_z^{qjᵀ} (M_j, c_j, g_j)."""
    b = Block("p")
    mass, cor, grv, zero_zdd = _platform_terms(kin, b)
    rdot = b.let_matrix(kin.rdot_raw)
    rddot0 = b.let_matrix(kin.rddot_raw.xreplace(zero_zdd))
    d_rot = [b.let_matrix(dr) for dr in kin.d_rot_raw]
    zd_t = sp.Matrix(kin.zd[:kin.n_tr])
    for ls in kin.setup.legs:
        gl = kin.of(ls)
        leg, qmap = gl.leg, gl.substitution(ls)
        k_inv = kin.k_inverse(b, ls, qmap, "tau" in OPTIONS["simplify_inverse"])
        # J_z^{qj} = −B⁻¹A = K⁻¹ [I, S_t ∂R/∂φ_k p_j]
        a_mat = sp.Matrix.hstack(sp.eye(kin.n_tr), *[kin.select(b.let_matrix(dr * ls.coupling)) for dr in d_rot])
        jz = b.let_matrix(k_inv * a_mat)
        qd = b.let_matrix(k_inv * (zd_t + kin.select(rdot * ls.coupling)))
        subs_qd = {**dict(zip(leg.qd, qd)), **qmap}
        kdot_qd = kin.select(ls.rotation * b.let_matrix(gl.jdot_qd_generic.xreplace(subs_qd)))
        qdd0 = b.let_matrix(k_inv * (kin.select(rddot0 * ls.coupling) - kdot_qd))      # J̇_z^{qj} ż
        subs = {**subs_qd, **dict(zip(kin.generic_g, ls.gravity))}
        mj = b.let_matrix(leg.mass_matrix.xreplace(qmap))
        mjz = b.let_matrix(mj * jz)
        m_share = jz.T * mjz
        c_share = jz.T * b.let_matrix(mj * qdd0 + leg.coriolis.xreplace(subs))
        g_share = jz.T * b.let_matrix(leg.gravity.xreplace(subs))
        _add_shares(b, (mass, cor, grv), (m_share, c_share, g_share))
    return b, [x for row in mass for x in row] + cor + grv


# ---- full-frame legs ---------------------------------------------------------------------------


class FrameRotation:
    """The rotational closure of the generic full-frame leg: ω_n = J_ω(q) q̇ (frame A) and J̇_ω q̇.

    From the product R_0n = R_1(q_1) ⋯ R_n(q_n): ∂R_0n/∂q_k R_0nᵀ = P_{k-1} (R_k' R_kᵀ) P_{k-1}ᵀ
    (the factors after k are orthogonal), P_{k-1} = R_1 ⋯ R_{k-1}, and vee(P S Pᵀ) = P vee(S), so
    column k of J_ω is P_{k-1} vee(R_k' R_kᵀ) (zero for a prismatic row). J̇_ω q̇ is the symbolic
    time derivative Σ_l ∂(J_ω q̇)/∂q_l q̇_l (no derivative of an inverse)."""

    def __init__(self, rows):
        n = len(rows)
        self.q = list(sp.symbols(f"q1:{n + 1}"))
        self.qd = list(sp.symbols(f"qd1:{n + 1}"))
        prefix, cols = sp.eye(3), []
        for k, row in enumerate(rows):
            rot, _ = mdh_transform(row, self.q[k])
            if row["type"] == "R":
                rate = (rot.diff(self.q[k]) * rot.T).applyfunc(sp.trigsimp)
                cols.append(prefix * sp.Matrix([rate[2, 1], rate[0, 2], rate[1, 0]]))
            else:
                cols.append(sp.zeros(3, 1))
            prefix = prefix * rot
        self.jacobian = sp.Matrix.hstack(*cols)
        self.jdot_qd = _time_derivative(self.jacobian * sp.Matrix(self.qd), self.q, self.qd)


def _closure_matrix(kin, b, ls):
    """C_j = −∂h_j/∂q_j = [R_A ∂x_B/∂q, 0; R_A J_ω] (6 × n, frame 0) at the leg's joints."""
    gl = kin.of(ls)
    qmap = {**dict(zip(gl.frame.q, ls.q)), **ls.own}
    jx = b.let_matrix(ls.rotation * b.let_matrix(gl.jac_generic.xreplace(qmap)))
    jw = b.let_matrix(ls.rotation * b.let_matrix(gl.frame.jacobian.xreplace(qmap)))
    n_q = len(ls.q)
    return sp.Matrix.vstack(sp.Matrix.hstack(jx, sp.zeros(3, n_q - jx.cols)), jw)


class _FrameClosure:
    """One full-frame leg's closure in z: A_j ż, A_j z̈ + Ȧ_j ż (6 rows, frame 0) and Aᵀ u."""

    def __init__(self, kin, b, ls, motion):
        rdot, rddot, d_rot, omega, omega_dot, zdd = motion
        self.kin, self.b, self.ls = kin, b, ls
        self.k = ls.frame_inverse                       # C_j⁺ (n × 6), so J_z^{qj} = −B⁺A = C⁺A
        self.d_rot_p = [b.let_matrix(dr * ls.coupling) for dr in d_rot]
        self.rates = kin.t_raw                          # ω = T φ̇: the rotational rows of A
        zd_t, zdd_t = embed(kin.trans, kin.zd), embed(kin.trans, zdd)
        self.a_zd = sp.Matrix.vstack(zd_t + rdot * ls.coupling, omega)
        self.a_zdd = sp.Matrix.vstack(zdd_t + rddot * ls.coupling, omega_dot)

    def matrix(self):
        """A_j = ∂h_j/∂z (6 × n_z): [e_i, ∂R/∂φ_k p_j] over [0, T(φ)]."""
        kin = self.kin
        cols = [sp.Matrix([1 if r == i else 0 for r in range(6)]) for i in kin.trans]
        cols += [sp.Matrix.vstack(self.d_rot_p[k], self.rates[:, k]) for k in range(len(kin.phi))]
        return sp.Matrix.hstack(*cols)

    def joint_motion(self):
        """q̇ = C⁺ A ż and q̈ = C⁺ (A z̈ + Ȧ ż − Ċ q̇) of all chain joints."""
        kin, b, ls = self.kin, self.b, self.ls
        qd = b.let_matrix(self.k * b.let_matrix(self.a_zd))
        m, gl = kin.n_t, kin.of(ls)
        subs = {**dict(zip(gl.frame.q, ls.q)), **dict(zip(gl.frame.qd, qd)), **ls.own}
        jdx = b.let_matrix(gl.jdot_qd_generic.xreplace(subs))
        jdw = b.let_matrix(gl.frame.jdot_qd.xreplace(subs))
        cdot_qd = sp.Matrix.vstack(ls.rotation * jdx, ls.rotation * jdw)
        self.rhs = b.let_matrix(self.a_zdd - cdot_qd)      # C q̈ = A z̈ + Ȧ ż − Ċ q̇
        qdd = b.let_matrix(self.k * self.rhs)
        return list(qd), list(qdd), m

    def project(self, u):
        """Aᵀ u (n_z entries) for a 6-vector u = [force; moment] in frame 0."""
        kin = self.kin
        out = [u[i] for i in kin.trans]
        for k in range(len(kin.phi)):
            out.append((u[:3, 0].T * self.d_rot_p[k])[0] + (u[3:, 0].T * self.rates[:, k])[0])
        return out


def _full_frame_closures(kin, b, zdd=None):
    """The closures of all legs at z̈ = ``zdd`` (default: the state's z̈); ω = T φ̇ and
    ω̇ = T φ̈ + Ṫ φ̇ of the platform in frame 0."""
    zdd = kin.zdd if zdd is None else zdd
    at_zdd = dict(zip(kin.zdd, zdd))
    rdot, rddot = b.let_matrix(kin.rdot_raw), b.let_matrix(kin.rddot_raw.xreplace(at_zdd))
    d_rot = [b.let_matrix(dr) for dr in kin.d_rot_raw]
    omega = omega_dot = sp.zeros(3, 1)
    if kin.phi:
        w_raw = kin.t_raw * sp.Matrix(kin.phid)
        dw_raw = kin.t_raw * sp.Matrix(zdd[kin.n_tr:]) + _time_derivative(w_raw, kin.phi, kin.phid)
        omega, omega_dot = b.let_matrix(w_raw), b.let_matrix(dw_raw)
    motion = (rdot, rddot, d_rot, omega, omega_dot, zdd)
    return [_FrameClosure(kin, b, ls, motion) for ls in kin.setup.legs]


def _full_frame_tau_block(kin):
    """τ_z = τ_P,z + Σ_j A_jᵀ C_j⁺ᵀ [τ_j; 0]: the leg model's τ_j on joints 1..m, none on the coupling rows."""
    b = Block("p")
    tau_z = _platform_tau(kin, b)
    for ls, closure in zip(kin.setup.legs, _full_frame_closures(kin, b)):
        qd, qdd, m = closure.joint_motion()
        leg = kin.of(ls).leg
        subs = {**dict(zip(leg.q, ls.q)), **dict(zip(leg.qd, qd[:m])), **dict(zip(leg.qdd, qdd[:m])),
                **dict(zip(kin.generic_g, ls.gravity)), **ls.own}
        tau_j = b.let_matrix(kin.of(ls).dyn_generic.xreplace(subs))
        u = b.let_matrix(closure.k[:m, :].T * tau_j)
        tau_z = [t + s for t, s in zip(tau_z, closure.project(u))]
    return b, tau_z


def _full_frame_jacobian_block(kin):
    """J_z^{qa}: row e_aᵀ C_j⁺ A_j of every leg."""
    b = Block("p")
    rows = []
    for ls, closure in zip(kin.setup.legs, _full_frame_closures(kin, b)):
        if ls.active is not None:           # a passive leg has no row
            rows += closure.project(closure.k[ls.active, :].T)
    return b, rows


def _full_frame_terms_block(kin):
    """M_z, c_z, g_z: the platform's plus J_zᵀ (M_j J_z, M_j q̈|z̈=0 + c_j, g_j) with J_z = (C⁺A)[:m]."""
    b = Block("p")
    mass, cor, grv, _ = _platform_terms(kin, b)
    n = kin.n
    for ls, closure in zip(kin.setup.legs, _full_frame_closures(kin, b, [0] * n)):
        qd, qdd0, m = closure.joint_motion()
        leg = kin.of(ls).leg
        jz = b.let_matrix(closure.k[:m, :] * closure.matrix())
        subs = {**dict(zip(leg.q, ls.q)), **dict(zip(leg.qd, qd[:m])), **dict(zip(kin.generic_g, ls.gravity)),
                **ls.own}
        mj = b.let_matrix(leg.mass_matrix.xreplace(subs))
        m_share = jz.T * b.let_matrix(mj * jz)
        c_share = jz.T * b.let_matrix(mj * sp.Matrix(qdd0[:m]) + leg.coriolis.xreplace(subs))
        g_share = jz.T * b.let_matrix(leg.gravity.xreplace(subs))
        _add_shares(b, (mass, cor, grv), (m_share, c_share, g_share))
    return b, [x for row in mass for x in row] + cor + grv


def _dependent_closure_block(kin):
    """3T2R: per leg A_j (6 × 6, row-major) and A_j z̈ + Ȧ_j ż − Ċ_j q̇_j at z̈ = 0 (6), the closure rows
    from which the run time solves the dependent φ̇3, φ̈3 (methods/dependent.py)."""
    b = Block("p")
    out = []
    for closure in _full_frame_closures(kin, b, [0] * kin.n):
        closure.joint_motion()
        out += list(closure.matrix()) + list(closure.rhs)
    return b, out


def generate_full_frame(kin, terms):
    """``leg_frames`` (C_j of every leg), ``tau`` and ``jacobian`` (both with K = C_j⁺), and
    ``dynamics_terms`` with ``terms``; for a 3T2R platform also ``closure_terms``
    (:func:`_dependent_closure_block`)."""
    setup = kin.setup
    b = Block("p")
    frames = []
    for ls in setup.legs:
        frames += list(_closure_matrix(kin, b, ls))
    parts = [setup.emit("leg_frames", b, frames),
             setup.emit("tau", *_full_frame_tau_block(kin), signature=setup.frame_signature),
             setup.emit("jacobian", *_full_frame_jacobian_block(kin), signature=setup.frame_signature)]
    if terms:
        parts.append(setup.emit("dynamics_terms", *_full_frame_terms_block(kin), signature=setup.frame_signature))
    if setup.dependent:
        parts.append(setup.emit("closure_terms", *_dependent_closure_block(kin), signature=setup.frame_signature))
    return "\n\n".join(parts)
