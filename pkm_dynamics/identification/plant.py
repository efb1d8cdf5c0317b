"""A simulated machine to identify: the robot's MJCF export in MuJoCo (an engine nobody here wrote)
with its own "true" values and actuator friction, driven along reference states by feedforward +
actuator-space PD at the control rate, logging what a machine logs: encoder positions and the
commanded efforts (with noise, if asked). The closed-loop checks and the worked example use it.
Like a controller's log, effort sample k is the one computed from the state logged at k and held
over the control period k → k+1 (identification takes out its half-sample lag).

Actuator friction: viscous as MuJoCo's ``dof_damping`` of the active joints (integrated by
MuJoCo), Coulomb as the generalized force −c·sign(q̇_a) on them (``qfrc_applied``), held over each
control period. Why not MuJoCo's ``dof_frictionloss``: it is a soft constraint that acts like a
steep viscous law at the slow speeds of an excitation, not c·sign(q̇).
"""

from dataclasses import dataclass

import numpy as np

from pkm_dynamics.core.optional import require
from pkm_dynamics.export.mjcf import mjcf_text, platform_pose
from pkm_dynamics.runtime.simulate import actuator_inertia, rotation_error

SUBSTEPS = 4              # MuJoCo steps (0.25 ms) per control period: 1 kHz


@dataclass(frozen=True)
class PlantRun:
    t: np.ndarray                   # (N,) s
    actuator_positions: np.ndarray  # (N, n) measured (MuJoCo's joints + noise)
    efforts: np.ndarray             # (N, n) commanded (+ noise)
    position_error: float           # max |r_ref − r| m
    rotation_error: float           # max |log(R_ref Rᵀ)| rad


class MujocoPlant:
    """MuJoCo model of ``true_model``'s definition and values, friction {actuator: {coulomb, viscous}}."""

    def __init__(self, true_model, friction=None):
        mujoco = require("mujoco")
        self.mujoco, self.model = mujoco, true_model
        self.mm = mujoco.MjModel.from_xml_string(mjcf_text(true_model.definition, true_model.values))
        self.md = mujoco.MjData(self.mm)
        active = [f"leg{i + 1}_q{j + 1}" for i, j in true_model.definition.actuators]    # passive legs: none
        self.qadr = [self.mm.jnt_qposadr[self.mm.joint(n).id] for n in active]
        self.vadr = [self.mm.jnt_dofadr[self.mm.joint(n).id] for n in active]
        for name, adr in zip(true_model.actuator_names, self.vadr):
            self.mm.dof_damping[adr] = (friction or {}).get(name, {}).get("viscous", 0.0)
        self.coulomb = np.array([(friction or {}).get(a, {}).get("coulomb", 0.0) for a in true_model.actuator_names])

    def run(self, reference, feedforward, natural_frequency=20.0, position_noise=0.0, effort_noise=0.0, rng=0,
            control_model=None):
        """Track ``reference`` (the six batch arrays at the control rate, from home at rest) with
        τ = ``feedforward`` (N, n) + K_p e + K_d ė; K from the actuator inertia of ``control_model``
        (default the true model) at home. Noise: σ of the logged positions and efforts ((n,) or a number)."""
        mujoco, mm, md = self.mujoco, self.mm, self.md
        ctrl_model = control_model or self.model
        ref = ctrl_model.inverse_dynamics(*reference)
        m_a = actuator_inertia(ctrl_model)
        kp, kd = natural_frequency ** 2 * m_a, 2 * natural_frequency * m_a
        mujoco.mj_resetData(mm, md)
        n = len(reference[0])
        q_log, tau_log = np.zeros((n, ctrl_model.dof)), np.zeros((n, ctrl_model.dof))
        err_p = err_r = 0.0
        for k in range(n):
            q, qd = md.qpos[self.qadr].copy(), md.qvel[self.vadr].copy()
            tau = feedforward[k] + kp @ (ref.actuator_positions[k] - q) + kd @ (ref.actuator_velocities[k] - qd)
            q_log[k], tau_log[k] = q, tau
            md.ctrl[:] = tau
            md.qfrc_applied[self.vadr] = -self.coulomb * np.sign(qd)
            mujoco.mj_step(mm, md, nstep=SUBSTEPS)
            p, quat = platform_pose(mm, md)
            if k + 1 < n:
                err_p = max(err_p, float(np.linalg.norm(p - reference[0][k + 1])))
                err_r = max(err_r, float(np.linalg.norm(rotation_error(reference[1][k + 1], quat))))
        gen = np.random.default_rng(rng)
        q_log += gen.normal(size=q_log.shape) * position_noise
        tau_log += gen.normal(size=tau_log.shape) * effort_noise
        dt = mm.opt.timestep * SUBSTEPS
        return PlantRun(np.arange(n) * dt, q_log, tau_log, err_p, err_r)
