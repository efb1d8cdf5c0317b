"""OpenSYMORO-style recursive Newton–Euler on the equivalent tree (Job 2018, §3.1, eq. 3.2–3.9).

The loops are cut at the coupling joints: every leg is a serial chain (bodies 1 .. n_t, the
massless coupling rows only give the cut frame K_j), the platform is a separate rigid body, a free
body of the tree whose "virtual joints" are the quasi-coordinates s (v, ω in frame 0, reduced to the
free DOF).

Kinematics (3.3–3.5). The cut frames coincide, so the coupling point velocity computed along the
leg equals the one computed from the platform: R_A J_K(q) q̇_j = v + ω × r_j (free translational
rows S_t; J_K is the geometric Jacobian of the coupling point, columns z_k × (p_K − p_k) for R and
z_k for P joints, from the frames of the forward recursion). With K_j = S_t R_A J_K (square by the
method's restriction) this gives q̇_j = K_j⁻¹ S_t (v + ω × r_j) =: J_s^{qj} ṡ and, from the
accelerations, q̈_j = K_j⁻¹ S_t (a + ω̇ × r_j + ω × (ω × r_j) − R_A a_K⁰), a_K⁰ the coupling point
acceleration of the forward recursion with q̈ = 0 and no gravity.

Dynamics (3.6–3.8). Forward recursion of ω_k, ω̇_k and the origin acceleration a_k (base
acceleration −g: gravity enters as in Luh–Walker–Paul), body wrenches about the frame origin
(DynPar 2): F_k = m a_k + ω̇ × h + ω × (ω × h), N_k = I_o ω̇ + ω × I_o ω + h × a_k, backward
recursion f_k = F_k + R f_{k+1}, n_k = N_k + R n_{k+1} + p_{k+1} × R f_{k+1}, τ_k = z · (n_k or
f_k). The platform's wrench w_P (force and moment about P, frame 0) is its own Newton–Euler.

Projection (3.9): the passive coordinates are the passive leg joints q_p and the platform's s;
J_qa^{qp} = J_s^{qp} J_qa^s with J_qa^s = (J_s^{qa})⁻¹, so
    τ_a = τ_a,tree + J_qa^{qp ᵀ} τ_p = τ_a,tree + (J_s^{qa})⁻ᵀ y,   y = w_P + Σ_j J_s^{qp_j ᵀ} τ_p,j,
and J_s^{qp_j ᵀ} τ_p,j enters through the coupling point: f_j = S_tᵀ K_j⁻ᵀ τ̃_j (τ̃_j: the tree
torques of leg j with the active entry zeroed), wrench [f_j; r_j × f_j]. The n×n solve is numeric.

Generated functions (X: R row-major, v, ω, a, ω̇ in frame 0 — the main model's state vector;
Q the leg joints; P the main model's parameter vector):
``tau`` → (τ_a,tree (n_legs), y (n)), ``jacobian`` → J_s^{qa} (n×n, row-major).

Full-frame legs (robot-definition.md ``coupling_euler``: the last chain frame n is fixed to the
platform, bodies 1..m = coupling_joint−1 carry mass). The loop is cut between frame n and the
platform, a rigid (6-D) connection, so each tree leg holds all n chain rows, the coupling rows
m+1..n as massless bodies. Kinematics: the cut frames coincide, so the twist of frame n computed
along the leg, J_B q̇_j (J_B: 6 × n in frame 0, columns [z_k × (x_B − o_k); z_k] for R and
[z_k; 0] for P joints from the forward recursion's frames, x_B the origin of frame m, on every
coupling axis), equals the one computed from the platform, [v + ω × r_j; ω]. J_B has full column
rank n and the platform twist lies in its range, so with J_B⁺ a left inverse (Moore–Penrose, at run
time from the generated ``leg_frames``)
    q̇_j = J_B⁺ [v + ω × r_j; ω],   q̈_j = J_B⁺ ([a + ω̇ × r_j + ω × (ω × r_j); ω̇] − [a_B⁰; ω̇_n⁰]),
a_B⁰ and ω̇_n⁰ the acceleration of x_B and the angular acceleration of frame n of the forward
recursion with q̈ = 0 and no gravity. Dynamics: forward and backward recursion over all n bodies;
the massless coupling rows pass the wrench on unchanged, so their tree torques are zero as the
recursion computes them. The platform acts on the leg's last frame through the 6-D coupling
wrench W_j (force at x_B and moment, frame 0); virtual work at the cut gives J_Bᵀ W_j = τ̃_j
(the tree torques of all n rows with the active entry zeroed: passive joints and the coupling
rows are torque-free), so W_j = J_B⁺ᵀ τ̃_j. The part of W_j in ker J_Bᵀ (the leg's structural
constraint wrench) does no work on the free coordinates, so the choice of left inverse does not
matter. The leg's share of y is the wrench about P, [f_j; n_j + r_j × f_j] reduced to the free
rows (eq. 3.9 with J_s^{qj} = J_B⁺ [I, −skew(r_j); 0, I]); J_s^{qa}: row e_aᵀ J_s^{qj} of every
leg. The generated ``leg_frames(sin, cos, sqrt, X, Q, P)`` returns J_B of every leg (row-major,
legs concatenated; Q holds all n chain joints), and ``tau`` and ``jacobian`` take a seventh
argument K, each leg's J_B⁺ (n × 6, row-major).

3T2R platforms (full-frame legs, the rotation about the tool axis fixed by the legs): the code
above is generated on the whole twist (all six rows), and ``closure_terms`` returns per leg r_j
and b_j = [ω × (ω × r_j); 0] − [a_B⁰; ω̇_n⁰], the leg's closure J_B q̈ = G_j [a; ω̇] + b_j at the
acceleration level; methods/dependent.py solves the dependent ω·z and its rate from the legs'
constraint rows and reduces y and J_s^{qa} to the five free quasi-velocities [v; ω·x_P; ω·y_P].

Asymmetric PKMs: each tree leg runs the recursion over its own MDH rows and links
(``LegSymbols.rows``, ``links``); the simplified Jacobian inverse is derived once per leg structure
and each leg substitutes its joints and its own chain symbols.
"""

import sympy as sp

from pkm_dynamics.generator.codegen import Block
from pkm_dynamics.generator.leg_model import mdh_transform
from pkm_dynamics.generator.methods.algebra import embed, inverse, simplified_inverse, staged_inverse

STATE_NAMES = ([f"r{i}{j}" for i in range(3) for j in range(3)]
               + ["vx", "vy", "vz", "wx", "wy", "wz", "ax", "ay", "az", "dwx", "dwy", "dwz"])
EZ = sp.Matrix([0, 0, 1])


def _state(setup):
    syms = {nm: sp.Symbol(nm) for nm in STATE_NAMES}
    setup.loads.update({s: f"X[{i}]" for i, s in enumerate(syms.values())})
    rot = sp.Matrix(3, 3, [syms[f"r{i}{j}"] for i in range(3) for j in range(3)])
    if not setup.rot:
        rot = sp.eye(3)
    elif setup.rot == [2]:
        rot = sp.Matrix([[rot[0, 0], rot[0, 1], 0], [rot[1, 0], rot[1, 1], 0], [0, 0, 1]])

    def vec(prefix, free):
        return sp.Matrix([syms[prefix + a] if k in free else 0 for k, a in enumerate("xyz")])

    return (rot, vec("v", setup.trans), vec("w", setup.rot), vec("a", setup.trans), vec("dw", setup.rot))


class _Chain:
    """Frames of a leg chain (MDH ``rows`` 1 .. coupling joint) at the joint symbols ``q``, staged:
    rotations, origins, the coupling point's geometric Jacobian."""

    def __init__(self, b, rows, q):
        n_t = len(rows) - 1
        self.revolute = [rows[k]["type"] == "R" for k in range(n_t)]
        self.rot, self.org = [], []
        for k in range(n_t):
            r, o = mdh_transform(rows[k], q[k])
            self.rot.append(b.let_matrix(r))
            self.org.append(b.let_matrix(o))
        _, self.p_k = mdh_transform(rows[n_t], 0)          # coupling point in frame n_t
        self.p_k = b.let_matrix(self.p_k)
        # frames in A and the geometric Jacobian of the coupling point
        r0, p0, axes, origins = sp.eye(3), sp.zeros(3, 1), [], []
        for k in range(n_t):
            p0 = b.let_matrix(p0 + r0 * self.org[k])
            r0 = b.let_matrix(r0 * self.rot[k])
            axes.append(r0[:, 2])
            origins.append(p0)
        self.r0 = r0
        p_c = b.let_matrix(p0 + r0 * self.p_k)
        cols = [axes[k].cross(b.let_matrix(p_c - origins[k])) if self.revolute[k] else axes[k] for k in range(n_t)]
        self.jacobian = b.let_matrix(sp.Matrix.hstack(*cols))

    def forward(self, b, qd, qdd, base_acc):
        """ω_k, ω̇_k, a_k (origin) in frame k for k = 1..n_t."""
        w, dw, a = sp.zeros(3, 1), sp.zeros(3, 1), base_acc
        out = []
        for k in range(len(self.rot)):
            rt, p = self.rot[k].T, self.org[k]
            a = rt * (a + dw.cross(p) + w.cross(w.cross(p)))
            w_in = rt * w
            if self.revolute[k]:
                w = b.let_matrix(w_in + qd[k] * EZ)
                dw = b.let_matrix(rt * dw + w_in.cross(qd[k] * EZ) + qdd[k] * EZ)
                a = b.let_matrix(a)
            else:
                w = b.let_matrix(w_in)
                dw = b.let_matrix(rt * dw)
                a = b.let_matrix(a + 2 * w.cross(qd[k] * EZ) + qdd[k] * EZ)
            out.append((w, dw, a))
        return out


class _Unstaged:
    """A stand-in for a Block that keeps expressions as they are (for the generic chain)."""

    @staticmethod
    def let(e):
        return e

    @staticmethod
    def let_matrix(m):
        return m


def generic_inverse(setup, structure):
    """Simplified adjugate and determinant of the geometric Jacobian of a leg structure's generic leg
    (joint symbols, the structure's parameter symbols)."""
    q = [sp.Symbol(f"q{k + 1}") for k in range(setup.n_t)]
    jac = _Chain(_Unstaged, structure.rows, q).jacobian
    adj, det = simplified_inverse(jac)
    return q, adj, det


def _leg_kinematics(b, setup, ls, st, simplified=None):
    """Chain, r_j, K_j⁻¹ (K_j = S_t R_A J_K) of one leg; ``simplified``: the generic_inverse() of its
    structure, at the leg's joints and own chain symbols."""
    rot = st[0]
    trans = setup.trans
    ch = _Chain(b, ls.rows, ls.q)
    r = b.let_matrix(rot * ls.coupling)
    if len(trans) == 3:
        if simplified is not None:
            q, adj, det = simplified
            j_inv = staged_inverse(b, adj, det, {**dict(zip(q, ls.q)), **ls.own})
        else:
            j_inv = inverse(b, ch.jacobian)
        k_inv = b.let_matrix(j_inv * ls.rotation.T)
    else:
        k_inv = inverse(b, (ls.rotation * ch.jacobian).extract(trans, list(range(setup.n_t))))
    return ch, r, k_inv


def _reduce(setup, six):
    return [six[i] for i in setup.free]


def _platform_wrench(b, setup, st):
    """The platform's Newton–Euler wrench about P (frame P, rotated to frame 0), free rows."""
    rot, _, w, a, dw = st
    m, h, inertia = setup.body("P")
    rt = rot.T
    wb = b.let_matrix(rt * w)
    dwb = b.let_matrix(rt * dw)
    ab = b.let_matrix(rt * (a - setup.gravity()))
    force = m * ab + dwb.cross(h) + wb.cross(b.let_matrix(wb.cross(h)))
    moment = inertia * dwb + wb.cross(b.let_matrix(inertia * wb)) + h.cross(ab)
    force0 = list(b.let_matrix(rot * b.let_matrix(force)))
    return _reduce(setup, force0 + list(b.let_matrix(rot * b.let_matrix(moment))))


def _backward_recursion(b, setup, ls, ch, frames):
    """Joint torques of leg ``ls``'s chain ``ch`` from its forward recursion ``frames``: bodies 1..n_t
    carry the DynPar 2 parameters of the leg's links, later ones (full-frame coupling rows) are
    massless."""
    tau = [None] * len(frames)
    f_next = n_next = None
    for k in reversed(range(len(frames))):
        wk, dwk, ak = frames[k]
        if k < setup.n_t:
            mk, hk, ik = setup.body(ls.links[k])
            f = mk * ak + dwk.cross(hk) + wk.cross(b.let_matrix(wk.cross(hk)))
            nn = ik * dwk + wk.cross(b.let_matrix(ik * wk)) + hk.cross(ak)
        else:
            f, nn = sp.zeros(3, 1), sp.zeros(3, 1)
        if f_next is not None:
            rf = b.let_matrix(ch.rot[k + 1] * f_next)
            f = f + rf
            nn = nn + ch.rot[k + 1] * n_next + ch.org[k + 1].cross(rf)
        f_next, n_next = b.let_matrix(f), b.let_matrix(nn)
        tau[k] = n_next[2] if ch.revolute[k] else f_next[2]
    return tau


# simplified generic inverse of the leg Jacobian in these functions: J only, as in
# method_constraint.OPTIONS (6UPS: J 894 -> 708, but τ 3894 -> 4026 with it)
OPTIONS = {"simplify_inverse": ("jacobian",)}


def generate(setup):
    if setup.full_frame:
        return generate_full_frame(setup)
    st = _state(setup)
    rot, v, w, a, dw = st
    trans, n_t = setup.trans, setup.n_t

    # ---- τ: tree torques and the projected passive forces -------------------------------------
    b = Block("p")
    y = _platform_wrench(b, setup, st)
    simplified = [generic_inverse(setup, structure) for structure in setup.structures] \
        if len(trans) == 3 and OPTIONS["simplify_inverse"] else None
    tree_active = []
    for ls in setup.legs:
        use = simplified[ls.group] if "tau" in OPTIONS["simplify_inverse"] else None
        ch, r, k_inv = _leg_kinematics(b, setup, ls, st, use)
        sel = lambda vec: sp.Matrix([vec[i] for i in trans])           # noqa: E731
        qd = b.let_matrix(k_inv * sel(v + w.cross(r)))
        zero = [0] * n_t
        bias = ch.forward(b, list(qd), zero, sp.zeros(3, 1))
        w_n, dw_n, a_n = bias[-1]
        a_k0 = b.let_matrix(ch.r0 * (a_n + dw_n.cross(ch.p_k) + w_n.cross(w_n.cross(ch.p_k))))
        a_plat = a + dw.cross(r) + w.cross(b.let_matrix(w.cross(r)))
        qdd = b.let_matrix(k_inv * sel(a_plat - ls.rotation * a_k0))
        g_a = sp.Matrix(ls.gravity)
        frames = ch.forward(b, list(qd), list(qdd), -g_a)
        tau = _backward_recursion(b, setup, ls, ch, frames)
        tree_active.append(tau[ls.active])
        passive = sp.Matrix([0 if k == ls.active else tau[k] for k in range(n_t)])
        f_c = b.let_matrix(embed(trans, k_inv.T * passive))          # force at the coupling point
        share = _reduce(setup, list(f_c) + list(r.cross(f_c)))
        y = [yy + s for yy, s in zip(y, share)]
    py_tau = setup.emit("tau", b, tree_active + y)

    # ---- J_s^{qa}: active rows from the closure at the coupling points -------------------------
    b = Block("p")
    rows = []
    for ls in setup.legs:
        use = simplified[ls.group] if simplified and "jacobian" in OPTIONS["simplify_inverse"] else None
        _, r, k_inv = _leg_kinematics(b, setup, ls, st, use)
        u = embed(trans, k_inv[ls.active, :].T)
        rows += _reduce(setup, list(u) + list(r.cross(u)))
    py_jac = setup.emit("jacobian", b, rows)
    return py_tau + "\n\n" + py_jac


# ---- full-frame legs ---------------------------------------------------------------------------


class _FrameChain(_Chain):
    """All n chain rows of a full-frame leg, staged, and its frame matrix J_B (6 × n, frame 0):
    columns [z_k × (x_B − o_k); z_k] (R) or [z_k; 0] (P) of the forward recursion's frames."""

    def __init__(self, b, setup, ls):         # noqa: super().__init__ is the coupling-point chain
        rows, m = ls.frame_rows, setup.n_t      # the leg's own rows (asymmetric PKMs) or the shared ones
        self.revolute = [row["type"] == "R" for row in rows]
        self.rot, self.org = [], []
        for k, row in enumerate(rows):
            r, o = mdh_transform(row, ls.q[k])
            self.rot.append(b.let_matrix(r))
            self.org.append(b.let_matrix(o))
        r0, p0, axes, origins, self.frames_in_a = sp.eye(3), sp.zeros(3, 1), [], [], []
        for k in range(len(rows)):
            p0 = b.let_matrix(p0 + r0 * self.org[k])
            r0 = b.let_matrix(r0 * self.rot[k])
            axes.append(r0[:, 2])
            origins.append(p0)
            self.frames_in_a.append(r0)
        point = origins[m - 1]                 # B_i: the origin of frame m, on every coupling axis
        cols = [sp.Matrix.vstack(axes[k].cross(b.let_matrix(point - origins[k])), axes[k]) if self.revolute[k]
                else sp.Matrix.vstack(axes[k], sp.zeros(3, 1)) for k in range(len(rows))]
        j_a = sp.Matrix.hstack(*cols)
        self.jacobian = b.let_matrix(sp.Matrix.vstack(ls.rotation * j_a[:3, :], ls.rotation * j_a[3:, :]))
        self.m = m

    def frame_bias(self, b, ls, bias):
        """[a_B; ω̇_n] (frame 0) of the forward recursion ``bias`` (q̈ = 0, no gravity)."""
        a_b = self.frames_in_a[self.m - 1] * bias[self.m - 1][2]
        dw_n = self.frames_in_a[-1] * bias[-1][1]
        return b.let_matrix(sp.Matrix.vstack(ls.rotation * a_b, ls.rotation * dw_n))


def _frame_motion(b, setup, ls, st):
    """(chain, r_j, q̇ = J_B⁺ [v + ω × r_j; ω], the forward recursion at q̈ = 0 without gravity) of one
    full-frame leg."""
    rot, v, w, _, _ = st
    ch = _FrameChain(b, setup, ls)
    r = b.let_matrix(rot * ls.coupling)
    qd = b.let_matrix(ls.frame_inverse * b.let_matrix(sp.Matrix.vstack(v + w.cross(r), w)))
    return ch, r, qd, ch.forward(b, list(qd), [0] * len(ls.q), sp.zeros(3, 1))


def _frame_tree(b, setup, ls, st):
    """One full-frame leg of the tree: (chain, r_j, joint torques τ_k of all n rows, K = J_B⁺)."""
    _, _, w, a, dw = st
    ch, r, qd, bias = _frame_motion(b, setup, ls, st)
    k_inv = ls.frame_inverse
    a_b = sp.Matrix.vstack(a + dw.cross(r) + w.cross(b.let_matrix(w.cross(r))), dw)
    qdd = b.let_matrix(k_inv * b.let_matrix(a_b - ch.frame_bias(b, ls, bias)))
    frames = ch.forward(b, list(qd), list(qdd), -sp.Matrix(ls.gravity))
    return ch, r, _backward_recursion(b, setup, ls, ch, frames), k_inv


def _frame_tau_block(setup, st):
    """(τ_a,tree of every leg, y = w_P + Σ_j G_jᵀ W_j) with the coupling wrench W_j = K_jᵀ τ̃_j."""
    b = Block("p")
    y = _platform_wrench(b, setup, st)
    tree_active = []
    for ls in setup.legs:
        _, r, tau, k_inv = _frame_tree(b, setup, ls, st)
        if ls.active is not None:              # a passive leg: every joint is passive
            tree_active.append(tau[ls.active])
        passive = sp.Matrix([0 if k == ls.active else t for k, t in enumerate(tau)])
        wrench = b.let_matrix(k_inv.T * passive)       # W_j at B_i (force; moment), frame 0
        f_c = wrench[:3, 0]
        share = _reduce(setup, list(f_c) + list(wrench[3:, 0] + r.cross(f_c)))
        y = [yy + s_ for yy, s_ in zip(y, share)]
    return b, tree_active + y


def _dependent_closure_block(setup, st):
    """3T2R: per leg r_j (3) and b_j = [ω × (ω × r_j); 0] − [a_B⁰; ω̇_n⁰] (6), so that the leg's
    closure at the acceleration level reads J_B q̈ = G_j [a; ω̇] + b_j (methods/dependent.py)."""
    b = Block("p")
    w = st[2]
    out = []
    for ls in setup.legs:
        ch, r, _, bias = _frame_motion(b, setup, ls, st)
        centripetal = sp.Matrix.vstack(w.cross(b.let_matrix(w.cross(r))), sp.zeros(3, 1))
        out += list(r) + list(centripetal - ch.frame_bias(b, ls, bias))
    return b, out


def generate_full_frame(setup):
    """``leg_frames`` (J_B of every leg), ``tau`` and ``jacobian`` (both with K = J_B⁺); for a 3T2R
    platform also ``closure_terms`` (:func:`_dependent_closure_block`)."""
    st = _state(setup)
    b = Block("p")
    frames = []
    for ls in setup.legs:
        frames += list(_FrameChain(b, setup, ls).jacobian)
    py_frames = setup.emit("leg_frames", b, frames)
    py_tau = setup.emit("tau", *_frame_tau_block(setup, st), signature=setup.frame_signature)
    b = Block("p")
    rows = []
    for ls in (ls for ls in setup.legs if ls.active is not None):
        r = b.let_matrix(st[0] * ls.coupling)
        u = ls.frame_inverse[ls.active, :]
        lin, ang = sp.Matrix(u[:3]), sp.Matrix(u[3:])
        rows += _reduce(setup, list(lin) + list(r.cross(lin) + ang))
    py_jac = setup.emit("jacobian", b, rows, signature=setup.frame_signature)
    parts = [py_frames, py_tau, py_jac]
    if setup.dependent:
        parts.append(setup.emit("closure_terms", *_dependent_closure_block(setup, st),
                                signature=setup.frame_signature))
    return "\n\n".join(parts)
