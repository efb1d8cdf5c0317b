"""Structural properties of the generated dynamics, all five robots.

``model.dynamics_terms(pos, quat, v, w)`` returns (M, c, g) in quasi-coordinates with
τ_s = M s̈ + c + g. Checks that would catch a wrong sign, a swapped frame or a missing term:

- M symmetric positive definite and independent of the twist;
- M s̈ + c + g reproduces ``inverse_dynamics(...).platform_wrench``;
- c = 0 at zero twist; with gravity off and s̈ = 0 the wrench is quadratic in the twist;
- g flips sign with gravity, vanishes without it, and is the gradient of the potential energy of the
  independent Pinocchio reference (U by forward kinematics, finite differences along each free
  coordinate);
- ½ ṡᵀ M ṡ equals the kinetic energy of the Pinocchio reference (independent kinematics);
- ṡᵀ c = ½ ṡᵀ Ṁ ṡ (Ṁ by central differences of M along the motion): the power identity that
  fails when a Coriolis/centrifugal term is missing or has the wrong sign;
- scaling every mass and inertia by λ scales every effort by λ.

Random states respect the reduced DOF (pkm_reference.states.random_state).
"""

from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from pkm_reference.pinocchio_reference import ReferenceModel  # noqa: E402
from pkm_reference.states import matrix_to_quat_xyzw, random_gravity, random_state  # noqa: E402

ROBOTS = sorted(p.stem for p in (Path(__file__).resolve().parent.parent / "config" / "robots").glob("*.yaml"))
AXES = ("x", "y", "z", "rx", "ry", "rz")
N_STATES = 6


def free(dof):
    return [AXES.index(c) for c in dof]


def sdot(s, dof, lin="v", ang="w"):
    return np.concatenate([s[lin], s[ang]])[free(dof)]


def rel(a, b, floor=1e-9):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), floor))


def states(model, seed, n=N_STATES, **kw):
    rng = np.random.default_rng(seed)
    return [random_state(model.values, model.platform_dof, rng, **kw) for _ in range(n)]


def terms(model, s, v=None, w=None):
    return model.dynamics_terms(s["position"], s["quaternion"], s["v"] if v is None else v,
                                s["w"] if w is None else w)


def wrench(model, s, v=None, w=None, a=None, dw=None):
    pick = (lambda x, k: s[k] if x is None else x)
    r = model.inverse_dynamics(s["position"], s["quaternion"], pick(v, "v"), pick(w, "w"), pick(a, "a"),
                               pick(dw, "dw"))
    return r


def displaced(s, h, v, w):
    """Pose moved by h along the twist (v, ω in frame 0): p + h v, exp(h ω×) R."""
    rot = pin.exp3(h * np.asarray(w, float)) @ s["rotation"]
    return np.asarray(s["position"]) + h * np.asarray(v, float), matrix_to_quat_xyzw(rot), rot


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request, models):
    return models[request.param]


@pytest.fixture(scope="module")
def with_gravity(robot):
    """The robot with a random gravity direction (in-plane components matter for planar robots)."""
    g = random_gravity(np.random.default_rng(7))
    return robot.with_values(gravity=g.tolist()), g


# --------------------------------------------------------------------------------------- M
def test_mass_matrix_symmetric_positive_definite(robot):
    for s in states(robot, 1):
        m, _, _ = terms(robot, s)
        assert m.shape == (robot.dof, robot.dof)
        assert np.all(np.isfinite(m))
        assert np.max(np.abs(m - m.T)) <= 1e-12 * np.max(np.abs(m)), m
        eig = np.linalg.eigvalsh(0.5 * (m + m.T))
        assert eig[0] > 1e-6 * eig[-1], f"M not positive definite: eigenvalues {eig}"
        # M depends on the pose only, not on the twist
        m2, _, _ = terms(robot, s, v=3 * s["v"] + 0.1 * np.array([1.0, 1, 1]) * (np.abs(s["v"]) > 0),
                         w=-2 * s["w"])
        assert np.max(np.abs(m2 - m)) <= 1e-12 * np.max(np.abs(m))


def test_kinetic_energy_matches_pinocchio_reference(robot):
    """½ ṡᵀ M ṡ = Σ bodies ½ (m v² + ωᵀ I ω), legs by Pinocchio from the reference's own IK."""
    ref = ReferenceModel(robot.definition, robot.values)
    for s in states(robot, 2):
        m, _, _ = terms(robot, s)
        out = ref.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        t_ref, _ = ref.energy(out["leg_joint_positions"], out["leg_joint_velocities"], s["position"],
                              s["rotation"], s["v"], s["w"])
        sd = sdot(s, robot.platform_dof)
        t_model = 0.5 * sd @ m @ sd
        assert t_ref > 0
        assert abs(t_model - t_ref) <= 1e-10 * t_ref, (t_model, t_ref)


# --------------------------------------------------------------------------------------- M, c, g vs τ_s
def test_terms_reproduce_platform_wrench(with_gravity):
    model, _ = with_gravity
    for s in states(model, 3):
        m, c, g = terms(model, s)
        tau = wrench(model, s).platform_wrench
        sdd = sdot(s, model.platform_dof, "a", "dw")
        assert rel(m @ sdd + c + g, tau, floor=1e-12) <= 1e-10, (m @ sdd + c + g, tau)
        # each part carries weight (the check is not dominated by one term)
        assert np.linalg.norm(m @ sdd) > 1e-3 * np.linalg.norm(tau)


def test_terms_batch_and_single_platform_wrench_agree(with_gravity):
    model, _ = with_gravity
    ss = states(model, 4)
    stack = [np.array([s[k] for s in ss]) for k in ("position", "quaternion", "v", "w", "a", "dw")]
    batch = model.inverse_dynamics(*stack)
    for i, s in enumerate(ss):
        one = wrench(model, s)
        assert rel(batch.platform_wrench[i], one.platform_wrench, 1e-12) <= 1e-10
        assert rel(batch.actuator_efforts[i], one.actuator_efforts, 1e-12) <= 1e-10
        assert np.allclose(batch.leg_joint_positions[i], one.leg_joint_positions, rtol=0, atol=1e-10)


# --------------------------------------------------------------------------------------- c
def test_zero_velocity_gives_zero_coriolis(with_gravity):
    model, _ = with_gravity
    for s in states(model, 5):
        zero = np.zeros(3)
        m, c0, g = terms(model, s, v=zero, w=zero)
        assert np.max(np.abs(c0)) <= 1e-12 * max(1.0, np.max(np.abs(g))), c0
        # and the full wrench at zero twist is M s̈ + g
        tau = wrench(model, s, v=zero, w=zero).platform_wrench
        assert rel(m @ sdot(s, model.platform_dof, "a", "dw") + g, tau, 1e-12) <= 1e-10
        # not vacuous: a twist gives a Coriolis/centrifugal term
        _, c, _ = terms(model, s)
        assert np.linalg.norm(c) > 1e-8


def test_wrench_quadratic_in_twist_without_gravity(robot):
    model = robot.with_values(gravity=[0.0, 0.0, 0.0])
    zero = np.zeros(3)
    for s in states(model, 6):
        base = wrench(model, s, a=zero, dw=zero).platform_wrench
        assert np.linalg.norm(base) > 1e-8, "vacuous: no velocity-dependent wrench"
        for k in (2.0, -1.0, 0.5):
            scaled = wrench(model, s, v=k * s["v"], w=k * s["w"], a=zero, dw=zero).platform_wrench
            assert rel(scaled, k * k * base, 1e-12) <= 1e-10, (k, scaled, base)
        # a linear (or affine) dependence would give 2·base at k = 2; the quadratic one gives 4·base
        doubled = wrench(model, s, v=2 * s["v"], w=2 * s["w"], a=zero, dw=zero).platform_wrench
        assert rel(doubled, 2 * base) > 0.5
        # with gravity off and s̈ = 0 the wrench is exactly c, and g = 0
        _, c, g = terms(model, s)
        assert np.max(np.abs(g)) == 0.0 or np.max(np.abs(g)) <= 1e-14
        assert rel(c, base, 1e-12) <= 1e-10


def test_coriolis_power_identity(robot):
    """ṡᵀ c(s, ṡ) = ½ ṡᵀ Ṁ ṡ  (from d/dt ½ṡᵀMṡ = ṡᵀ(M s̈ + c) at s̈ = 0; gyroscopic parts do no work)."""
    h = 1e-5
    for s in states(robot, 8):
        m, c, _ = terms(robot, s)
        sd = sdot(s, robot.platform_dof)
        mats = []
        for sign in (1.0, -1.0):
            p, q, _ = displaced(s, sign * h, s["v"], s["w"])
            mats.append(robot.dynamics_terms(p, q, s["v"], s["w"])[0])
        mdot = (mats[0] - mats[1]) / (2 * h)
        lhs, rhs = sd @ c, 0.5 * sd @ mdot @ sd
        assert abs(rhs) > 1e-6, "vacuous: M does not change along the motion"
        assert abs(lhs - rhs) <= 1e-6 * max(abs(rhs), np.linalg.norm(c) * np.linalg.norm(sd)), (lhs, rhs)


# --------------------------------------------------------------------------------------- g
def test_gravity_term_flips_sign_and_scales(with_gravity, robot):
    model, gvec = with_gravity
    # (derived from the base model: with_values does not chain, see test_runtime_errors)
    flipped = robot.with_values(gravity=(-gvec).tolist())
    double = robot.with_values(gravity=(2 * gvec).tolist())
    off = robot.with_values(gravity=[0.0, 0.0, 0.0])
    for s in states(model, 9, n=3):
        m, c, g = terms(model, s)
        m_f, c_f, g_f = terms(flipped, s)
        assert np.linalg.norm(g) > 1e-3, "vacuous: no gravity term"
        assert rel(g_f, -g) <= 1e-12
        assert rel(terms(double, s)[2], 2 * g) <= 1e-12
        assert np.max(np.abs(terms(off, s)[2])) <= 1e-14 * np.linalg.norm(g)
        assert rel(m_f, m) <= 1e-10 and rel(c_f, c, 1e-12) <= 1e-10   # IK tolerance 1e-12
        # efforts: gravity enters only through g
        e = wrench(model, s).actuator_efforts
        e_off = wrench(off, s).actuator_efforts
        e_f = wrench(flipped, s).actuator_efforts
        assert rel(e - e_off, -(e_f - e_off), 1e-12) <= 1e-10


def test_gravity_term_is_gradient_of_reference_potential(with_gravity):
    """g_i = ∂U/∂s_i with U of every body from the Pinocchio reference (central differences)."""
    model, _ = with_gravity
    ref = ReferenceModel(model.definition, model.values)
    h = 1e-6
    for s in states(model, 10, n=3):
        _, _, g = terms(model, s)
        grad = []
        for i in free(model.platform_dof):
            e = np.zeros(6)
            e[i] = 1.0
            u = []
            for sign in (1.0, -1.0):
                p, _, rot = displaced(s, sign * h, e[:3], e[3:])
                q = ref.leg_ik(p, rot)
                u.append(ref.energy(q, np.zeros_like(q), p, rot, np.zeros(3), np.zeros(3))[1])
            grad.append((u[0] - u[1]) / (2 * h))
        assert rel(g, grad, 1e-9) <= 1e-6, (g, grad)


# --------------------------------------------------------------------------------------- parameters
def _scaled_bodies(values, lam):
    def body(b):
        i = b.inertia
        return {"mass": lam * b.mass, "com": list(b.com),
                "inertia": [lam * i[0, 0], lam * i[1, 1], lam * i[2, 2], lam * i[0, 1], lam * i[0, 2], lam * i[1, 2]]}
    return body(values.platform), [body(b) for b in values.links]


def test_efforts_scale_linearly_with_all_masses(with_gravity, robot):
    model, gvec = with_gravity
    lam = 2.5
    plat, links = _scaled_bodies(model.values, lam)
    heavy = robot.with_values(platform=plat, links=links, gravity=gvec.tolist())
    only_links = robot.with_values(links=links, gravity=gvec.tolist())
    for s in states(model, 11, n=4):
        r, r_h = wrench(model, s), wrench(heavy, s)
        assert rel(r_h.actuator_efforts, lam * r.actuator_efforts, 1e-12) <= 1e-10
        assert rel(r_h.platform_wrench, lam * r.platform_wrench, 1e-12) <= 1e-10
        assert rel(terms(heavy, s)[0], lam * terms(model, s)[0]) <= 1e-12
        # kinematics do not depend on masses
        assert np.allclose(r_h.leg_joint_positions, r.leg_joint_positions, rtol=0, atol=1e-10)
        # scaling only the links is not the same (both platform and legs contribute)
        r_l = wrench(only_links, s)
        assert rel(r_l.actuator_efforts, lam * r.actuator_efforts) > 1e-3
        assert rel(r_l.actuator_efforts, r.actuator_efforts) > 1e-3
