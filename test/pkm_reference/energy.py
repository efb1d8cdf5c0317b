"""The power balance against the reference's energies: an independent check of any model's efforts."""
import numpy as np


def power_residual(model, ref, traj, h=1e-3):
    """Max |τ_a·q̇_a − d/dt (T + U)| / max |τ_a·q̇_a| over 7 states of ``traj`` (t -> state dict) in
    [0, 2] s: the model's actuator power against the time derivative of the reference's energies
    (Pinocchio: every leg body and the platform), by a 4-point central difference of step ``h``."""
    powers, rates = [], []
    for t in np.linspace(0.0, 2.0, 7):
        s = traj(t)
        r = model.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        powers.append(float(r.actuator_efforts @ r.actuator_velocities))
        e = []
        for k in (-2, -1, 1, 2):
            u = traj(t + k * h)
            o = ref.inverse_dynamics(u["position"], u["quaternion"], u["v"], u["w"], u["a"], u["dw"])
            e.append(sum(ref.energy(o["leg_joint_positions"], o["leg_joint_velocities"], u["position"],
                                    u["rotation"], u["v"], u["w"])))
        rates.append((e[0] - 8 * e[1] + 8 * e[2] - e[3]) / (12 * h))
    powers, rates = np.array(powers), np.array(rates)
    assert np.max(np.abs(powers)) > 1e-3
    return float(np.max(np.abs(powers - rates)) / np.max(np.abs(powers)))
