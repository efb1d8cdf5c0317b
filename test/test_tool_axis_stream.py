"""A 3T2R robot (test/robots/t2r/5RRRPR.yaml) through the node's ROS-free stream core
(pkm_dynamics.ros.stream_core): its samples carry the dependent rotation about the tool axis (ψ, the
closed orientation, the full ω) besides the efforts, equal to the library's results, ψ equal to
the independent reference's loop closure (test/pkm_reference/tool_axis_reference.py), and a
sample whose angular velocity has a component along the tool axis is rejected with its reason."""

import warnings
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import load_model
from pkm_dynamics.core.rotations import matrix_to_quaternion, quaternion_to_matrix
from pkm_dynamics.ros.stream_core import InverseDynamicsStream, Rejected, Sample
from pkm_reference.tool_axis_reference import TiltTrajectory, ToolAxisReference

ROBOT = Path(__file__).resolve().parent / "robots" / "t2r" / "5RRRPR.yaml"


def samples(model, n, dt=0.002, h=1e-4):
    """19-float samples (convert.flat_state order) along the reference's TiltTrajectory: its tilt-only
    R_in gives the legs a torsion to fix; ω_in = z × ż and ω̇_in = z × z̈ by central differences."""
    traj = TiltTrajectory(model.values.home_position, tilt=0.15, seed=4)
    out = []
    for k in range(n):
        t = 0.5 + k * dt
        p, v, a, r_in = traj(t)
        z_m, z, z_p = (traj(t + d)[3][:, 2] for d in (-h, 0.0, h))
        w, dw = np.cross(z, (z_p - z_m) / (2 * h)), np.cross(z, (z_p - 2 * z + z_m) / h ** 2)
        out.append(tuple(float(x) for x in (*p, *matrix_to_quaternion(r_in), *v, *w, *a, *dw)))
    return out


def split(values):
    return values[0:3], values[3:7], values[7:10], values[10:13], values[13:16], values[16:19]


@pytest.fixture(scope="module")
def model():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")       # the NumPy fallback warning (no C evaluator for 3T2R)
        return load_model(str(ROBOT))


def test_samples_carry_the_dependent_torsion(model):
    core = InverseDynamicsStream(model)
    data = model.create_data()
    ref = ToolAxisReference(model.definition, model.values)
    states = samples(model, 12)
    torsions = []
    for k, values in enumerate(states):
        out = core.process("base", values)
        assert isinstance(out, Sample), out
        r = model.inverse_dynamics(*split(values), data=data)
        dr = r.dependent_rotation
        np.testing.assert_allclose(out.effort, r.actuator_efforts, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(out.legs_q, r.leg_joint_positions.ravel(), atol=1e-12)
        assert out.torsion.angle == pytest.approx(float(dr.torsion), abs=1e-13)
        np.testing.assert_allclose(out.torsion.orientation, dr.quaternion_xyzw, atol=1e-13)
        np.testing.assert_allclose(out.torsion.angular_velocity, dr.angular_velocity, atol=1e-13)
        torsions.append(out.torsion.angle)
        if k in (0, len(states) - 1):         # ψ of an independent closure of the same pose and tool axis
            psi, _, _ = ref.closed_pose(values[0:3], quaternion_to_matrix(values[3:7]))
            assert out.torsion.angle == pytest.approx(psi, abs=1e-10)
    assert np.ptp(torsions) > 1e-5 and max(map(abs, torsions)) > 1e-4      # ψ moves, far from zero
    z = quaternion_to_matrix(states[0][3:7])[:, 2]
    along = states[0][:10] + tuple(np.array(states[0][10:13]) + 1e-3 * z) + states[0][13:]
    bad = core.process("base", along)
    assert isinstance(bad, Rejected) and bad.reason == "invalid_state" and "tool axis" in bad.detail
    assert isinstance(core.process("base", states[-1]), Sample)          # the stream goes on
    s = core.stats.snapshot()
    assert (s["samples_out"], s["rejected_total"]) == (len(states) + 1, 1)


def test_other_robots_carry_no_torsion():
    other = load_model("3RRR")
    home = (*other.home_position, *other.home_quaternion) + (0.0,) * 12
    out = InverseDynamicsStream(other).process("base", home)
    assert isinstance(out, Sample) and out.torsion is None
