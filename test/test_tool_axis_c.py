"""3T2R platforms in the C evaluator (artifact/c/pkm_torsion.c): backend='auto' runs it, and it
agrees with the NumPy evaluator (runtime/dependent_torsion.py), whose results test_tool_axis.py
checks against the Pinocchio reference, including the dependent rotation returned with the
results; the same errors; the evaluator text compiles alone without warnings."""

import shutil
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import load_model
from pkm_dynamics.artifact import c_kernel
from pkm_dynamics.artifact.compiler import COMPILE_FLAGS
from pkm_dynamics.core.errors import IKError, StateError
from pkm_dynamics.core.rotations import matrix_to_quaternion
from pkm_dynamics.definition.load import load_definition
from pkm_dynamics.runtime.dependent_torsion import EXTRA_OUTPUTS
from pkm_reference.tool_axis_reference import TiltTrajectory, ToolAxisReference
from test_full_frame import _errors

REPO = Path(__file__).resolve().parent.parent
ROBOT = REPO / "test" / "robots" / "t2r" / "5RRRPR.yaml"
FIELDS = ("actuator_efforts", "actuator_positions", "actuator_velocities", "platform_wrench", "leg_joint_positions",
          "leg_joint_velocities", "leg_joint_accelerations", "inverse_jacobian")
ROTATION_FIELDS = ("torsion", "quaternion_xyzw", "angular_velocity", "angular_acceleration", "full_wrench")
# J_B^+ of the legs by QR (C) and by SVD (NumPy) differ by about eps kappa(J_B) (~1e-14 here), and
# tau_a = J_s^qa^-T tau_s amplifies that by kappa_1(J_s^qa) (400 .. 750 on these states): the efforts
# agree to EFFORT_RTOL_PER_CONDITION * kappa_1, every other output to 1e-12
EFFORT_RTOL_PER_CONDITION = 2e-15


@pytest.fixture(scope="module")
def models():
    d = load_definition(ROBOT)
    fast = load_model(str(ROBOT))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # the NumPy fallback warning of backend='python'
        slow = load_model(str(ROBOT), backend="python")
    values = d.values()
    traj = TiltTrajectory(values.home_position, tilt=0.15, seed=4)
    states = [ToolAxisReference(d, values).state(traj, t) for t in (0.0, 0.3, 0.6, 0.9, 1.2)]
    return fast, slow, states


def _args(s):
    return s["position"], matrix_to_quaternion(s["rotation_in"]), s["v"], s["w_in"], s["a"], s["dw_in"]


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - b)) / max(1e-300, float(np.max(np.abs(b)))))


def _deviations(one, other):
    """(max relative deviation of the efforts, of every other output incl. the dependent rotation)."""
    rest = [_rel(getattr(one, f), getattr(other, f)) for f in FIELDS[1:]]
    rest += [_rel(getattr(one.dependent_rotation, f), getattr(other.dependent_rotation, f)) for f in ROTATION_FIELDS]
    return _rel(one.actuator_efforts, other.actuator_efforts), max(rest)


def _row(result, k):
    """State k of a batch result (the dependent rotation's fields too)."""
    rot = result.dependent_rotation
    row = type(rot)(**{f: getattr(rot, f)[k] for f in rot.__dataclass_fields__})
    fields = [f for f in result.__dataclass_fields__ if f not in ("dependent_rotation", "redundant")]
    return type(result)(**{f: getattr(result, f)[k] for f in fields}, dependent_rotation=row,
                        redundant=result.redundant)


def test_auto_runs_the_c_evaluator_with_the_torsion_outputs(models):
    fast, slow, _ = models
    assert fast.backend == "c" and fast.backend_reason is None and slow.backend == "python"
    assert fast.out_size == slow.out_size == fast._native.n_out
    assert c_kernel.TORSION_OUTPUTS == sum(size for _, size in EXTRA_OUTPUTS)
    assert np.allclose(fast.home_quaternion, slow.home_quaternion, atol=1e-15)
    assert np.allclose(fast._home_solution, slow._home_solution, atol=1e-12)
    assert [s.branch for s in fast._solvers] == [s.branch for s in slow._solvers]


def test_c_evaluator_agrees_with_the_numpy_evaluator(models):
    """Single states warm-started along (the C warm start holds the last closed orientation), a C
    batch, and the terms after it: C and NumPy agree, the dependent rotation too."""
    fast, slow, states = models
    fast_data, slow_data = fast.create_data(), slow.create_data()
    singles, worst_rest, worst_scaled = [], 0.0, 0.0
    for s in states:
        one, other = fast.inverse_dynamics(*_args(s), data=fast_data), slow.inverse_dynamics(*_args(s), data=slow_data)
        assert abs(float(one.dependent_rotation.torsion) - s["torsion"]) < 1e-12
        efforts, rest = _deviations(one, other)
        kappa = float(np.linalg.cond(other.inverse_jacobian, 1))
        worst_scaled, worst_rest = max(worst_scaled, efforts / kappa), max(worst_rest, rest)
        singles.append(other)
        assert np.allclose(fast_data.closed_rotation, slow_data.closed_rotation, rtol=0, atol=1e-14)
        assert np.allclose(np.concatenate(fast_data.q), np.concatenate(slow_data.q), rtol=0, atol=1e-12)
    stack = [np.array([a[k] for a in map(_args, states)]) for k in range(6)]
    batch_data = fast.create_data()
    batch = fast.inverse_dynamics(*stack, data=batch_data)
    assert np.allclose(batch_data.closed_rotation, slow_data.closed_rotation, rtol=0, atol=1e-14)
    for k, other in enumerate(singles):
        efforts, rest = _deviations(_row(batch, k), other)
        worst_scaled = max(worst_scaled, efforts / float(np.linalg.cond(other.inverse_jacobian, 1)))
        worst_rest = max(worst_rest, rest)
    mass = [m.dynamics_terms(*_args(states[-1])[:4], data=dd)[0] for m, dd in ((fast, fast_data), (slow, slow_data))]
    assert _rel(mass[0], mass[1]) < 1e-12
    print(f"\n5-RRRPR: C against NumPy evaluator: max relative deviation {worst_rest:.2e} (efforts: "
          f"{worst_scaled:.2e} x kappa_1(J_s^qa))")
    assert worst_rest < 1e-12
    assert worst_scaled < EFFORT_RTOL_PER_CONDITION


def test_c_evaluator_errors_are_those_of_the_numpy_evaluator(models):
    """Outside the workspace (the closure or a leg), a non-finite input, a parallel singularity: the
    same exception and reason from both evaluators; the warm start stays."""
    fast, slow, states = models
    data = fast.create_data()
    before = data.closed_rotation.copy()
    far = list(_args(states[0]))
    far[0] = far[0] + [0.0, 0.0, 0.6]
    (t1, m1), (t2, m2) = _errors((fast, slow), lambda m: m.inverse_dynamics(*far, data=m.create_data()))
    assert t1 is t2 is IKError and m1 == m2, (m1, m2)
    with pytest.raises(IKError):
        fast.inverse_dynamics(*far, data=data)
    assert np.array_equal(data.closed_rotation, before)
    huge = list(_args(states[0]))
    huge[0] = huge[0] * 1e200
    (t1, m1), (t2, m2) = _errors((fast, slow), lambda m: m.inverse_dynamics(*huge))
    assert issubclass(t1, (IKError, StateError)) and t1 is t2, (m1, m2)
    stiff = [load_model(str(ROBOT), backend=b, max_condition=50.0) for b in ("c", "python")]
    (t1, m1), (t2, m2) = _errors(stiff, lambda m: m.inverse_dynamics(*_args(states[1])))
    assert t1 is t2 and "parallel singularity" in m1 and "parallel singularity" in m2, (m1, m2)


def test_torsion_evaluator_compiles_alone_without_warnings(tmp_path):
    """pkm_torsion.c with the frame evaluator and kernel it follows, C99 -Wall -Wextra -Werror
    -pedantic, for the 3T2R robot's layout; a model's file holds its text after the frame evaluator."""
    gcc = shutil.which("gcc")
    if not gcc:
        pytest.skip("no C compiler (gcc) on PATH")
    definition = load_definition(ROBOT)
    header = tmp_path / "layout.h"
    header.write_text(c_kernel.layout_defines(definition))
    source = REPO / "pkm_dynamics" / "artifact" / "c" / "pkm_torsion.c"
    proc = subprocess.run([gcc, *COMPILE_FLAGS, "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-include",
                           str(header), str(source), "-o", str(tmp_path / "t.so"), "-lm"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    text = c_kernel.kernel_text(definition)
    assert text.endswith(c_kernel.TORSION) and c_kernel.FRAME_KERNEL in text and "#include" not in c_kernel.TORSION
    assert source.read_text().endswith(c_kernel.TORSION)
