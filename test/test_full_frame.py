"""Full-frame legs (robot-definition.md "Extensions beyond the method restriction", coupling_euler):
the definition checks, and the generated model of two robots outside config/robots checked against
the independent Pinocchio reference (test/pkm_reference, its own frame IK and RNEA on the whole
leg chain) and against the power balance, on random IK-consistent states."""

import copy
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

from pkm_dynamics import load_model
from pkm_dynamics.artifact import c_kernel
from pkm_dynamics.core.errors import (DefinitionError, IKError, OutsideLimitsError, PkmDynamicsError,
                                      SingularityError, StateError)
from pkm_dynamics.runtime import native
from pkm_dynamics.definition.load import load_definition
from definition_edits import load_data, problems_of, read_data
from pkm_reference.energy import power_residual
from pkm_reference.pinocchio_reference import ReferenceModel
from pkm_reference.states import Trajectory, random_gravity, random_state
from mujoco_rigid import rigid_limit, soft_impedances

ROBOTS = Path(__file__).resolve().parent / "robots" / "full_frame"
SCHOENFLIES = ROBOTS / "4RUU.yaml"
HEXAPOD = ROBOTS / "6RRRRRR.yaml"
# the links the method's restriction leaves out: the universal-joint crosses at the platform
# (4-RUU body 4) and the two wrist links (6-RRRRRR bodies 4 and 5)
EXTRA_LINKS = {"4RUU": [3], "6RRRRRR": [3, 4]}
RTOL = 1e-9


def _data(path=SCHOENFLIES):
    return read_data(path)


def _load(data):
    return load_data(data, "robots/T4RUU.yaml")


def _problems(data):
    return problems_of(data, "robots/T4RUU.yaml")


def test_definition_reads_coupling_euler():
    d = _load(_data())
    assert d.full_frame and d.n_leg_joints == 4 and d.n_chain_joints == 5
    r = d.values().legs[1].coupling_rotation
    assert np.allclose(r, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)      # zyx [pi/2, 0, 0]
    plain = load_definition("config/robots/delta.yaml")
    assert not plain.full_frame and "coupling_frame" not in plain.structure()


def test_coupling_euler_on_every_leg_or_none():
    data = _data()
    del data["legs"][2]["coupling_euler"]
    assert any(p.startswith("legs[2].coupling_euler: missing") for p in _problems(data)), _problems(data)


def test_without_coupling_euler_the_restriction_holds():
    data = _data()
    for leg in data["legs"]:
        del leg["coupling_euler"]
    assert any(p.startswith("coupling_joint: method restriction (Job 2018, §5.5.1)") for p in _problems(data))


def test_coupling_rows_must_pass_through_the_coupling_point():
    data = _data()
    data["chain"][4]["d"] = 0.01
    data["chain"][4]["type"] = "P"
    problems = _problems(data)
    assert any(p.startswith("chain[4].d: with coupling_euler the rows from the coupling joint (5) on must have "
                            "b = d = r = 0") for p in problems), problems
    assert any(p.startswith("chain[4].type: with coupling_euler") for p in problems), problems


def test_seed_and_angles_checked_with_key_paths():
    data = _data()
    data["legs"][0]["ik_seed"] = [0.1, 0.2, 0.3]
    data["legs"][1]["coupling_euler"] = [0, "foo", 0]
    problems = _problems(data)
    assert any(p.startswith("legs[0].ik_seed: expected coupling_joint-1 = 4 numbers (joints 1 .. 4) or all 5 chain "
                            "joints, got 3") for p in problems), problems
    assert any(p.startswith("legs[1].coupling_euler[1]: unknown name") for p in problems), problems
    seed_of_leg_joints = _data()
    for leg in seed_of_leg_joints["legs"]:
        leg["ik_seed"] = leg["ik_seed"][:4]
    _load(seed_of_leg_joints)


# The hexapod's generation takes minutes (20 000 weighted operations in τ_s): its checks are slow ones.
@pytest.fixture(scope="module", params=[SCHOENFLIES, pytest.param(HEXAPOD, marks=pytest.mark.slow)],
                ids=lambda p: p.stem)
def robot(request):
    d = load_definition(request.param)
    g = random_gravity(np.random.default_rng(11))
    model = load_model(str(request.param)).with_values(gravity=list(g))      # the C evaluator (checked below)
    return request.param.stem, d, model, g


def _compare(model, ref, d, states):
    """Max relative deviation of efforts, wrench, leg motion and J_s^qa from the reference."""
    m = d.n_leg_joints
    worst = 0.0
    for s in states:
        o = ref.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        r = model.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        assert np.max(np.abs(o["leg_joint_torques"][:, m:])) < 1e-12     # massless coupling rows
        for ours, theirs in ((r.actuator_efforts, o["actuator_efforts"]), (r.platform_wrench, o["platform_wrench"]),
                             (r.leg_joint_positions, o["leg_joint_positions"][:, :m]),
                             (r.leg_joint_velocities, o["leg_joint_velocities"][:, :m]),
                             (r.leg_joint_accelerations, o["leg_joint_accelerations"][:, :m]),
                             (r.inverse_jacobian, o["inverse_jacobian"])):
            worst = max(worst, float(np.max(np.abs(ours - theirs)) / np.max(np.abs(theirs))))
    return worst


def _states(d, values, n=12, seed=5):
    rng = np.random.default_rng(seed)
    return [random_state(values, d.platform_dof, rng) for _ in range(n)]


def test_against_the_pinocchio_reference(robot):
    name, d, model, g = robot
    values = d.values(gravity=g)
    worst = _compare(model, ReferenceModel(d, values), d, _states(d, values))
    print(f"\n{name}: max relative deviation from the Pinocchio reference {worst:.2e}")
    assert worst < RTOL


def _perturbed_links(values, indices):
    """Link overrides with the inertia of ``indices`` scaled and tilted (still positive definite)."""
    out = [None] * len(values.links)
    for k in indices:
        b = values.links[k]
        out[k] = {"inertia": (np.asarray(b.inertia) * 4.0 + np.trace(b.inertia) * np.eye(3)).tolist()}
    return out


def test_the_reference_sees_the_extra_links(robot):
    """The check can fail: with the extra links' inertia perturbed in the model only, the reference
    disagrees far beyond the tolerance."""
    name, d, model, g = robot
    values = d.values(gravity=g)
    perturbed = model.with_values(links=_perturbed_links(values, EXTRA_LINKS[name]))
    worst = _compare(perturbed, ReferenceModel(d, values), d, _states(d, values, n=4))
    print(f"\n{name}: extra links' inertia perturbed: deviation {worst:.2e}")
    assert worst > 1e3 * RTOL


def test_power_balance(robot):
    """τ_a·q̇_a = d/dt (T + U) (Pinocchio energies of the whole leg chains and the platform)."""
    name, d, model, g = robot
    values = d.values(gravity=g)
    ref = ReferenceModel(d, values)
    traj = Trajectory(values, d.platform_dof, amplitude=0.02, angle=np.radians(5.0), seed=3)
    res = power_residual(model, ref, traj)
    perturbed = power_residual(model.with_values(links=_perturbed_links(values, EXTRA_LINKS[name])), ref, traj)
    print(f"\n{name}: power balance residual {res:.2e}; with the extra links' inertia perturbed {perturbed:.2e}")
    assert res < 1e-6
    assert perturbed > 1e-5      # the balance sees the extra links too


def test_terms_and_regressor_agree_with_the_wrench(robot):
    name, d, model, g = robot
    s = _states(d, d.values(gravity=g), n=1, seed=9)[0]
    r = model.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
    mass, c, grav = model.dynamics_terms(s["position"], s["quaternion"], s["v"], s["w"])
    sdd = np.concatenate([s["a"], s["dw"]])[[("x", "y", "z", "rx", "ry", "rz").index(a) for a in d.platform_dof]]
    assert np.allclose(mass @ sdd + c + grav, r.platform_wrench, rtol=1e-10, atol=1e-10)
    y, _ = model.regressor(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
    assert np.allclose(y @ model.dynamics_parameters(), r.platform_wrench, rtol=1e-10, atol=1e-10)


def test_forward_dynamics_inverts_the_inverse_dynamics(robot):
    name, d, model, g = robot
    s = _states(d, d.values(gravity=g), n=1, seed=17)[0]
    r = model.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
    f = model.forward_dynamics(s["position"], s["quaternion"], s["v"], s["w"], r.actuator_efforts)
    assert np.allclose(f.linear_acceleration, s["a"], atol=1e-9)
    assert np.allclose(f.angular_acceleration, s["dw"], atol=1e-9)


def test_batch_equals_single_states(robot):
    name, d, model, g = robot
    states = _states(d, d.values(gravity=g), n=3, seed=13)
    stack = {k: np.array([s[k] for s in states]) for k in ("position", "quaternion", "v", "w", "a", "dw")}
    batch = model.inverse_dynamics(stack["position"], stack["quaternion"], stack["v"], stack["w"], stack["a"],
                                   stack["dw"])
    for k, s in enumerate(states):
        one = model.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        assert np.allclose(batch.actuator_efforts[k], one.actuator_efforts, rtol=1e-10, atol=1e-12)


def _numpy_twin(model, path):
    """The same artifact and values on the NumPy evaluator."""
    return load_model(str(path), backend="python").with_values(gravity=list(model.values.gravity))


def _agreement(a, b):
    return max(float(np.max(np.abs(getattr(a, f) - getattr(b, f))) / max(1e-300, np.max(np.abs(getattr(b, f)))))
               for f in ("actuator_efforts", "actuator_positions", "actuator_velocities", "platform_wrench",
                         "leg_joint_positions", "leg_joint_velocities", "leg_joint_accelerations", "inverse_jacobian"))


def _row(field, k):
    """State k of a batch result's field (an array); a field that is not per state (None, a flag) as it is."""
    return field[k] if isinstance(field, np.ndarray) else field


def test_c_evaluator_agrees_with_the_numpy_evaluator(robot):
    """backend='auto' runs the C evaluator (pkm_frame.c) on full-frame legs; single states (warm-started
    along), a batch and the terms after it agree with the NumPy evaluator to 1e-12 (the Pinocchio
    checks above run on the C evaluator)."""
    name, d, model, g = robot
    slow = _numpy_twin(model, SCHOENFLIES if name == "4RUU" else HEXAPOD)
    assert model.backend == "c" and model.backend_reason is None and slow.backend == "python"
    assert np.allclose(model._home_solution, slow._home_solution, atol=1e-12)
    assert [s.branch for s in model._solvers] == [s.branch for s in slow._solvers]
    states = _states(d, d.values(gravity=g), n=6, seed=21)
    fast_data, slow_data = model.create_data(), slow.create_data()
    worst, singles = 0.0, []
    for s in states:
        x = (s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        singles.append(slow.inverse_dynamics(*x, data=slow_data))
        worst = max(worst, _agreement(model.inverse_dynamics(*x, data=fast_data), singles[-1]))
    assert np.allclose(np.concatenate(fast_data.q), np.concatenate(slow_data.q), atol=1e-12)
    # the C batch warm-starts each state from the previous one, as these single states did
    stack = [np.array([s[k] for s in states]) for k in ("position", "quaternion", "v", "w", "a", "dw")]
    batch = model.inverse_dynamics(*stack, data=model.create_data())
    for k, one in enumerate(singles):
        worst = max(worst, _agreement(type(one)(**{f: _row(getattr(batch, f), k) for f in one.__dataclass_fields__}), one))
    terms = [t.dynamics_terms(stack[0][0], stack[1][0], stack[2][0], stack[3][0], data=dd)
             for t, dd in ((model, fast_data), (slow, slow_data))]       # the Python IK from the C warm start
    for ours, theirs in zip(*terms):
        assert np.allclose(ours, theirs, rtol=1e-12, atol=1e-12)
    print(f"\n{name}: C against NumPy evaluator: max relative deviation {worst:.2e}")
    assert worst < 1e-12


def _errors(models, call):
    """(type, message) of the error ``call(model)`` raises on each model."""
    out = []
    for m in models:
        with pytest.raises(PkmDynamicsError) as exc:
            call(m)
        out.append((type(exc.value), str(exc.value)))
    return out


def test_c_evaluator_errors_are_those_of_the_numpy_evaluator(tmp_path):
    """IK failure, another assembly mode, a singular leg frame Jacobian, the joint limits and a
    non-finite input: the same exception and reason from both evaluators (4-RUU)."""
    fast = load_model(str(SCHOENFLIES))
    slow = load_model(str(SCHOENFLIES), backend="python")
    home = (fast.home_position, fast.home_quaternion, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
    far = (fast.home_position + [0.0, 0.0, -1.0],) + home[1:]
    (t1, m1), (t2, m2) = _errors((fast, slow), lambda m: m.inverse_dynamics(*far))
    assert t1 is t2 is IKError and "leg 1: inverse kinematics did not converge" in m1 and "did not converge" in m2
    (t1, m1), (t2, m2) = _errors((fast, slow), lambda m: m.inverse_dynamics(*((home[0] * 1e200,) + home[1:])))
    assert t1 is t2 is StateError and "non-finite" in m1 and "non-finite" in m2
    stiff = [load_model(str(SCHOENFLIES), backend=b, max_condition=1.5) for b in ("c", "python")]
    (t1, m1), (t2, m2) = _errors(stiff, lambda m: m.inverse_dynamics(*home))
    assert t1 is t2 is SingularityError and m1.startswith("leg 1: leg ") and m2.startswith("leg 1: leg frame Jacobian")
    # another assembly mode: the home branch of leg 1 flipped (the elbow bit), in G and in the solver
    flipped = fast._native.solvers[0].with_home(fast._native.solvers[0].home, fast._native.solvers[0].branch ^ 1)
    g = list(fast._native._g)
    g[c_kernel.frame_branch_offset(4, 5, 4)] = float(flipped.branch)
    other = native.NativeEvaluator(fast._native.lib, fast._params, g, fast._options(), 4, 4, 4,
                                   (flipped,) + fast._solvers[1:], 5)
    ws = other.workspace(fast._home_solution)
    native.pack_state(ws.state, 0, *np.eye(3).ravel(), *np.zeros(12), *fast.home_position)
    with pytest.raises(IKError) as exc:
        other.evaluate(ws)
    target = flipped.target(fast.home_position, np.eye(3))
    with pytest.raises(IKError) as py_exc:
        flipped.solve(target, flipped.home)
    assert str(exc.value) == str(py_exc.value) and "the elbow 1-2 differs" in str(exc.value)
    # joint 2 limited around home: a state 2 cm away leaves it
    data = _data()
    q2 = [q[1] for q in fast._home_solution]
    data["chain"][1]["limits"] = [min(q2) - 0.01, max(q2) + 0.01]
    path = tmp_path / "4RUU.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    limited = [load_model(str(path), backend=b) for b in ("c", "python")]
    moved = (fast.home_position + [0.02, 0.0, 0.0],) + home[1:]
    (t1, m1), (t2, m2) = _errors(limited, lambda m: m.inverse_dynamics(*moved))
    assert t1 is t2 is OutsideLimitsError and m1 == m2 and "joint 2 angle" in m1, (m1, m2)


def test_the_assembly_mode_of_ik_seed_is_kept():
    """A start in the other elbow at home lands back in the mode of ik_seed (one retry from home),
    as for the coupling-point IK."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = load_model(str(SCHOENFLIES))
    solver = model._solvers[0]
    home = solver.home
    target = solver.target(model.home_position, model.values.home_rotation)
    other = copy.copy(home)
    other[1] = -home[1]          # the mirrored elbow of the planar R-R part
    q, _ = solver.solve(target, other)
    assert np.allclose(q, home, atol=1e-9)
    data = model.create_data()          # the C evaluator (pkm_frame.c) from the same start
    data.q = [other] + data.q[1:]
    r = model.inverse_dynamics(model.home_position, model.home_quaternion, data=data)
    assert model.backend == "c" and np.allclose(r.leg_joint_positions[0], home[:4], atol=1e-9)
    assert solver.elbows == [0] and solver.pairs == [1]         # the planar R-R elbow, the lower cross
    flipped = copy.copy(solver)
    flipped.branch = solver.branch ^ 1
    with pytest.raises(Exception, match="another assembly mode"):
        flipped.solve(target, home)


def test_mjcf_refuses_a_universal_coupling():
    from pkm_dynamics.export.mjcf import mjcf_text

    data = _data()
    data["chain"].append({"type": "R", "alpha": "pi/2"})     # a universal coupling (rows 5, 6)
    for leg in data["legs"]:
        leg["ik_seed"] = leg["ik_seed"][:4]
    with pytest.raises(DefinitionError, match="a universal coupling of full-frame legs"):
        mjcf_text(_load(data))


def _mujoco_error(mm, md, model, ref, states):
    """Max relative platform-acceleration error of MuJoCo under our efforts, extrapolated to rigid
    constraints (two impedances, as test_mujoco.py), and the raw one."""
    import mujoco

    from pkm_dynamics.export.mjcf import SOLVER, platform_acceleration, qpos_qvel

    d_stiff, d_soft = soft_impedances(SOLVER)
    m, raw, rigid = model.definition.n_leg_joints, [], []
    for x in states:
        res = model.inverse_dynamics(*x)
        o = ref.inverse_dynamics(*x)
        acc = []
        for impedance in (d_stiff, d_soft):
            mm.eq_solimp[:, 0:2] = impedance
            md.qpos[:], md.qvel[:] = qpos_qvel(mm, model.definition, model.values, x[0], x[1], x[2], x[3],
                                               o["leg_joint_positions"][:, :m], o["leg_joint_velocities"][:, :m])
            md.ctrl[:] = res.actuator_efforts
            mujoco.mj_forward(mm, md)
            acc.append(np.concatenate(platform_acceleration(mm, md, model.definition)))
        a_rigid = rigid_limit(acc[0], acc[1], d_stiff, d_soft)
        want = np.concatenate(x[4:])
        raw.append(np.linalg.norm(acc[0] - want) / np.linalg.norm(want))
        rigid.append(np.linalg.norm(a_rigid - want) / np.linalg.norm(want))
    mm.eq_solimp[:, 0:2] = d_stiff
    return max(rigid), max(raw)


def test_mujoco_under_our_efforts(robot, tmp_path):
    """MuJoCo on the exported MJCF (the coupling row a revolute joint: two connects on its axis)
    reaches the platform acceleration our efforts are for; with the extra links' inertia perturbed
    in the MJCF only, it does not."""
    mujoco = pytest.importorskip("mujoco")
    from pkm_dynamics.export.mjcf import export_mjcf
    from pkm_dynamics.kinematics.trajectory import random_states

    name, d, model, g = robot
    ref = ReferenceModel(d, model.values)
    st = random_states(d, model.values, n=6, rng=7)
    states = [[a[k] for a in st.arrays()] for k in range(6)]
    errors = {}
    for label, values in (("as defined", model.values),
                          ("perturbed", model.with_values(links=_perturbed_links(model.values,
                                                                                 EXTRA_LINKS[name])).values)):
        mm = mujoco.MjModel.from_xml_path(str(export_mjcf(d, values, tmp_path / label.replace(" ", "_"))))
        errors[label] = _mujoco_error(mm, mujoco.MjData(mm), model, ref, states)
    print(f"\nMUJOCO {name}: platform acceleration rel. error extrapolated to rigid constraints "
          f"{errors['as defined'][0]:.3g} (raw {errors['as defined'][1]:.3g}); with the extra links' inertia "
          f"perturbed {errors['perturbed'][0]:.3g}")
    assert errors["as defined"][0] < 5e-5 and errors["as defined"][1] < 1e-2
    assert errors["perturbed"][0] > 10 * errors["as defined"][0]


@pytest.mark.slow     # generates the DynPar 3 model of 4RUU (about a minute)
def test_base_parameters_give_the_same_efforts():
    """DynPar 3 (base parameters, regrouped on random states with the full-frame IK) against DynPar 2."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        two, three = load_model(str(SCHOENFLIES)), load_model(str(SCHOENFLIES), parameters=3)
    info = three.info["base_parameters"]
    assert 0 < info["count"] < info["of"] and info["regrouping_residual"] < 1e-9
    for s in _states(two.definition, two.values, n=3, seed=21):
        a = two.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        b = three.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        assert np.allclose(b.actuator_efforts, a.actuator_efforts, rtol=1e-9, atol=1e-9)
        y, names = three.regressor(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"], base=True)
        assert np.allclose(y @ np.array([three.base_parameters[n] for n in names]), a.platform_wrench,
                           rtol=1e-9, atol=1e-9)


def test_info_says_what_kind_of_robot_it_is(capsys):
    from pkm_dynamics.cli.main import main

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["info", str(SCHOENFLIES)]) == 0
    assert "full frame, beyond Job 2018's restriction (coupling_euler): 4 joints with mass before the coupling " \
           "joint for 3 translational DOF, the IK solves all 5 chain joints" in capsys.readouterr().out
