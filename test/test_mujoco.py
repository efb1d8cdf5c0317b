"""MuJoCo (an engine nobody here wrote) against this library's dynamics, on the exported MJCF.

Figures (printed with -s): the relative platform-acceleration error under our efforts, raw (MuJoCo's
soft constraints at their stiffest, impedance 0.9999) and extrapolated to rigid constraints (the
softness error is linear in (1 − d)/d: two impedances, Richardson), and the tracking errors.
"""

import numpy as np
import pytest

from test_forward_robots import ROBOTS, write_extra_robot
from mujoco_rigid import rigid_limit, soft_impedances

mujoco = pytest.importorskip("mujoco")

MJ_ROBOTS = ROBOTS + ["6UPS+products"]   # 6UPS with products of inertia and shifted CoMs everywhere
RAW_BOUND = 2e-3          # MuJoCo's maximum impedance 0.9999 leaves ~1e-4 × (constraint conditioning)
RIGID_BOUND = 1e-5        # after extrapolating the softness away


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    from pkm_dynamics import load_model
    from pkm_dynamics.definition.load import resolve_robot
    from pkm_dynamics.export.mjcf import export_mjcf

    root = tmp_path_factory.mktemp("mjcf")
    extra = write_extra_robot(root)
    cache = {}

    def get(name):
        if name not in cache:
            model = load_model(extra if name == "extra" else resolve_robot(name.split("+")[0]))
            if name.endswith("+products"):
                model = _with_products(model)
            path = export_mjcf(model.definition, model.values, root / name)
            mm = mujoco.MjModel.from_xml_path(str(path))
            cache[name] = (model, path, mm, mujoco.MjData(mm))
        return cache[name]

    return get


def _with_products(model):
    """The same robot with products of inertia (links: all three; the flat platform: xy, which keeps
    its principal moments on the triangle inequality's edge) and moved CoMs."""
    from dataclasses import replace

    full = np.array([[0.0, 0.1, -0.07], [0.1, 0.0, 0.05], [-0.07, 0.05, 0.0]])
    flat = np.array([[0.0, 0.1, 0.0], [0.1, 0.0, 0.0], [0.0, 0.0, 0.0]])

    def body(b, off):
        i = np.asarray(b.inertia, dtype=float)
        return replace(b, inertia=i + off * np.diag(i).min(), com=np.asarray(b.com) + [0.003, -0.002, 0.004])

    return model.with_values(platform=body(model.values.platform, flat),
                             links=[body(b, full) for b in model.values.links])


@pytest.mark.parametrize("robot", MJ_ROBOTS)
def test_mjcf_compiles_and_closes_the_loops_at_home(setup, robot):
    model, path, mm, md = setup(robot)
    assert path.name == f"{model.name}.xml"
    assert mm.nu == model.dof and mm.neq == len(model.definition.legs)
    mujoco.mj_forward(mm, md)                       # qpos0 = the home assembly
    for i in range(len(model.definition.legs)):
        gap = np.linalg.norm(md.site(f"leg{i + 1}_coupling").xpos - md.site(f"platform_coupling{i + 1}").xpos)
        assert gap <= 1e-9, (i, gap)
    # the leg joints MuJoCo starts from are the library's home IK
    for i, q_leg in enumerate(model.create_data().q):
        for j, q in enumerate(q_leg):
            assert md.joint(f"leg{i + 1}_q{j + 1}").qpos[0] == pytest.approx(q, abs=1e-9)
    # the export is deterministic
    from pkm_dynamics.export.mjcf import mjcf_text
    assert mjcf_text(model.definition, model.values) == path.read_text()


def _mujoco_acceleration(mm, md, model, x, result, impedance):
    from pkm_dynamics.export.mjcf import platform_acceleration, qpos_qvel

    mm.eq_solimp[:, 0:2] = impedance
    qpos, qvel = qpos_qvel(mm, model.definition, model.values, x[0], x[1], x[2], x[3], result.leg_joint_positions,
                           result.leg_joint_velocities)
    md.qpos[:], md.qvel[:], md.ctrl[:] = qpos, qvel, result.actuator_efforts
    mujoco.mj_forward(mm, md)
    for i in range(len(model.definition.legs)):      # the state is consistent: the loops are closed
        gap = np.linalg.norm(md.site(f"leg{i + 1}_coupling").xpos - md.site(f"platform_coupling{i + 1}").xpos)
        assert gap <= 1e-9
    return np.concatenate(platform_acceleration(mm, md, model.definition))


@pytest.mark.parametrize("robot", MJ_ROBOTS)
def test_mujoco_platform_acceleration_under_our_efforts(setup, robot):
    from pkm_dynamics.export.mjcf import SOLVER
    from pkm_dynamics.kinematics.trajectory import random_states

    model, _, mm, md = setup(robot)
    d_stiff, d_soft = soft_impedances(SOLVER)
    st = random_states(model.definition, model.values, n=10, rng=7)
    data = model.create_data()
    raw, rigid = [], []
    for k in range(10):
        x = [a[k] for a in st.arrays()]
        res = model.inverse_dynamics(*x, data=data)
        a_stiff = _mujoco_acceleration(mm, md, model, x, res, d_stiff)
        a_soft = _mujoco_acceleration(mm, md, model, x, res, d_soft)
        a_rigid = rigid_limit(a_stiff, a_soft, d_stiff, d_soft)
        want = np.concatenate(x[4:])
        raw.append(np.linalg.norm(a_stiff - want) / np.linalg.norm(want))
        rigid.append(np.linalg.norm(a_rigid - want) / np.linalg.norm(want))
    mm.eq_solimp[:, 0:2] = d_stiff
    print(f"\nMUJOCO {model.name}: platform acceleration rel. error max {max(raw):.3g} (median {np.median(raw):.3g}), "
          f"extrapolated to rigid constraints {max(rigid):.3g}")
    assert max(raw) <= RAW_BOUND
    assert max(rigid) <= RIGID_BOUND
    assert max(rigid) < 0.1 * max(raw)       # the remaining difference is MuJoCo's softness


def _track(model, mm, md, use_feedforward, duration, omega=5.0, substeps=4):
    """MuJoCo along the built-in trajectory: τ = [τ_ff] + weak actuator-space PD (ω_n = 5 rad/s,
    updated every ``substeps`` MuJoCo steps, i.e. at 1 kHz); max pose errors."""
    from pkm_dynamics.export.mjcf import platform_pose
    from pkm_dynamics.runtime.simulate import actuator_inertia, rotation_error
    from pkm_dynamics.kinematics.trajectory import smooth_trajectory

    dt = mm.opt.timestep * substeps
    tr = smooth_trajectory(model.definition, model.values, duration=duration, rate=1.0 / dt)
    ref = model.inverse_dynamics(*tr.arrays(), data=model.create_data())
    m_a = actuator_inertia(model)
    kp, kd = omega ** 2 * m_a, 2 * omega * m_a
    mujoco.mj_resetData(mm, md)
    active = [f"leg{i + 1}_q{leg.active_joint}" for i, leg in enumerate(model.definition.legs)]
    qadr = [mm.jnt_qposadr[mm.joint(n).id] for n in active]
    vadr = [mm.jnt_dofadr[mm.joint(n).id] for n in active]
    err_p = err_r = 0.0
    for k in range(len(tr.t) - 1):
        e, ed = ref.actuator_positions[k] - md.qpos[qadr], ref.actuator_velocities[k] - md.qvel[vadr]
        md.ctrl[:] = kp @ e + kd @ ed + (ref.actuator_efforts[k] if use_feedforward else 0.0)
        mujoco.mj_step(mm, md, nstep=substeps)
        p, q = platform_pose(mm, md)
        err_p = max(err_p, float(np.linalg.norm(p - tr.position[k + 1])))
        err_r = max(err_r, float(np.linalg.norm(rotation_error(tr.quaternion[k + 1], q))))
    return err_p, err_r


@pytest.mark.parametrize("duration", [pytest.param(1.0, id="1s"), pytest.param(2.0, id="2s", marks=pytest.mark.slow)])
@pytest.mark.parametrize("robot", ROBOTS)
def test_mujoco_tracks_with_our_feedforward(setup, robot, duration):
    model, _, mm, md = setup(robot)
    with_ff = _track(model, mm, md, True, duration)
    pd_only = _track(model, mm, md, False, duration)
    print(f"\nMUJOCO {model.name}: {duration} s tracking error with feedforward + PD {with_ff[0]:.3g} m / {with_ff[1]:.3g} rad, "
          f"PD only {pd_only[0]:.3g} m / {pd_only[1]:.3g} rad, ratio {pd_only[0] / with_ff[0]:.0f}")
    assert with_ff[0] * 10 <= pd_only[0]
    if any(c in model.platform_dof for c in ("rx", "ry", "rz")):
        assert with_ff[1] * 10 <= pd_only[1]
