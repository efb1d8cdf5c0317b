"""Asymmetric PKMs (robot-definition.md "Extensions beyond the method restriction": a leg's own
``chain``, ``coupling_joint`` and ``links``): the definition checks with their key paths, the
parameter layout and structure hash, one generated leg model per leg structure, and the model of a
robot outside config/robots (an RRR, a PRR and an RPR leg) against the independent Pinocchio
reference (test/pkm_reference: its own IK and RNEA on each leg's own MDH rows), the power balance
and MuJoCo through the MJCF export. The spatial robot (three UPS and three RUS legs) is slow."""

import copy
import dataclasses
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

from pkm_dynamics import load_model
from pkm_dynamics.definition.load import load_definition
from pkm_dynamics.definition.parameters import parameter_names, parameter_values
from definition_edits import load_data, problems_of, read_data
from pkm_reference.energy import power_residual
from pkm_reference.pinocchio_reference import ReferenceModel
from pkm_reference.states import Trajectory, random_gravity, random_state
from mujoco_rigid import rigid_limit, soft_impedances

ROBOTS = Path(__file__).resolve().parent / "robots" / "asymmetric"
PLANAR = ROBOTS / "3RRR_PRR_RPR.yaml"
HEXAPOD = ROBOTS / "3UPS_3RUS.yaml"
RTOL = 1e-9


def _data(path=PLANAR):
    return read_data(path)


def _load(data):
    return load_data(data, "robots/asym.yaml")


def _problems(data):
    return problems_of(data, "robots/asym.yaml")


# ---------------------------------------------------------------------------------- definition
def test_definition_reads_per_leg_structure():
    d = _load(_data())
    assert d.asymmetric and d.leg_structure_groups() == (0, 1, 2)
    assert [j.type for j in d.leg_chain(1)] == ["P", "R", "R"] and [j.type for j in d.leg_chain(2)] == ["R", "P", "R"]
    assert d.leg_chain(0) is d.chain and d.actuator_types == ["R", "P", "P"]
    v = d.values()
    assert v.legs[0].chain is None and v.leg_chain(0) is v.chain
    assert v.leg_links(2)[1].mass == 0.6 and v.leg_chain(1)[2]["d"] == 0.5


def test_legs_of_one_structure_share_a_leg_model():
    data = _data()
    data["legs"][2]["chain"] = copy.deepcopy(data["legs"][1]["chain"])
    data["legs"][2]["active_joint"] = 1
    data["legs"][2]["ik_seed"] = data["legs"][1]["ik_seed"]
    assert _load(data).leg_structure_groups() == (0, 1, 1)
    symmetric = load_definition("config/robots/3RRR.yaml")
    assert symmetric.leg_structure_groups() == (0, 0, 0) and not symmetric.asymmetric


def test_per_leg_rows_are_checked_with_their_key_paths():
    data = _data()
    data["legs"][2]["chain"][1]["type"] = "X"
    data["legs"][1]["chain"][0]["limits"] = [0.2, -0.2]
    data["legs"][2]["chain"][0]["frobnicate"] = 1
    problems = _problems(data)
    for start in ("legs[2].chain[1].type: expected 'R' or 'P'", "legs[1].chain[0].limits: the lower limit",
                  "legs[2].chain[0].frobnicate: unknown key"):
        assert any(p.startswith(start) for p in problems), (start, problems)
    assert all(len(p.splitlines()) == 1 for p in problems)
    data = _data()
    data["legs"][1]["links"][0]["mass"] = -1.0
    data["legs"][2]["links"][1]["inertia"] = [1, 1, 3, 0, 0, 0]
    problems = _problems(data)
    assert any(p.startswith("legs[1].links[0].mass: must be > 0") for p in problems), problems
    assert any(p.startswith("legs[2].links[1].inertia: violates the triangle inequality") for p in problems)


def test_method_restriction_per_leg():
    data = _data()
    data["legs"][1]["coupling_joint"] = 2
    data["legs"][1]["links"] = data["legs"][1]["links"][:1]
    data["legs"][1]["ik_seed"] = [0.2]
    assert any(p.startswith("legs[1].coupling_joint: method restriction (Job 2018, §5.5.1)")
               for p in _problems(data)), _problems(data)


def test_own_links_count_and_coupling_joint_type():
    data = _data()
    data["legs"][2]["links"] = data["legs"][2]["links"][:1]
    data["legs"][1]["chain"][2]["type"] = "P"
    problems = _problems(data)
    assert any(p.startswith("legs[2].links: the leg's coupling joint is 3, so it needs coupling_joint-1 = 2 bodies")
               for p in problems), problems
    assert any(p.startswith("legs[1].chain[2].type: the coupling joint (joint 3) must be revolute") for p in problems)


def test_rate_limits_per_leg_row():
    data = _data()
    data["legs"][1]["chain"][0]["effort_limit"] = 120.0
    data["legs"][1]["chain"][2]["velocity_limit"] = 2.0
    problems = _problems(data)
    assert any(p.startswith("legs[1].chain[2].velocity_limit: limits on the coupling joint") for p in problems)
    del data["legs"][1]["chain"][2]["velocity_limit"]
    assert _load(data).values().leg_rate_limits(1)[0] == {"effort_limit": 120.0}


def test_parameter_names_and_hash_of_per_leg_keys():
    d = _load(_data())
    names = parameter_names(d)
    assert "c3_d_leg2" in names and "Ixy2_leg3" in names and "m1_leg2" in names and "m1" in names
    values = parameter_values(d, d.values())
    assert values["m2_leg3"] == 0.6 and values["c3_d_leg2"] == 0.5 and values["m1"] == 1.2
    data = _data()
    data["legs"][1]["links"][0]["mass"] = 0.9          # a value: same structure, other values
    assert _load(data).structure_sha256() == d.structure_sha256()
    assert _load(data).values().sha256() != d.values().sha256()
    data["legs"][1]["chain"][0]["alpha"] = 0           # a literal of a leg's own row: another structure
    assert _load(data).structure_sha256() != d.structure_sha256()


def test_without_per_leg_keys_nothing_changes():
    """A definition without the keys keeps the structure of the format (no per-leg entries), and the
    same robot written with a leg's own keys is another structure."""
    plain = load_definition("config/robots/3RPR.yaml")
    assert all(set(leg) == {"active_joint"} for leg in plain.structure()["legs"])
    assert parameter_names(plain)[-15:] == [f"RA3_{r}{c}" for r in range(3) for c in range(3)] + \
        ["pK3_x", "pK3_y", "pK3_z", "gA3_x", "gA3_y", "gA3_z"]
    data = yaml.safe_load(Path("config/robots/3RPR.yaml").read_text())
    data["legs"][0]["links"] = copy.deepcopy(data["links"])
    assert _load(data).structure_sha256() != plain.structure_sha256()


# ---------------------------------------------------------------------------------- model
@pytest.fixture(scope="module")
def planar():
    d = load_definition(PLANAR)
    g = random_gravity(np.random.default_rng(11))
    model = load_model(str(PLANAR)).with_values(gravity=list(g))
    assert model.backend == "c"         # these checks run on the C evaluator (test_asymmetric_c.py: = NumPy's)
    return d, model, g


def _compare(model, ref, states):
    """Max relative deviation of efforts, wrench, leg motion and J_s^qa from the reference."""
    worst = 0.0
    for s in states:
        o = ref.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        r = model.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        for ours, theirs in ((r.actuator_efforts, o["actuator_efforts"]), (r.platform_wrench, o["platform_wrench"]),
                             (r.leg_joint_positions, o["leg_joint_positions"]),
                             (r.leg_joint_velocities, o["leg_joint_velocities"]),
                             (r.leg_joint_accelerations, o["leg_joint_accelerations"]),
                             (r.inverse_jacobian, o["inverse_jacobian"])):
            worst = max(worst, float(np.max(np.abs(ours - theirs)) / np.max(np.abs(theirs))))
    return worst


def _states(d, values, n=12, seed=5):
    rng = np.random.default_rng(seed)
    return [random_state(values, d.platform_dof, rng) for _ in range(n)]


def _perturbed_leg_link(values, leg, link):
    """``values`` with one link of one leg's own links given another (positive definite) inertia."""
    links = list(values.legs[leg].links)
    b = links[link]
    links[link] = dataclasses.replace(b, inertia=np.asarray(b.inertia) * 4.0 + np.trace(b.inertia) * np.eye(3))
    legs = list(values.legs)
    legs[leg] = dataclasses.replace(legs[leg], links=links)
    return dataclasses.replace(values, legs=legs)


def test_generated_leg_models_one_per_structure(planar):
    d, model, _ = planar
    source = (Path(model.model_path) / model.info["module"]).read_text()
    for fn in ("leg_ik", "leg_ik_s2", "leg_ik_s3", "_leg_wrench", "_leg_wrench_s2", "_leg_wrench_s3",
               "_leg_jrow_a1", "_leg_jrow_a1_s2", "_leg_jrow_a2_s3"):
        assert f"def {fn}(" in source, fn
    assert "def _leg_wrench_s4(" not in source and "def _leg_jrow_a2(" not in source
    assert list(model.info["regressor_parameters"][20:22]) == ["m1_leg2", "mx1_leg2"]


def test_against_the_pinocchio_reference(planar):
    d, model, g = planar
    values = d.values(gravity=g)
    worst = _compare(model, ReferenceModel(d, values), _states(d, values))
    print(f"\n{d.name}: max relative deviation from the Pinocchio reference {worst:.2e}")
    assert worst < RTOL


def test_the_reference_sees_each_legs_own_links(planar):
    """The check can fail: with one inertia of leg 3's own links perturbed in the reference only, it
    disagrees far beyond the tolerance."""
    d, model, g = planar
    values = d.values(gravity=g)
    worst = _compare(model, ReferenceModel(d, _perturbed_leg_link(values, 2, 1)), _states(d, values, n=4))
    print(f"\n{d.name}: leg 3's link 2 inertia perturbed in the reference: deviation {worst:.2e}")
    assert worst > 1e3 * RTOL


def test_power_balance(planar):
    """τ_a·q̇_a = d/dt (T + U) (Pinocchio energies of every leg's own bodies and the platform)."""
    d, model, g = planar
    values = d.values(gravity=g)
    traj = Trajectory(values, d.platform_dof, amplitude=0.02, angle=np.radians(5.0), seed=3)
    res = power_residual(model, ReferenceModel(d, values), traj)
    perturbed = power_residual(model, ReferenceModel(d, _perturbed_leg_link(values, 1, 1)), traj)
    print(f"\n{d.name}: power balance residual {res:.2e}; with leg 2's link 2 inertia perturbed {perturbed:.2e}")
    assert res < 1e-6
    assert perturbed > 1e-5


def test_terms_regressor_and_forward_dynamics(planar):
    d, model, g = planar
    s = _states(d, d.values(gravity=g), n=1, seed=9)[0]
    r = model.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
    mass, c, grav = model.dynamics_terms(s["position"], s["quaternion"], s["v"], s["w"])
    sdd = np.concatenate([s["a"], s["dw"]])[[0, 1, 5]]
    assert np.allclose(mass @ sdd + c + grav, r.platform_wrench, rtol=1e-10, atol=1e-10)
    y, _ = model.regressor(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
    assert np.allclose(y @ model.dynamics_parameters(), r.platform_wrench, rtol=1e-10, atol=1e-10)
    f = model.forward_dynamics(s["position"], s["quaternion"], s["v"], s["w"], r.actuator_efforts)
    assert np.allclose(f.linear_acceleration, s["a"], atol=1e-9)
    assert np.allclose(f.angular_acceleration, s["dw"], atol=1e-9)
    pos, quat, _ = model.forward_kinematics(r.actuator_positions)      # the PKM's forward kinematics
    assert np.allclose(pos, s["position"], atol=1e-9) and abs(abs(np.dot(quat, s["quaternion"])) - 1) < 1e-12


def test_batches_agree_with_single_states(planar):
    d, model, g = planar
    states = _states(d, d.values(gravity=g), n=5, seed=21)
    stack = [np.array([s[k] for s in states]) for k in ("position", "quaternion", "v", "w", "a", "dw")]
    batch = model.inverse_dynamics(*stack)
    for k, s in enumerate(states):
        one = model.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        assert np.allclose(batch.actuator_efforts[k], one.actuator_efforts, rtol=1e-10, atol=1e-10)


def test_urdf_and_show_use_each_legs_chain(planar):
    from pkm_dynamics.export.urdf import urdf_text
    from pkm_dynamics.viz.show import robot_geometry

    d, model, _ = planar
    text = urdf_text(d, d.values())
    assert '<joint name="leg2_q1" type="prismatic"' in text and '<joint name="leg3_q2" type="prismatic"' in text
    assert '<joint name="leg1_q1" type="revolute"' in text or '<joint name="leg1_q1" type="continuous"' in text
    v = d.values()
    geo = robot_geometry(d, v, v.home_position, v.home_rotation)
    assert [t for _, _, t, _ in geo["joints"]] == ["R", "R", "P", "R", "R", "P"]
    for i in range(3):      # each drawn chain ends at its coupling point
        assert np.allclose(geo["legs"][i][-1], geo["coupling"][i], atol=1e-9)


def test_mujoco_through_the_mjcf_export(planar, tmp_path):
    """MuJoCo (soft constraints at their stiffest, extrapolated to rigid ones as in test_mujoco.py)
    accelerates the platform as commanded under this model's efforts."""
    mujoco = pytest.importorskip("mujoco")
    from pkm_dynamics.export.mjcf import SOLVER, export_mjcf, platform_acceleration, qpos_qvel
    from pkm_dynamics.kinematics.trajectory import random_states

    d, model, _ = planar
    mm = mujoco.MjModel.from_xml_path(str(export_mjcf(model.definition, model.values, tmp_path)))
    md = mujoco.MjData(mm)
    st = random_states(model.definition, model.values, n=6, rng=7)

    def accel(x, res, impedance):
        mm.eq_solimp[:, 0:2] = impedance
        qpos, qvel = qpos_qvel(mm, model.definition, model.values, x[0], x[1], x[2], x[3], res.leg_joint_positions,
                               res.leg_joint_velocities)
        md.qpos[:], md.qvel[:], md.ctrl[:] = qpos, qvel, res.actuator_efforts
        mujoco.mj_forward(mm, md)
        return np.concatenate(platform_acceleration(mm, md, model.definition))

    d_stiff, d_soft = soft_impedances(SOLVER)
    rigid = []
    for k in range(6):
        x = [a[k] for a in st.arrays()]
        res = model.inverse_dynamics(*x)
        a_rigid = rigid_limit(accel(x, res, d_stiff), accel(x, res, d_soft), d_stiff, d_soft)
        want = np.concatenate(x[4:])
        rigid.append(np.linalg.norm(a_rigid - want) / np.linalg.norm(want))
    print(f"\nMUJOCO {d.name}: platform acceleration rel. error extrapolated to rigid constraints {max(rigid):.3g}")
    assert max(rigid) <= 1e-5


def test_info_names_the_leg_structures(planar, capsys):
    from pkm_dynamics.cli.main import main

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["info", str(PLANAR)]) == 0
    out = capsys.readouterr().out
    assert "asymmetric (3 leg structures): leg 1 RRR (shared chain and links); leg 2 PRR (own chain, own links)" in out


@pytest.mark.slow
def test_spatial_hexapod_against_the_pinocchio_reference():
    """Three UPS and three RUS legs (3T3R), two leg structures, full inertias: the reference, and
    the reference with one RUS leg's link inertia perturbed."""
    d = load_definition(HEXAPOD)
    assert d.leg_structure_groups() == (0, 1, 0, 1, 0, 1)
    g = random_gravity(np.random.default_rng(13))
    model = load_model(str(HEXAPOD)).with_values(gravity=list(g))
    assert model.backend == "c"
    values = d.values(gravity=g)
    worst = _compare(model, ReferenceModel(d, values), _states(d, values, n=8))
    perturbed = _compare(model, ReferenceModel(d, _perturbed_leg_link(values, 3, 2)), _states(d, values, n=3))
    traj = Trajectory(values, d.platform_dof, amplitude=0.02, angle=np.radians(5.0), seed=3)
    power = power_residual(model, ReferenceModel(d, values), traj)
    print(f"\n{d.name}: reference deviation {worst:.2e}; RUS link perturbed {perturbed:.2e}; power balance {power:.2e}")
    assert worst < RTOL and perturbed > 1e3 * RTOL and power < 1e-6


def test_simulator_stream_core_and_sweep(planar):
    """The front ends take the model as it is: feedforward simulation tracks, the node's stream
    core returns the model's efforts, and a sweep over a constant of a leg's own chain (lp) gives
    the Pinocchio reference's peak efforts."""
    pd = pytest.importorskip("pandas")
    from pkm_dynamics.kinematics.trajectory import smooth_trajectory
    from pkm_dynamics.ros.stream_core import InverseDynamicsStream
    from pkm_dynamics.runtime.simulate import Reference, feedforward, simulate, tracking_error
    from pkm_dynamics.sweep.evaluate import evaluate_designs

    d, model, g = planar
    ref = Reference(model, 0.3, dt=0.002)
    res = simulate(model, ref.initial_state(), feedforward(model, ref), 0.3, 0.002)
    err_p, err_r = tracking_error(res, ref)
    assert res.completed and err_p.max() <= 1e-6 and err_r.max() <= 1e-6
    s = _states(d, d.values(gravity=g), n=1, seed=4)[0]
    sample = tuple(s["position"]) + tuple(s["quaternion"]) + tuple(s["v"]) + tuple(s["w"]) + tuple(s["a"]) + \
        tuple(s["dw"])
    out = InverseDynamicsStream(model).process("base", sample)
    want = model.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"]).actuator_efforts
    assert np.allclose(out.effort, want, rtol=1e-10, atol=1e-10)
    tr = smooth_trajectory(model.definition, model.values, duration=0.2, rate=50.0)
    table = evaluate_designs(model, pd.DataFrame({"lp": [0.52]}), tr, progress=False)
    values = d.values(constants={"lp": 0.52}, gravity=g)
    ref_model = ReferenceModel(d, values)
    tau = np.array([ref_model.inverse_dynamics(*(a[k] for a in tr.arrays()))["actuator_efforts"]
                    for k in range(len(tr))])
    got = [table[c].iloc[0] for c in table.columns if c.startswith("peak_effort")]
    assert table["feasible"].all() and len(got) == 3 and np.allclose(got, np.abs(tau).max(axis=0), rtol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("form", [1, 3])
def test_dynpar_1_and_3_against_the_pinocchio_reference(form):
    """DynPar 1 (a leg's own links in mass, CoM, inertia about the CoM) and DynPar 3 (base
    parameters over the shared and the legs' own link columns) give the reference's efforts."""
    d = load_definition(PLANAR)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = load_model(str(PLANAR), parameters=form)
    values = d.values()
    worst = _compare(model, ReferenceModel(d, values), _states(d, values, n=5, seed=3))
    assert worst < RTOL
    if form == 3:
        base = model.info["base_parameters"]
        assert base["of"] == 70 and 0 < base["count"] < 70


@pytest.mark.slow
def test_report_counts_all_three_projections():
    from pkm_dynamics.generator.report import build_report

    text = build_report(robots=[str(PLANAR)], forms=(2,))
    rows = [line for line in text.splitlines() if line.startswith("| ")]
    for row, method in zip(rows[1:4], ("abdellatif", "constraint", "newton_euler")):
        assert row.startswith(f"| {method} | DynPar 2 | ") and int(row.split("|")[3]) > 0, row
    assert "not supported" not in text
