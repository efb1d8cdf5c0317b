"""Asymmetric PKMs with full-frame legs (robot-definition.md: a leg's own ``chain`` / ``links`` and
``coupling_euler`` on every leg) and passive legs (``active_joint: []``), on a robot outside
config/robots: the 3T0R robot 3RUU_PRPU, three actuated RUU legs and a passive central PRPU leg
that keeps the platform from turning about z. The generated model against the independent
Pinocchio reference (test/pkm_reference: its own frame IK and RNEA on each leg's own chain) and
the power balance (its energies of every body, the passive leg's too), and the C evaluator
(artifact/c/pkm_asym_frame.c), which backend='auto' picks, against the NumPy evaluator."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import IKError, load_model
from pkm_dynamics.artifact import c_kernel
from pkm_dynamics.core.errors import PkmDynamicsError
from pkm_dynamics.definition.load import load_definition
from pkm_dynamics.runtime import native
from definition_edits import problems_of, read_data
from pkm_reference.energy import power_residual
from pkm_reference.pinocchio_reference import ReferenceModel
from pkm_reference.states import Trajectory, random_gravity
from test_asymmetric_c import _args, _deviation
from test_full_frame import _compare, _states
from mujoco_rigid import rigid_limit, soft_impedances

ROBOT = Path(__file__).resolve().parent / "robots" / "asymmetric" / "3RUU_PRPU.yaml"
CENTRAL = 3          # the passive leg (0-based)
RTOL = 1e-9


def _problems(data):
    return problems_of(data, "robots/asym_frame.yaml")


# ---------------------------------------------------------------------------------- definition
def test_definition_reads_a_passive_full_frame_leg():
    d = load_definition(ROBOT)
    assert d.asymmetric and d.full_frame and d.leg_structure_groups() == (0, 0, 0, 1)
    assert d.legs[CENTRAL].active_joints == () and d.legs[CENTRAL].actuator_names == ()
    assert d.n_actuators == 3 == d.dof and not d.redundant
    assert d.actuators == [(0, 0), (1, 0), (2, 0)] and d.actuator_names == ["leg1_q1", "leg2_q1", "leg3_q1"]
    assert d.structure()["legs"][CENTRAL]["active_joint"] == []
    assert [j.type for j in d.leg_chain(CENTRAL)] == ["P", "R", "P", "R", "R"]


def test_passive_leg_rules_with_their_key_paths():
    """A passive leg needs full-frame legs, has no actuator to name, weight or give friction to, and
    the actuators that remain must drive every DOF."""
    data = read_data(ROBOT)
    data["legs"][CENTRAL].update(actuator_name="central", actuator_weights=2.0, friction={"viscous": 0.1})
    problems = _problems(data)
    for key in ("actuator_name", "actuator_weights", "friction"):
        assert any(p.startswith(f"legs[3].{key}: the leg is passive (active_joint: [])") for p in problems), problems
    data = read_data(ROBOT)
    data["legs"][0]["active_joint"] = []
    assert any(p.startswith("legs: the platform has 3 DOF (x, y, z), so it needs at least 3 actuators, got 2")
               for p in _problems(data)), _problems(data)
    plain = read_data(Path("config/robots/3RRR.yaml"))
    plain["legs"].append(dict(plain["legs"][0], active_joint=[]))
    assert any(p.startswith("legs[3].active_joint: an empty list (a passive leg) needs full-frame legs")
               for p in _problems(plain)), _problems(plain)
    assert all(len(p.splitlines()) == 1 for p in _problems(plain))


def test_full_frame_legs_keep_one_joint_layout():
    data = read_data(ROBOT)
    data["legs"][CENTRAL]["chain"].append({"type": "R", "alpha": "pi/2"})
    assert any(p.startswith("legs[3].chain: with coupling_euler every leg has the shared number of chain rows (5)")
               for p in _problems(data)), _problems(data)


# ---------------------------------------------------------------------------------- model
@pytest.fixture(scope="module")
def robot():
    """The definition, its C and NumPy evaluators and the Pinocchio reference, at a random gravity."""
    d = load_definition(ROBOT)
    g = random_gravity(np.random.default_rng(11))
    fast = load_model(str(ROBOT)).with_values(gravity=list(g))
    slow = load_model(str(ROBOT), backend="python").with_values(gravity=list(g))
    values = d.values(gravity=g)
    return d, fast, slow, values, ReferenceModel(d, values)


def _perturbed_central_link(values, link):
    """``values`` with one of the central leg's own links given another (positive definite) inertia."""
    links = list(values.legs[CENTRAL].links)
    b = links[link]
    links[link] = dataclasses.replace(b, inertia=np.asarray(b.inertia) * 4.0 + np.trace(b.inertia) * np.eye(3))
    legs = list(values.legs)
    legs[CENTRAL] = dataclasses.replace(legs[CENTRAL], links=links)
    return dataclasses.replace(values, legs=legs)


def test_against_the_pinocchio_reference(robot):
    d, fast, slow, values, ref = robot
    states = _states(d, values, 8, seed=5)
    worst = max(_compare(m, ref, d, states) for m in (fast, slow))
    print(f"\n{d.name}: max relative deviation from the Pinocchio reference {worst:.2e}")
    assert worst < RTOL


def test_the_reference_sees_the_passive_legs_own_links(robot):
    """The check can fail: with the inertia of the central leg's swing arm (its own link 2, which
    turns about y as the platform moves) perturbed in the reference only, it disagrees."""
    d, fast, _, values, _ = robot
    perturbed = ReferenceModel(d, _perturbed_central_link(values, 1))
    worst = _compare(fast, perturbed, d, _states(d, values, 4, seed=6))
    print(f"\n{d.name}: central arm inertia perturbed in the reference: deviation {worst:.2e}")
    assert worst > 1e3 * RTOL


def test_power_balance(robot):
    """τ_a·q̇_a = d/dt (T + U) with the energies of every body (the passive leg's too)."""
    d, fast, _, values, ref = robot
    traj = Trajectory(values, d.platform_dof, amplitude=0.02, angle=np.radians(5.0), seed=3)
    res = power_residual(fast, ref, traj)
    perturbed = power_residual(fast, ReferenceModel(d, _perturbed_central_link(values, 2)), traj)
    print(f"\n{d.name}: power balance residual {res:.2e}; central telescope inertia perturbed {perturbed:.2e}")
    assert res < 1e-6 and perturbed > 1e-5


def test_terms_regressor_and_forward_dynamics(robot):
    d, fast, _, values, _ = robot
    s = _states(d, values, 1, seed=9)[0]
    r = fast.inverse_dynamics(*_args(s))
    mass, c, grav = fast.dynamics_terms(s["position"], s["quaternion"], s["v"], s["w"])
    assert np.allclose(mass @ s["a"] + c + grav, r.platform_wrench, rtol=1e-10, atol=1e-10)
    y, _ = fast.regressor(*_args(s))
    assert np.allclose(y @ fast.dynamics_parameters(), r.platform_wrench, rtol=1e-10, atol=1e-10)
    f = fast.forward_dynamics(s["position"], s["quaternion"], s["v"], s["w"], r.actuator_efforts)
    assert np.allclose(f.linear_acceleration, s["a"], atol=1e-9)


def test_forward_kinematics_stream_core_and_simulator(robot):
    """The front ends take the model as it is: the PKM's forward kinematics from the three actuator
    positions, the node's stream core and the feedforward simulation."""
    pytest.importorskip("pkm_dynamics.msg", reason="the ROS interfaces (tools/ros_env.sh)")
    from pkm_dynamics.ros.stream_core import InverseDynamicsStream
    from pkm_dynamics.runtime.simulate import Reference, feedforward, simulate, tracking_error

    d, fast, _, values, _ = robot
    s = _states(d, values, 1, seed=4)[0]
    r = fast.inverse_dynamics(*_args(s))
    pos, quat, _ = fast.forward_kinematics(r.actuator_positions)
    assert np.allclose(pos, s["position"], atol=1e-9) and abs(abs(np.dot(quat, s["quaternion"])) - 1) < 1e-12
    sample = tuple(np.concatenate([np.asarray(x, float) for x in _args(s)]))
    out = InverseDynamicsStream(fast).process("base", sample)
    assert np.allclose(out.effort, r.actuator_efforts, rtol=1e-12, atol=1e-12) and len(out.effort) == 3
    ref = Reference(fast, 0.1, dt=0.002)
    res = simulate(fast, ref.initial_state(), feedforward(fast, ref), 0.1, 0.002)
    err_p, err_r = tracking_error(res, ref)
    assert res.completed and err_p.max() <= 1e-6 and err_r.max() <= 1e-9


# ---------------------------------------------------------------------------------- C evaluator
def test_auto_picks_the_c_evaluator_with_the_same_home(robot):
    d, fast, slow, _, _ = robot
    assert fast.backend == "c" and fast.backend_reason is None and slow.backend == "python"
    assert np.allclose(fast._home_solution, slow._home_solution, atol=1e-12)
    assert [s.branch for s in fast._solvers] == [s.branch for s in slow._solvers]
    geometry = list(fast._native._g)
    assert len(geometry) == c_kernel.asymmetric_frame_geometry_size(4, 5, 4)
    # each view carries its own leg's chain rows (gamma b alpha d theta r): the central leg's row 2
    # has d = 0 and row 4 alpha = -pi/2, leg 1's (RUU) d = l1 and alpha = 0
    stride, chain = len(geometry) // 4, 15 * 4
    view = geometry[CENTRAL * stride:(CENTRAL + 1) * stride]
    assert view[chain + 6 * 1 + 3] == 0.0 and geometry[chain + 6 * 1 + 3] == 0.25
    assert view[chain + 6 * 3 + 2] == pytest.approx(-np.pi / 2) and geometry[chain + 6 * 3 + 2] == 0.0
    assert geometry[stride - 1] == 0.0 and view[-1] == CENTRAL                 # G_LEG
    assert "static const int ACTLEG[3] = {0, 1, 2};" in (Path(fast.model_path) / "model_functions.c").read_text()


def test_single_states_and_batches_agree_with_numpy(robot):
    d, fast, slow, values, _ = robot
    states = _states(d, values, 10, seed=23)
    fast_data, slow_data = fast.create_data(), slow.create_data()
    singles, worst = [], 0.0
    for s in states:                 # warm-started along, each from the previous solution
        singles.append(slow.inverse_dynamics(*_args(s), data=slow_data))
        worst = max(worst, _deviation(fast.inverse_dynamics(*_args(s), data=fast_data), singles[-1]))
    stack = [np.array([s[k] for s in states]) for k in ("position", "quaternion", "v", "w", "a", "dw")]
    batch = fast.inverse_dynamics(*stack, data=fast.create_data())
    for k, one in enumerate(singles):
        worst = max(worst, _deviation(batch, one, k))
    print(f"\n{d.name}: C against NumPy evaluator: max relative deviation {worst:.2e}")
    assert worst < 1e-12


def test_errors_are_those_of_the_numpy_evaluator(robot):
    """Out of reach: the same exception from both evaluators, naming a leg."""
    _, fast, slow, _, _ = robot
    zero = np.zeros(3)
    far = (fast.home_position + [0.0, 0.0, -2.0], fast.home_quaternion, zero, zero, zero, zero)
    errors = []
    for m in (fast, slow):
        with pytest.raises(PkmDynamicsError) as exc:
            m.inverse_dynamics(*far)
        errors.append(exc.value)
    assert all(isinstance(e, IKError) for e in errors), errors
    assert str(errors[0]).split(":")[0] == str(errors[1]).split(":")[0]


def test_a_view_runs_its_own_legs_chain(robot):
    """The check can fail: the central leg's view marked as leg 1's (G_LEG) runs the RUU's joint
    types on the central leg's rows, and the state is no longer the NumPy evaluator's."""
    d, fast, slow, values, _ = robot
    g = list(fast._native._g)
    stride = len(g) // 4
    g[(CENTRAL + 1) * stride - 1] = 0.0
    other = native.NativeEvaluator(fast._native.lib, fast._params, g, fast._options(), 3, 4, 4, fast._solvers,
                                   d.n_chain_joints, d.n_actuators)
    s = _states(d, values, 1, seed=5)[0]
    ws = other.workspace(fast._home_solution)
    native.pack_state(ws.state, 0, *np.eye(3).ravel(), *np.zeros(12), *s["position"])
    try:
        other.evaluate(ws)
    except PkmDynamicsError:
        return
    want = slow.inverse_dynamics(s["position"], fast.home_quaternion, *[np.zeros(3)] * 4)
    assert not np.allclose(ws.out_array[:3], want.actuator_efforts, rtol=1e-6)


def test_evaluator_compiles_alone_without_warnings(robot, tmp_path):
    """pkm_asym_frame.c around the kernel and pkm_frame.c compiles on its own (this robot's layout) as
    strict C99 with -Wall -Wextra -Werror, the model's C file holds its text, and another layout is
    refused in one line."""
    from test_c_sources import compile_alone, outside_definition

    d, fast, _, _, _ = robot
    layout = c_kernel.layout_defines(d)
    assert "LEG_JTYPE[4][5]" in layout and "#define NQ 5" in layout and "#define G_STRIDE" in layout
    proc = compile_alone("pkm_asym_frame.c", layout, tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    text = c_kernel.kernel_text(d)
    assert text.startswith(c_kernel.asymmetric_leg_ik(d)) and c_kernel.KERNEL in text and c_kernel.FRAME_KERNEL in text
    assert text.endswith(c_kernel.ASYMMETRIC_FRAME_AFTER) and "#include" not in text
    assert c_kernel.ASYMMETRIC_FRAME_AFTER in (Path(fast.model_path) / "model_functions.c").read_text()
    proc = compile_alone("pkm_asym_frame.c", c_kernel.layout_defines(outside_definition()), tmp_path)
    assert proc.returncode != 0 and "define the asymmetric full-frame layout" in proc.stderr, proc.stderr[-2000:]


def test_mujoco_through_the_mjcf_export(robot, tmp_path):
    """MuJoCo (soft constraints at their stiffest, extrapolated to rigid ones as in test_mujoco.py)
    accelerates the platform as commanded under this model's efforts, the passive leg welded to the
    platform as the others."""
    mujoco = pytest.importorskip("mujoco")
    from pkm_dynamics.export.mjcf import export_mjcf, SOLVER
    from pkm_dynamics.kinematics.trajectory import random_states
    from test_mujoco import _mujoco_acceleration

    _, model, _, _, _ = robot
    mm = mujoco.MjModel.from_xml_path(str(export_mjcf(model.definition, model.values, tmp_path)))
    md = mujoco.MjData(mm)
    st = random_states(model.definition, model.values, n=4, rng=7)
    assert mm.nu == 3

    def accel(x, res, impedance):
        return _mujoco_acceleration(mm, md, model, x, res, impedance)

    d_stiff, d_soft = soft_impedances(SOLVER)
    rigid = []
    for k in range(4):
        x = [a[k] for a in st.arrays()]
        res = model.inverse_dynamics(*x)
        a_rigid = rigid_limit(accel(x, res, d_stiff), accel(x, res, d_soft), d_stiff, d_soft)
        want = np.concatenate(x[4:])
        rigid.append(np.linalg.norm(a_rigid - want) / np.linalg.norm(want))
    print(f"\nMUJOCO {model.name}: platform acceleration rel. error extrapolated to rigid constraints {max(rigid):.3g}")
    assert max(rigid) <= 1e-5


def test_c_and_matlab_exports_refuse_in_one_line(tmp_path):
    from pkm_dynamics.export import export
    from pkm_dynamics.export.errors import ExportError

    for lang in ("c", "matlab"):
        with pytest.raises(ExportError) as exc:
            export(str(ROBOT), lang, tmp_path / lang)
        assert str(exc.value).startswith(f"asym_3RUU_PRPU: --lang {lang} of asymmetric PKMs with full-frame legs")
        assert len(str(exc.value).splitlines()) == 1


@pytest.mark.slow
@pytest.mark.parametrize("form", [1, 3])
def test_dynpar_1_and_3_against_the_pinocchio_reference(form):
    """DynPar 1 (the central leg's own links in mass, CoM, inertia about the CoM) and DynPar 3 (base
    parameters over the shared and the central leg's own link columns) give the reference's efforts."""
    import warnings

    d = load_definition(ROBOT)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = load_model(str(ROBOT), parameters=form)
    assert model.backend == "c"
    values = d.values()
    worst = _compare(model, ReferenceModel(d, values), d, _states(d, values, 5, seed=3))
    assert worst < RTOL
    if form == 3:
        base = model.info["base_parameters"]
        assert base["of"] == 90 and 0 < base["count"] < 90


@pytest.mark.slow
def test_constraint_and_newton_euler_projections():
    """The two reference projections (generator/methods: the six-row closure of the last frame with
    each leg structure's own frame rotation, the recursive Newton–Euler of each leg's own whole
    chain; the passive leg with no row of J and no tree effort) give the main model's and the
    Pinocchio reference's efforts; with the central arm's inertia perturbed in a method's values
    only, the reference disagrees (the comparison can fail)."""
    from pkm_dynamics.generator import methods

    d = load_definition(ROBOT)
    g = random_gravity(np.random.default_rng(23))
    model = load_model(str(ROBOT)).with_values(gravity=list(g))
    values = d.values(gravity=g)
    ref = ReferenceModel(d, values)
    perturbed = _perturbed_central_link(values, 1)
    for s in _states(d, values, 4, seed=7):
        o = ref.inverse_dynamics(*_args(s))
        want, main = o["actuator_efforts"], model.inverse_dynamics(*_args(s)).actuator_efforts
        for method in ("constraint", "newton_euler"):
            kw = dict(leg_joint_positions=o["leg_joint_positions"], terms=method == "constraint")
            tau = methods.evaluate_method(d, values, method, *_args(s), **kw)
            assert np.max(np.abs(tau - want)) <= RTOL * np.max(np.abs(want)), method
            assert np.max(np.abs(tau - main)) <= RTOL * np.max(np.abs(main)), method
            off = methods.evaluate_method(d, perturbed, method, *_args(s), **kw)
            assert np.max(np.abs(off - want)) > 1e3 * RTOL * np.max(np.abs(want)), method
