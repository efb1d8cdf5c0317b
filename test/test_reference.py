"""Generated model vs. the independent Pinocchio reference.

For each robot of config/robots and test/robots: random IK-consistent states near home (poses within ±2 cm / ±5°
respecting the reduced DOF, random twists and accelerations in the free directions), several random
gravity directions of magnitude 9.81, and one dimensioning with changed constants and masses
(``with_values``). Actuator efforts, platform wrench, leg joint positions and actuator velocities
must agree to ≤ 1e-8 (norm-relative, small absolute floor).

The reference self-checks (definitions well conditioned, reachable; massless legs reduce the
platform wrench to the platform's Newton–Euler) do not depend on the generated model.
"""

from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics.definition.load import load_definition
from pkm_reference.pinocchio_reference import ReferenceModel
from pkm_reference.states import random_gravity, random_state

REPO = Path(__file__).resolve().parent.parent
# the five robots of config/robots, and structures outside it (test/robots: 3-PRR, 3-PUU, 6-RUS
# with full inertias and 3-D CoMs), so nothing is tuned to the shipped definitions
ROBOT_PATHS = {p.stem: p for p in sorted((REPO / "config" / "robots").glob("*.yaml"))
               + sorted((REPO / "test" / "robots").glob("*.yaml"))}
ROBOTS = list(ROBOT_PATHS)
TEST_ROBOTS = [p.stem for p in sorted((REPO / "test" / "robots").glob("*.yaml"))]
N_GRAVITY = 4           # gravity directions per robot
N_PER_GRAVITY = 8       # states per gravity direction (32 states per robot)
RTOL = 1e-8
FLOOR = 1e-6            # absolute floor of the norm used for relative errors


def rel_err(a, b, floor=FLOOR):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), floor))


def angle_aware_diff(q_gen, q_ref, types):
    """Leg joint position difference, revolute joints compared modulo 2π."""
    d = np.asarray(q_gen, float) - np.asarray(q_ref, float)
    rev = np.array([t == "R" for t in types])
    d[..., rev] = np.arctan2(np.sin(d[..., rev]), np.cos(d[..., rev]))
    return d


def _states(definition, values, rng, n):
    return [random_state(values, definition.platform_dof, rng) for _ in range(n)]


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    name = request.param
    d = load_definition(ROBOT_PATHS[name])
    return name, d


# ----------------------------------------------------------------------------- reference self-checks
def test_definition_conditioning_and_reach(robot):
    """Home well conditioned; random poses within ±(2 cm, 5°) of home reachable and conditioned."""
    name, d = robot
    ref = ReferenceModel(d, d.values())
    leg_cond, jinv_cond, q_home = ref.conditioning()
    assert leg_cond.max() < 1e3 and jinv_cond < 1e3, (name, leg_cond, jinv_cond)
    seeds = np.array([leg.ik_seed for leg in ref.values.legs])
    assert np.max(np.abs(q_home - seeds)) < 0.05, f"{name}: ik_seed far from the home solution\n{q_home}"
    rng = np.random.default_rng(1)
    for _ in range(25):
        s = random_state(ref.values, d.platform_dof, rng)
        leg_cond, jinv_cond, _ = ref.conditioning(s["position"], s["rotation"])
        assert leg_cond.max() < 1e3 and jinv_cond < 1e3, (name, s, leg_cond, jinv_cond)


def test_reference_massless_legs_is_platform_newton_euler(robot):
    name, d = robot
    v0 = d.values()
    tiny = [{"mass": 1e-12 * b.mass, "com": list(b.com),
             "inertia": [1e-12 * b.inertia[i, j] for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))]}
            for b in v0.links]
    rng = np.random.default_rng(2)
    ref = ReferenceModel(d, d.values(links=tiny, gravity=random_gravity(rng)))
    for s in _states(d, ref.values, rng, 5):
        out = ref.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        pne = ref.platform_wrench_newton_euler(s["position"], s["rotation"], s["v"], s["w"], s["a"], s["dw"])
        assert rel_err(out["platform_wrench"], pne[ref.cols]) < 1e-9, name
        # with only the platform, the actuator efforts solve J^-T tau_a = tau_s
        assert rel_err(out["inverse_jacobian"].T @ out["actuator_efforts"], pne[ref.cols]) < 1e-9


# ----------------------------------------------------------------------------- generated model
@pytest.fixture(scope="module")
def generated(robot):
    from pkm_dynamics import load_model
    name, d = robot
    return load_model(str(ROBOT_PATHS[name]))


def _compare(model, ref, d, states, label, errors):
    types = [row["type"] for row in ref.values.chain[:d.n_leg_joints]]
    for k, s in enumerate(states):
        out = ref.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        r = model.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        e_tau = rel_err(r.actuator_efforts, out["actuator_efforts"])
        e_ws = rel_err(r.platform_wrench, out["platform_wrench"])
        e_q = float(np.max(np.abs(angle_aware_diff(r.leg_joint_positions, out["leg_joint_positions"], types))))
        e_qa = rel_err(r.actuator_velocities, out["actuator_velocities"])
        e_pa = float(np.max(np.abs(np.asarray(r.actuator_positions) - out["actuator_positions"])))
        assert e_pa < 1e-9, f"{label} state {k}: actuator positions differ by {e_pa:.3g}"
        errors.append((e_tau, e_ws, e_q, e_qa))
        assert e_q < 1e-9, f"{label} state {k}: leg joint positions differ by {e_q:.3g}\n" \
                           f"generated {np.asarray(r.leg_joint_positions)}\nreference {out['leg_joint_positions']}"
        assert e_tau < RTOL, f"{label} state {k}: actuator efforts rel. error {e_tau:.3g}\n" \
                             f"generated {np.asarray(r.actuator_efforts)}\nreference {out['actuator_efforts']}"
        assert e_ws < RTOL, f"{label} state {k}: platform wrench rel. error {e_ws:.3g}\n" \
                            f"generated {np.asarray(r.platform_wrench)}\nreference {out['platform_wrench']}"
        assert e_qa < RTOL, f"{label} state {k}: actuator velocities rel. error {e_qa:.3g}"


def test_generated_matches_reference_random_states(robot, generated):
    name, d = robot
    rng = np.random.default_rng(100 + ROBOTS.index(name))
    errors = []
    for _ in range(N_GRAVITY):
        g = random_gravity(rng)
        ref = ReferenceModel(d, d.values(gravity=g))
        model = generated.with_values(gravity=list(g))
        _compare(model, ref, d, _states(d, ref.values, rng, N_PER_GRAVITY), f"{name} g={np.round(g, 3)}", errors)
    e = np.max(np.array(errors), axis=0)
    print(f"\n{name}: {len(errors)} states, max rel err efforts {e[0]:.2e}, wrench {e[1]:.2e}, "
          f"leg q {e[2]:.2e} rad|m, actuator velocities {e[3]:.2e}")


def test_generated_matches_reference_other_values(robot, generated):
    """A different dimensioning (constants ×1.05, other masses/CoMs) through with_values."""
    name, d = robot
    rng = np.random.default_rng(200 + ROBOTS.index(name))
    v0 = d.values()
    constants = {k: 1.05 * c for k, c in d.constants.items()}
    links = []
    for b in v0.links:
        s = rng.uniform(0.7, 1.4)
        links.append({"mass": s * b.mass, "com": list(b.com + rng.uniform(-0.01, 0.01, 3)),
                      "inertia": [s * b.inertia[i, j] for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))]})
    p = v0.platform
    platform = {"mass": 1.5 * p.mass, "com": list(p.com + np.array([0.01, -0.005, 0.02])),
                "inertia": [1.5 * p.inertia[i, j] for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))]}
    g = random_gravity(rng)
    values = d.values(constants=constants, platform=platform, links=links, gravity=g)
    ref = ReferenceModel(d, values)
    model = generated.with_values(constants=constants, platform=platform, links=links, gravity=list(g))
    _compare(model, ref, d, _states(d, values, rng, 10), f"{name} (other values)", [])


def test_generated_matches_reference_velocity_terms_only(robot, generated):
    """Gravity off, zero accelerations: only the velocity (centrifugal/Coriolis) terms remain, so
    they are compared on their own scale rather than hidden behind gravity and inertia."""
    name, d = robot
    rng = np.random.default_rng(400 + ROBOTS.index(name))
    ref = ReferenceModel(d, d.values(gravity=[0.0, 0.0, 0.0]))
    model = generated.with_values(gravity=[0.0, 0.0, 0.0])
    states = _states(d, ref.values, rng, 8)
    for s in states:
        s["a"] = np.zeros(3)
        s["dw"] = np.zeros(3)
    _compare(model, ref, d, states, f"{name} (velocity terms only)", [])


def test_generated_batch_matches_reference(robot, generated):
    """The same comparison through one batch call (arrays of N states)."""
    name, d = robot
    rng = np.random.default_rng(300 + ROBOTS.index(name))
    ref = ReferenceModel(d, d.values())
    states = _states(d, ref.values, rng, 12)
    stack = {k: np.array([s[k] for s in states]) for k in ("position", "quaternion", "v", "w", "a", "dw")}
    r = generated.inverse_dynamics(stack["position"], stack["quaternion"], stack["v"], stack["w"],
                                   stack["a"], stack["dw"])
    tau = np.asarray(r.actuator_efforts)
    assert tau.shape == (len(states), len(d.legs))
    for k, s in enumerate(states):
        out = ref.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        assert rel_err(tau[k], out["actuator_efforts"]) < RTOL, (name, k, tau[k], out["actuator_efforts"])
        assert rel_err(np.asarray(r.platform_wrench)[k], out["platform_wrench"]) < RTOL, (name, k)


def test_reference_platform_newton_euler_vs_pinocchio_free_flyer(robot):
    """The reference's platform Newton–Euler equals RNEA of the platform as a free-flyer body."""
    import pinocchio as pin
    name, d = robot
    rng = np.random.default_rng(3)
    ref = ReferenceModel(d, d.values(gravity=random_gravity(rng)))
    p = ref.values.platform
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "platform")
    model.appendBodyToJoint(jid, pin.Inertia(p.mass, np.array(p.com), np.array(p.inertia)), pin.SE3.Identity())
    model.gravity = pin.Motion(ref.values.gravity, np.zeros(3))
    data = model.createData()
    for s in _states(d, ref.values, rng, 5):
        rot = s["rotation"]
        q = np.concatenate([s["position"], s["quaternion"]])
        v_l, w_l = rot.T @ s["v"], rot.T @ s["w"]
        a_l = np.concatenate([rot.T @ s["a"] - np.cross(w_l, v_l), rot.T @ s["dw"]])
        f = pin.rnea(model, data, q, np.concatenate([v_l, w_l]), a_l)
        expected = np.concatenate([rot @ f[:3], rot @ f[3:]])
        got = ref.platform_wrench_newton_euler(s["position"], rot, s["v"], s["w"], s["a"], s["dw"])
        assert rel_err(got, expected) < 1e-12, (name, got, expected)


# ----------------------------------------------------------------------------- full inertias, all forms
def random_body(rng, body):
    """A random rigid body near ``body``: full positive-definite inertia about the CoM (principal
    moments obeying the triangle inequality, random principal axes) and a 3-D CoM offset."""
    mass = body.mass * rng.uniform(0.7, 1.4)
    scale = max(np.trace(body.inertia) / 3.0, 1e-6) * mass / body.mass
    while True:     # every product of inertia clearly non-zero
        a, b = rng.uniform(0.4, 1.0, 2)
        c = rng.uniform(abs(a - b) + 0.05, a + b - 0.05)
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        q *= np.sign(np.linalg.det(q))
        inertia = scale * q @ np.diag([a, b, c]) @ q.T
        if min(abs(inertia[0, 1]), abs(inertia[0, 2]), abs(inertia[1, 2])) > 0.02 * scale:
            break
    assert np.all(np.linalg.eigvalsh(inertia) > 0)
    com = np.asarray(body.com, float) + rng.uniform(-0.03, 0.03, 3)
    return {"mass": float(mass), "com": [float(x) for x in com],
            "inertia": [float(inertia[i, j]) for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))]}


def _form_cases():
    for name in ROBOTS:
        for form in (1, 2, 3):
            slow = name in TEST_ROBOTS and form != 2     # generating those takes tens of seconds
            yield pytest.param(name, form, id=f"{name}-dynpar{form}", marks=[pytest.mark.slow] if slow else [])


@pytest.mark.parametrize("name,form", list(_form_cases()))
def test_random_full_inertias_in_every_parameter_form(name, form):
    """Random full inertias (non-zero products) and 3-D CoMs of every link and the
    platform, in DynPar 1, 2 and 3, against Pinocchio (catches a wrong sign of a product-of-inertia
    or first-moment term, which diagonal inertias and on-axis CoMs cannot)."""
    from pkm_dynamics import load_model

    d = load_definition(ROBOT_PATHS[name])
    rng = np.random.default_rng(500 + 10 * ROBOTS.index(name) + form)
    v0 = d.values()
    links = [random_body(rng, b) for b in v0.links]
    platform = random_body(rng, v0.platform)
    g = random_gravity(rng)
    values = d.values(platform=platform, links=links, gravity=g)
    ref = ReferenceModel(d, values)
    model = load_model(str(ROBOT_PATHS[name]), parameters=form).with_values(platform=platform, links=links,
                                                                            gravity=list(g))
    _compare(model, ref, d, _states(d, values, rng, 6), f"{name} DynPar {form} (random full inertias)", [])
