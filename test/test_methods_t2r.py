"""The two reference projections of a 3T2R platform (robot-definition.md, "3T2R platforms"): the
rotation about the tool axis is fixed by the legs, each method eliminates it in its own coordinates
(generator/methods/dependent.py: the constraint method's Euler angle φ3, the Newton–Euler method's
ω·z).

On the 5-RRRPR test robot (outside config/robots), at states of the independent reference's loop
closure (test/pkm_reference/tool_axis_reference.py: scipy least squares over all legs and the
torsion, finite-difference rates, Pinocchio RNEA, the legs' constraint reaction instead of any
projection) with a random gravity direction:
- ``constraint``, ``newton_euler``, the main (abdellatif) model and the reference give the same
  actuator efforts (≤ 1e-9 relative);
- the comparison can fail: the strut's inertia perturbed in a method's values only, or the
  dependent rate and acceleration dropped from a method, and the reference disagrees far beyond
  the tolerance.
Generation times and operation counts are printed (run with ``-s``).
"""

from pathlib import Path
import time

import numpy as np
from pkm_reference.tool_axis_reference import ToolAxisReference
import pytest

from pkm_dynamics import ArtifactError
from pkm_dynamics.core.errors import StateError
from pkm_dynamics.core.rotations import matrix_to_quaternion
from pkm_dynamics.definition.load import load_definition
from pkm_dynamics.generator import methods
from pkm_dynamics.generator.methods import dependent as method_dependent
from test_tool_axis import reference_setup

ROBOT = Path(__file__).resolve().parent / "robots" / "t2r" / "5RRRPR.yaml"
EXTRA_LINK = 3          # the strut (body 4): beyond the three bodies Job 2018's restriction allows
RTOL = 1e-9
METHODS = ("constraint", "newton_euler")
# The constraint method's coordinates: the robot's own convention yxz gives R = Ry(φ1) Rx(φ2) Rz(φ3)
# with φ3 ≡ 0 on this robot (its legs keep x_P ⟂ y_0), so the dependent φ3 would not move; in xyz it
# does (R = Ry(b) Rx(a) is no Rx Ry), which is what the fast test needs. The robot's own convention
# is in the slow test.
EULER = "xyz"


def rel_err(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.fixture(scope="module")
def robot():
    """Definition, main model (random gravity), values, closed reference states with the reference's
    efforts; each method generated once (times and op counts printed)."""
    d, model, values, ref, traj = reference_setup(31)
    states = []
    for t in (0.0, 0.6, 1.2):
        s = ref.state(traj, t)
        states.append((s, ref.inverse_dynamics_closed(s)["actuator_efforts"]))
    for method in METHODS:
        t0 = time.perf_counter()
        module = methods.load_method(d, method, euler=EULER if method == "constraint" else None)
        counts = {k: v["weighted"] for k, v in module.operation_counts.items() if isinstance(v, dict)}
        print(f"\n{d.name} {method}: generation {time.perf_counter() - t0:.1f} s, weighted ops {counts}")
    return d, model, values, states


def method_efforts(d, values, method, s, euler=EULER):
    """τ_a of ``method`` at the closed reference state ``s``: its closed orientation and all chain
    joints, the tool axis' motion ω_in, ω̇_in as the main model takes it."""
    return methods.evaluate_method(d, values, method, s["position"], matrix_to_quaternion(s["rotation"]), s["v"],
                                   s["w_in"], s["a"], s["dw_in"], leg_joint_positions=s["q"],
                                   euler=euler if method == "constraint" else None)


def test_both_methods_agree_with_the_main_model_and_the_reference(robot):
    d, model, values, states = robot
    worst, dependent = {}, 0.0
    for s, reference in states:
        tau = {m: method_efforts(d, model.values, m, s) for m in METHODS}
        tau["abdellatif"] = model.inverse_dynamics(s["position"], matrix_to_quaternion(s["rotation_in"]), s["v"],
                                                   s["w_in"], s["a"], s["dw_in"]).actuator_efforts
        tau["reference"] = reference
        for a, b in [("constraint", "newton_euler"), ("constraint", "abdellatif"), ("newton_euler", "abdellatif"),
                     ("constraint", "reference"), ("newton_euler", "reference")]:
            worst[a, b] = max(worst.get((a, b), 0.0), rel_err(tau[a], tau[b]))
        dependent = max(dependent, abs(s["torsion"]), abs(s["w"] @ s["rotation"][:, 2]) / np.linalg.norm(s["w"]))
    print(f"\n{d.name}: max relative deviations " + ", ".join(f"{a}/{b} {e:.1e}" for (a, b), e in worst.items()))
    assert all(e <= RTOL for e in worst.values()), worst
    assert dependent > 1e-3          # the states have a torsion and a dependent rate far from zero


def test_the_reference_sees_each_methods_strut_inertia(robot):
    d, model, values, states = robot
    b = values.links[EXTRA_LINK]
    links = [None] * len(values.links)
    links[EXTRA_LINK] = {"inertia": (np.asarray(b.inertia) * 4.0 + np.trace(b.inertia) * np.eye(3)).tolist()}
    perturbed = model.with_values(links=links).values
    for method in METHODS:
        worst = max(rel_err(method_efforts(d, perturbed, method, s), reference) for s, reference in states[:2])
        print(f"\n{d.name} {method}: strut inertia perturbed: deviation {worst:.2e}")
        assert worst > 1e3 * RTOL, (method, worst)


def test_the_reference_sees_the_dependent_rate(robot, monkeypatch):
    """With the dependent rate (ℓ) and acceleration (β) dropped, each method is far off: the
    elimination of the rotation about the tool axis is what the agreement rests on."""
    d, model, values, states = robot
    original = method_dependent.DependentCoordinate.__init__

    def without_dependent_rate(self, projectors, matrices):
        original(self, projectors, matrices)
        self.twist_map[-1, :] = 0.0
        self.columns = [0.0 * c for c in self.columns]

    monkeypatch.setattr(method_dependent.DependentCoordinate, "__init__", without_dependent_rate)
    for method in METHODS:
        worst = max(rel_err(method_efforts(d, model.values, method, s), reference) for s, reference in states[:2])
        print(f"\n{d.name} {method}: dependent rate and acceleration dropped: deviation {worst:.2e}")
        assert worst > 1e3 * RTOL, (method, worst)


def test_a_rate_along_the_tool_axis_is_refused(robot):
    """As by the main model: the component of ω, ω̇ along the tool axis is the dependent one."""
    d, model, values, states = robot
    s = states[0][0]
    z = s["rotation"][:, 2]
    for method in METHODS:
        for key, name in (("w_in", "angular_velocity"), ("dw_in", "angular_acceleration")):
            bad = dict(s, **{key: s[key] + 1e-6 * z})
            with pytest.raises(StateError, match=f"{name} has .* along the tool axis z of the orientation"):
                method_efforts(d, model.values, method, bad)


def test_the_constraint_method_needs_the_tool_axis_last():
    """φ3 must be the rotation about the tool axis: a convention whose last axis is not z is refused
    in one line, before any generation."""
    d = load_definition(ROBOT)
    t0 = time.perf_counter()
    with pytest.raises(ArtifactError, match=r"RRRPR5_t2r: the constraint projection of a 3T2R platform needs an "
                                            r"Euler convention whose last rotation is about z") as exc:
        methods.generate_method(d, "constraint", euler="zyx")
    assert "\n" not in str(exc.value) and time.perf_counter() - t0 < 1.0


@pytest.mark.slow
def test_the_robots_own_convention_and_the_lagrange_terms(robot):
    """In the robot's convention (yxz: φ3 ≡ 0 here, the elimination still runs) the constraint method
    agrees with the reference, and its M, c, g of the five free coordinates (eq. 3.27–3.29, φ3
    eliminated) give the reference's efforts with M symmetric positive definite; J maps the free
    rates to the reference's actuator rates."""
    d, model, values, states = robot
    worst = 0.0
    for s, reference in states:
        args = (s["position"], matrix_to_quaternion(s["rotation"]), s["v"], s["w_in"])
        worst = max(worst, rel_err(method_efforts(d, model.values, "constraint", s, euler=d.euler), reference))
        for euler in (d.euler, EULER):
            mass, c, g, jac = methods.dependent_terms(d, model.values, *args, leg_joint_positions=s["q"], euler=euler)
            x = methods.minimal_state(d, s["position"], args[1], s["v"], s["w"], s["a"], s["dw"], euler)
            assert np.allclose(mass, mass.T, rtol=1e-12, atol=1e-12 * np.abs(mass).max())
            assert np.all(np.linalg.eigvalsh(mass) > 0)
            tau = np.linalg.solve(jac.T, mass @ np.array(x[12:17]) + c + g)
            rates = ToolAxisReference(d, values).inverse_dynamics_closed(s)["actuator_velocities"]
            worst = max(worst, rel_err(tau, reference), rel_err(jac @ np.array(x[6:11]), rates))
    print(f"\n{d.name} constraint ({d.euler}; M, c, g): max relative deviation {worst:.2e}")
    assert worst <= RTOL


@pytest.mark.slow
def test_the_report_lists_both_methods_of_a_3t2r_robot():
    from pkm_dynamics.generator.report import build_report

    text = build_report([str(ROBOT)], forms=(2,))
    for method in METHODS:
        row = [line for line in text.splitlines() if line.startswith(f"| {method} | DynPar 2 |")]
        assert len(row) == 1 and "not supported" not in row[0], row
        assert int(row[0].split("|")[3]) > 0
