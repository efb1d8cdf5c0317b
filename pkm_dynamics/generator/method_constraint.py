"""ParaDyn-style projection through the implicit constraints (seed §3.2, eq. 3.12–3.36).

Minimal coordinates z = (free components of r_P, free Euler angles φ): for 3T3R robots the three
angles of the convention (R = R_a1(φ1) R_a2(φ2) R_a3(φ3), moving axes), for rz-only robots the one
angle of R = Rz(φ), none for 3T0R. Velocities are ż (Euler-angle rates, never ω).

Per leg j, with the coupling point reached along both ways (seed §2.1):
    h_j(z, q_j) = S_t [ r_P + R(φ) p_j − r_Aj − R_Aj x_K(q_j) ] = 0
(S_t: the free translational rows; B square by the method's restriction), so
    A = ∂h/∂z = [I, S_t ∂(R p_j)/∂φ],   B = ∂h/∂q = −S_t R_A J(q),   J_z^{qj} = −B⁻¹A,
    q̇_j = −B⁻¹A ż,   q̈_j = −B⁻¹(A z̈ + Ȧ ż + Ḃ q̇_j)   (the second time derivative of h),
with Ȧż and Ḃq̇ obtained by differentiating A ż w.r.t. φ and B q̇ w.r.t. q (no derivative of an
inverse). Leg dynamics τ_j = M_j q̈_j + c_j + g_j (the leg Lagrange model shared by all methods).
Platform: Newton–Euler in frame 0 with ω = T(φ) φ̇ and ω̇ = T φ̈ + Ṫ φ̇ (Ṫφ̇ by differentiating
T φ̇ w.r.t. φ), transformed to z: τ_P,z = Hᵀ [F; M_P], H = diag(I, T) reduced to the free rows.
Projection (3.26): τ_z = τ_P,z + Σ_j J_z^{qjᵀ} τ_j, evaluated right to left as Aᵀ (B⁻ᵀ τ_j) (signs
folded). J_z^{qa}: row e_aᵀ J_z^{qj} of every leg (3.32/3.33). τ_a = (J_z^{qa})⁻ᵀ τ_z at run time.

Generated functions (X = (z, ż, z̈), Q the leg joints, P the main model's parameter vector):
``tau`` → τ_z (n), ``jacobian`` → J_z^{qa} (n×n, row-major).
"""

import sympy as sp

from .codegen import Block
from .leg_model import build_leg_model
from .methods import inverse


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


def generate(setup, euler):
    d = setup.definition
    n, n_t, trans, rot_free = setup.n, setup.n_t, setup.trans, setup.rot
    n_tr = len(trans)
    z = [sp.Symbol(f"z{k}") for k in range(n)]
    zd = [sp.Symbol(f"zd{k}") for k in range(n)]
    zdd = [sp.Symbol(f"zdd{k}") for k in range(n)]
    loads = {s: f"X[{k + m * n}]" for m, group in enumerate((z, zd, zdd)) for k, s in enumerate(group)}
    setup.loads.update(loads)
    phi, phid, phidd = z[n_tr:], zd[n_tr:], zdd[n_tr:]
    rot_raw, t_raw = parametrisation(rot_free, euler, phi)

    generic_g = [sp.Symbol("gA_x"), sp.Symbol("gA_y"), sp.Symbol("gA_z")]

    def symbol(name):
        return generic_g["xyz".index(name[-1])] if name.startswith("gA_") else setup.p(name)

    leg = build_leg_model(setup.rows, n_t, symbol)
    jac_generic = leg.coupling_point.jacobian(leg.q)                     # ∂x_K/∂q in frame A
    jdot_qd_generic = _time_derivative(jac_generic * sp.Matrix(leg.qd), leg.q, leg.qd)   # so Ḃq̇ = −S_t R_A (.)
    dyn_generic = leg.mass_matrix * sp.Matrix(leg.qdd) + leg.coriolis + leg.gravity

    def leg_part(b, ls):
        """(K⁻¹ with K = −B = S_t R_A J, A_rot, A ż, A z̈ + Ȧ ż) of one leg, staged in ``b``."""
        qmap = dict(zip(leg.q, ls.q))
        h_rot = (rot_raw * ls.coupling).extract(trans, [0])              # S_t R(φ) p_j
        a_rot_raw = h_rot.jacobian(phi) if phi else sp.zeros(n_tr, 0)
        a_rot = b.let_matrix(a_rot_raw)
        jac = b.let_matrix(jac_generic.xreplace(qmap))
        if n_tr == 3:      # K⁻¹ = J⁻¹ R_Aᵀ: invert the leg Jacobian, keep the base rotation apart
            k_inv = b.let_matrix(inverse(b, jac) * ls.rotation.T)
        else:
            k_inv = inverse(b, (ls.rotation * jac).extract(trans, list(range(n_t))))
        return qmap, a_rot, a_rot_raw, k_inv

    # ---- τ_z -------------------------------------------------------------------------------
    b = Block("p")
    rot = b.let_matrix(rot_raw)
    tzd_raw = t_raw * sp.Matrix(phid)
    omega = b.let_matrix(tzd_raw)
    domega = b.let_matrix(t_raw * sp.Matrix(phidd) + _time_derivative(tzd_raw, phi, phid)) if phi else sp.zeros(3, 1)
    if not phi:
        omega = sp.zeros(3, 1)
    acc = sp.zeros(3, 1)
    for k, i in enumerate(trans):
        acc[i] = zdd[k]
    m, h, inertia = setup.body("P")
    h0 = b.let_matrix(rot * h)
    i0 = b.let_matrix(rot * b.let_matrix(inertia * rot.T))
    ag = b.let_matrix(acc - setup.gravity())
    force = b.let_matrix(m * ag + domega.cross(h0) + omega.cross(b.let_matrix(omega.cross(h0))))
    moment = b.let_matrix(i0 * domega + omega.cross(b.let_matrix(i0 * omega)) + h0.cross(ag))
    tau_z = [force[i] for i in trans] + list(t_raw.T * moment)

    zd_t, zdd_t = sp.Matrix(zd[:n_tr]), sp.Matrix(zdd[:n_tr])
    for ls in setup.legs:
        qmap, a_rot, a_rot_raw, k_inv = leg_part(b, ls)
        a_zd = zd_t + a_rot * sp.Matrix(phid) if phi else zd_t
        qd = b.let_matrix(k_inv * a_zd)
        subs_qd = {**dict(zip(leg.qd, qd)), **qmap}
        kdot_qd = (ls.rotation * jdot_qd_generic.xreplace(subs_qd)).extract(trans, [0])
        rhs = zdd_t - b.let_matrix(kdot_qd)
        if phi:
            adot_zd = _time_derivative(a_rot_raw * sp.Matrix(phid), phi, phid)
            rhs += a_rot * sp.Matrix(phidd) + b.let_matrix(adot_zd)
        qdd = b.let_matrix(k_inv * rhs)
        subs = {**subs_qd, **dict(zip(leg.qdd, qdd)), **dict(zip(generic_g, ls.gravity))}
        tau_j = b.let_matrix(dyn_generic.xreplace(subs))
        u = b.let_matrix(k_inv.T * tau_j)                                # B⁻ᵀ τ_j up to the sign
        share = list(u) + (list(a_rot.T * u) if phi else [])             # J_z^{qjᵀ} τ_j = Aᵀ K⁻ᵀ τ_j
        tau_z = [acc_k + s for acc_k, s in zip(tau_z, share)]
    py_tau = setup.emit("tau", b, tau_z)

    # ---- J_z^{qa} ----------------------------------------------------------------------------
    b = Block("p")
    rows = []
    for ls in setup.legs:
        _, a_rot, _, k_inv = leg_part(b, ls)
        row = k_inv[ls.active, :]
        rows += list(row) + (list(row * a_rot) if phi else [])
    py_jac = setup.emit("jacobian", b, rows)
    return py_tau + "\n\n" + py_jac
