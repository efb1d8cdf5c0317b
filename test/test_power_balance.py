"""Power balance τ_a·q̇_a = d/dt(T + U) along a smooth trajectory.

T and U are summed over every leg body (Pinocchio kinetic/potential energy of the serial leg
models) and the platform; d/dt by a 5-point central difference. This is independent of any
projection. Checked for the reference itself and for the generated model. Gravity is tilted so
that it does work in the plane of the planar robots too.
"""

from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics.definition.load import load_definition
from pkm_reference.pinocchio_reference import ReferenceModel
from pkm_reference.states import Trajectory

REPO = Path(__file__).resolve().parent.parent
# config/robots and the structures outside it in test/robots (3-PRR, 3-PUU, 6-RUS)
ROBOT_PATHS = {p.stem: p for p in sorted((REPO / "config" / "robots").glob("*.yaml"))
               + sorted((REPO / "test" / "robots").glob("*.yaml"))}
ROBOTS = list(ROBOT_PATHS)
GRAVITY = 9.81 * np.array([0.3, -0.5, -1.0]) / np.linalg.norm([0.3, -0.5, -1.0])
TIMES = np.linspace(0.0, 2.0, 9)
H = 1e-3
RTOL = 1e-6


@pytest.fixture(scope="module", params=ROBOTS)
def setup(request):
    name = request.param
    d = load_definition(ROBOT_PATHS[name])
    values = d.values(gravity=GRAVITY)
    ref = ReferenceModel(d, values)
    traj = Trajectory(values, d.platform_dof, amplitude=0.02, angle=np.radians(5.0), seed=ROBOTS.index(name))
    return name, d, ref, traj


def _energy(ref, s):
    out = ref.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
    t, u = ref.energy(out["leg_joint_positions"], out["leg_joint_velocities"], s["position"], s["rotation"],
                      s["v"], s["w"])
    return t + u


def _denergy(ref, traj, t):
    e = [_energy(ref, traj(t + k * H)) for k in (-2, -1, 1, 2)]
    return (e[0] - 8 * e[1] + 8 * e[2] - e[3]) / (12 * H)


def _check(name, powers, rates):
    powers, rates = np.array(powers), np.array(rates)
    scale = np.max(np.abs(powers))
    assert scale > 1e-3, f"{name}: the trajectory does no work ({scale})"
    res = np.max(np.abs(powers - rates)) / scale
    print(f"\n{name}: max |τ_a·q̇_a - dE/dt| / max|P| = {res:.2e} (max |P| = {scale:.3g} W)")
    assert res < RTOL, f"{name}: power balance residual {res:.3g}\nP={powers}\ndE/dt={rates}"


def test_reference_power_balance(setup):
    name, d, ref, traj = setup
    powers, rates = [], []
    for t in TIMES:
        s = traj(t)
        out = ref.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        # the actuator velocities are the active rows of the leg joint velocities
        qa = np.array([out["leg_joint_velocities"][i, leg.active_joint - 1] for i, leg in enumerate(ref.values.legs)])
        assert np.allclose(qa, out["actuator_velocities"], rtol=1e-10, atol=1e-12)
        powers.append(out["actuator_efforts"] @ out["actuator_velocities"])
        rates.append(_denergy(ref, traj, t))
    _check(f"reference {name}", powers, rates)


def test_generated_power_balance(setup):
    from pkm_dynamics import load_model
    name, d, ref, traj = setup
    model = load_model(str(ROBOT_PATHS[name])).with_values(gravity=list(GRAVITY))
    powers, rates = [], []
    for t in TIMES:
        s = traj(t)
        r = model.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        powers.append(float(np.dot(np.ravel(r.actuator_efforts), np.ravel(r.actuator_velocities))))
        rates.append(_denergy(ref, traj, t))
    _check(f"generated {name}", powers, rates)
