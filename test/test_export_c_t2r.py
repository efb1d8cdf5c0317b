"""`pkm-dynamics export --lang c` of a 3T2R platform (5-RRRPR, outside config/robots): the strict
C99 library against the Python model (its C evaluator, the same kernel) and the NumPy evaluator,
and independently against the Pinocchio reference's efforts and closed states
(test/pkm_reference/tool_axis_reference.py); the dependent rotation in the result; M, c, g, Y and
J_s^qa against the Python model and the identities τ_s = M s̈ + c + g = Y p; forward dynamics
inverting the inverse model; the home closed in C (values_update, set_gravity)."""

import shutil
import warnings

import numpy as np
import pytest

from pkm_dynamics import IKError, StateError, load_model
from pkm_dynamics.core.rotations import matrix_to_quaternion, quaternion_to_matrix
from pkm_reference.tool_axis_reference import TiltTrajectory, ToolAxisReference
from test_export_c import Built, lines_of

pytestmark = pytest.mark.skipif(not shutil.which("gcc"), reason="no C compiler (gcc) on PATH")
TOL = 1e-12


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    built = Built("5RRRPR", tmp_path_factory.mktemp("export_5RRRPR"))
    model = load_model(built.path)
    d, values = model.definition, model.values
    ref = ToolAxisReference(d, values)
    traj = TiltTrajectory(values.home_position, tilt=0.15, seed=4)
    states = [ref.state(traj, t) for t in np.linspace(0.0, 1.4, 6)]
    return built, model, ref, states


def _row(s):
    return np.concatenate([s["position"], matrix_to_quaternion(s["rotation_in"]), s["v"], s["w_in"], s["a"],
                           s["dw_in"]])


def _numbers(line):
    return np.array([float(x) for x in line.split()])


def _python(model, rows, data):
    out = []
    for r in rows:
        try:
            out.append(model.inverse_dynamics(r[:3], r[3:7], r[7:10], r[10:13], r[13:16], r[16:19], data=data))
        except (IKError, StateError) as exc:
            out.append(exc)
    return out


def test_eval_tool_against_the_library_and_the_reference(setup):
    """Efforts along the states (warm-started), with an unreachable state, a NaN and a rate along
    the tool axis in between: the same numbers as the Python model, the same verdicts, and the
    Pinocchio reference's efforts."""
    built, model, ref, states = setup
    rows = [_row(s) for s in states]
    far, nan, along = rows[1].copy(), rows[0].copy(), rows[3].copy()
    far[2] += 3.0
    nan[14] = np.nan
    along[10:13] += 1e-3 * states[2]["rotation_in"][:, 2]
    rows.insert(2, far)
    rows.insert(4, nan)
    rows.insert(5, along)
    lines = built.run(built.eval, stdin=lines_of(rows))
    expected = _python(model, rows, model.create_data())
    assert len(lines) == len(rows)
    verdicts = {2: "TORSION_NOT_CONVERGED", 4: "NONFINITE_INPUT", 5: "DOF_VIOLATION"}
    good = 0
    for k, (line, exp) in enumerate(zip(lines, expected)):
        if k in verdicts:
            assert isinstance(exp, (IKError, StateError)) and line.split()[:2] == ["error", verdicts[k]], (k, line)
            continue
        got = _numbers(line)
        assert np.max(np.abs(got - exp.actuator_efforts)) <= TOL * max(1.0, np.max(np.abs(exp.actuator_efforts)))
        s = states[good]
        want = ref.inverse_dynamics_closed(s)["actuator_efforts"]
        assert np.max(np.abs(got - want)) <= 1e-9 * np.max(np.abs(want)), (k, got, want)
        good += 1
    assert good == len(states)


def test_result_carries_the_dependent_rotation(setup):
    """psi, the orientation, w and dw (with their dependent parts) and tau_s6 of the C library: the
    reference's closed states, and the Python model's (and its NumPy evaluator's) results."""
    built, model, ref, states = setup
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # the NumPy fallback warning of backend='python'
        slow = load_model(built.path, backend="python")
    rows = [_row(s) for s in states]
    lines = built.run(built.driver, ["torsion"], lines_of(rows))
    mine, numpy = _python(model, rows, model.create_data()), _python(slow, rows, slow.create_data())
    n = model.dof
    for line, s, r, o in zip(lines, states, mine, numpy):
        got = _numbers(line)
        psi, quat, w, dw, wrench = got[n], got[n + 1:n + 5], got[n + 5:n + 8], got[n + 8:n + 11], got[n + 11:]
        assert abs(psi - s["torsion"]) < 1e-12
        closed = np.array(matrix_to_quaternion(s["rotation"]))
        assert min(np.max(np.abs(quat - closed)), np.max(np.abs(quat + closed))) < 1e-12
        assert np.max(np.abs(w - s["w"])) <= 1e-12 * np.max(np.abs(s["w"]))
        assert np.max(np.abs(dw - s["dw"])) <= 1e-9 * np.max(np.abs(s["dw"]))
        dr, do = r.dependent_rotation, o.dependent_rotation
        for ours, lib, npy in ((psi, dr.torsion, do.torsion), (w, dr.angular_velocity, do.angular_velocity),
                               (dw, dr.angular_acceleration, do.angular_acceleration),
                               (wrench, dr.full_wrench, do.full_wrench)):
            scale = max(1e-300, float(np.max(np.abs(lib))))
            assert np.max(np.abs(ours - lib)) <= TOL * scale and np.max(np.abs(ours - npy)) <= TOL * scale


def test_terms_regressor_and_jacobian(setup):
    built, model, ref, states = setup
    rows = [_row(s) for s in states[:4]]
    out = built.run(built.driver, ["terms"], lines_of(rows))
    n, p = model.dof, model.dynamics_parameters()
    for k, (r, s) in enumerate(zip(rows, states)):
        terms, y, jac = (_numbers(line) for line in out[3 * k:3 * k + 3])
        m, c, g = model.dynamics_terms(r[:3], r[3:7], r[7:10], r[10:13])
        assert np.allclose(terms, np.concatenate([m.ravel(), c, g]), rtol=1e-12, atol=1e-12)
        yp, _ = model.regressor(r[:3], r[3:7], r[7:10], r[10:13], r[13:16], r[16:19])
        assert np.allclose(y, yp.ravel(), rtol=1e-12, atol=1e-12)
        res = model.inverse_dynamics(r[:3], r[3:7], r[7:10], r[10:13], r[13:16], r[16:19])
        assert np.allclose(jac.reshape(n, n), res.inverse_jacobian, rtol=1e-12, atol=1e-12)
        # independent of the code under test: tau_s = Y p = M s'' + c + g, s'' = [a; dw.x_P; dw.y_P]
        rot = s["rotation"]
        sdd = np.concatenate([s["a"], [s["dw"] @ rot[:, 0], s["dw"] @ rot[:, 1]]])
        assert np.allclose(y.reshape(n, -1) @ p, res.platform_wrench, rtol=1e-10, atol=1e-10)
        assert np.allclose(terms[:n * n].reshape(n, n) @ sdd + terms[n * n:n * n + n] + terms[n * n + n:],
                           res.platform_wrench, rtol=1e-10, atol=1e-10)


def test_forward_dynamics_inverts_the_inverse_model(setup):
    """The efforts of each state's motion drive the exported forward dynamics to that state's free
    accelerations s'' = [a; dw.x_P; dw.y_P] (the reference's closed dw)."""
    built, model, ref, states = setup
    out = built.run(built.driver, ["forward"] + ["0"] * model.dof, lines_of([_row(s) for s in states[:3]]))
    for k, s in enumerate(states[:3]):
        acc = _numbers(out[2 * k + 1])
        rot = s["rotation"]
        sdd = np.concatenate([s["a"], [s["dw"] @ rot[:, 0], s["dw"] @ rot[:, 1]]])
        assert np.max(np.abs(acc - sdd)) <= 1e-8 * np.max(np.abs(sdd)), (acc, sdd)


def test_home_closed_in_c(setup, tmp_path):
    """values_update solves the home (the legs' loop closure, then the legs) in C from the exported
    seeds; set_gravity too; and from a home orientation about the tool axis far from the closed one
    (the definition's home with euler [0.1, 0.05, 0.3]: 0.3 rad to close): the efforts stay those of
    the Python model with those values."""
    built, model, ref, states = setup
    rows = [_row(s) for s in states[:4]]
    text = built.path.read_text()
    assert "  euler: [0, 0, 0]\n" in text
    turned = tmp_path / "5RRRPR_turned.yaml"
    turned.write_text(text.replace("  euler: [0, 0, 0]\n", "  euler: [0.1, 0.05, 0.3]\n"))
    other = load_model(turned)
    home = np.asarray(other.values.home_rotation, float)
    assert abs(float(np.arctan2(home[1, 0], home[0, 0]))) > 0.25          # the input's turn about z ...
    assert np.max(np.abs(other.closed_home_rotation - home)) > 0.2         # ... which the legs undo
    gravity = [1.2, -2.5, -9.1]
    for args, other in ((["update"], model), (["gravity", *gravity], model.with_values(gravity=gravity)),
                        (["home", *home.ravel()], other)):
        lines = built.run(built.driver, args, lines_of(rows))
        for line, exp in zip(lines, _python(other, rows, other.create_data())):
            got = _numbers(line)
            assert np.max(np.abs(got - exp.actuator_efforts)) <= TOL * np.max(np.abs(exp.actuator_efforts)), args


def _fk_driver(built):
    """test/export_c/fk_driver.c against the exported library: per line of actuator positions
    "OK iterations x y z qx qy qz qw" or "error STATUS", each from the last solution (first: home)."""
    from test_export_c import cc, HERE, STRICT

    exe = built.root / "fk_driver"
    if not exe.exists():
        source = built.root / "fk_driver.c"
        source.write_text((HERE / "export_c" / "fk_driver.c").read_text().replace("pkm_X", built.prefix)
                          .replace("PKM_X", built.prefix.upper()))
        cc(*STRICT, "-O2", "-I", built.dir / "include", source, built.obj, "-lm", "-o", exe)
    return exe


def test_forward_kinematics_of_the_library(setup):
    """pkm_<name>_forward_kinematics of the reference's actuator positions (its own closure's leg
    joints) gives the reference's position and tool axis (1e-9), the Python forward kinematics'
    pose from the same start (1e-10) in as many Newton iterations (both step the tilts about the
    closed orientation's x and y axes, J_s^qa's columns), and the IK gives the actuator positions back.
    A pose beyond the parallel singularity (0.08 rad about y at home's position, det J_s^qa of the
    other sign): from home the home-mode pose of the same actuator positions, as the Python one;
    with the home mode's sign flipped every solution is refused."""
    built, model, ref, states = setup
    exe = _fk_driver(built)
    home = np.asarray(model.values.home_position, float)
    tilt = 0.08
    beyond = np.array([[np.cos(tilt), 0.0, np.sin(tilt)], [0.0, 1.0, 0.0], [-np.sin(tilt), 0.0, np.cos(tilt)]])
    other = ToolAxisReference(model.definition, model.values)
    q_beyond = _actuators(other, other.closed_pose(home, beyond)[2])
    targets = [q_beyond] + [_actuators(ref, s["q"]) for s in states]
    lines = built.run(exe, stdin=lines_of(targets))
    assert len(lines) == len(targets) and all(line.startswith("OK ") for line in lines), lines
    start = (home, matrix_to_quaternion(np.asarray(model.values.home_rotation, float)))
    zero = np.zeros(3)
    for k, (line, q_a) in enumerate(zip(lines, targets)):
        got = _numbers(line[3:])
        iterations, position, quaternion = int(got[0]), got[1:4], got[4:8]
        axis = quaternion_to_matrix(quaternion)[:, 2]
        p_py, quat_py, it_py = model.forward_kinematics(q_a, initial_pose=start)
        assert np.max(np.abs(position - p_py)) < 1e-10, k
        assert np.max(np.abs(axis - quaternion_to_matrix(quat_py)[:, 2])) < 1e-10, k
        back = model.inverse_dynamics(position, quaternion, zero, zero, zero, zero).actuator_positions
        assert np.max(np.abs(back - q_a)) < 1e-11 and iterations == it_py, (k, iterations, it_py)
        if k == 0:
            assert np.linalg.norm(position - home) > 0.03     # not the pose beyond the singularity
        else:
            s = states[k - 1]
            assert np.max(np.abs(position - s["position"])) < 1e-9 and np.max(np.abs(axis - s["rotation"][:, 2])) < 1e-9
        start = (position, quaternion)
    assert built.run(exe, ["flip"], lines_of(targets[1:3])) == ["error FK_OTHER_ASSEMBLY_MODE"] * 2


def _actuators(ref, q):
    return np.array([q[i][leg.active] for i, leg in enumerate(ref.legs)])
