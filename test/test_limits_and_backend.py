"""Optional joint limits and the never-silent C/NumPy backend choice.

Limits: the 6UPS has a stroke of [0.45, 0.80] m, so z = 5 m is outside the workspace on both
backends, single and batch; the leg length that the message reports is checked against the
geometry (|B_i - A_i| from the values, no IK). Limits are values: expressions of constants work,
bad ones are DefinitionErrors with the key path, and a definition without them is unchanged.

Backend: a missing library is rebuilt from the artifact's verified C source; without a compiler
or with a failing one the model says why (``backend_reason``, a FallbackWarning with 'auto', an
ArtifactError naming the cause with backend='c').
"""

import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import ArtifactError, DefinitionError, IKError, load_model
from pkm_dynamics.runtime.native import FallbackWarning

ROBOTS_DIR = Path(__file__).resolve().parent.parent / "config" / "robots"


def model_for(name, backend, **kw):
    try:
        return load_model(ROBOTS_DIR / f"{name}.yaml", backend=backend, **kw)
    except ArtifactError as exc:
        pytest.skip(f"no {backend} backend: {exc}")


def leg_lengths(model, position):
    """|B_i - A_i| of the 6UPS legs at an unrotated pose, from the values alone."""
    return np.array([np.linalg.norm(np.asarray(position) + leg.coupling - leg.base_position)
                     for leg in model.values.legs])


@pytest.mark.parametrize("backend", ["c", "python"])
def test_6ups_at_z_5_is_outside_the_workspace(backend):
    m = model_for("6UPS", backend)
    assert m.values.limits[2] == (0.45, 0.80)
    lengths = leg_lengths(m, [0, 0, 5.0])
    assert np.all(lengths > 0.8)
    with pytest.raises(IKError) as ei:
        m.inverse_dynamics([0, 0, 5.0], [0, 0, 0, 1])
    msg = str(ei.value)
    assert re.search(r"outside the workspace: leg 1 joint 3 stroke [0-9.]+ > 0\.8", msg), msg
    assert abs(float(msg.split("stroke ")[1].split()[0]) - lengths[0]) < 5e-3
    with pytest.raises(IKError) as ei:
        m.inverse_dynamics(np.array([[0, 0, 0.6], [0, 0, 0.61], [0, 0, 5.0]]), np.tile([0, 0, 0, 1.0], (3, 1)),
                           *[np.zeros((3, 3))] * 4)
    assert "state 2" in str(ei.value) and "stroke" in str(ei.value)
    with pytest.raises(IKError):
        m.inverse_dynamics([0, 0, 0.3], [0, 0, 0, 1])      # below the stroke (< 0.45 m)
    # inside, close to the upper limit: still a result, the stroke is what the geometry says
    z = 0.70
    r = m.inverse_dynamics([0, 0, z], [0, 0, 0, 1])
    assert np.allclose(r.actuator_positions, leg_lengths(m, [0, 0, z]), atol=1e-9)


def test_limits_are_values_and_checked(robot_copy):
    """A revolute range given by expressions: the 3RRR elbow q2 (1.86 rad at home) limited to
    [0, 6*l2] = [0, 2.1] rad; at x = 0.1 m leg 1's elbow would need about 2.18 rad."""
    base = load_model(ROBOTS_DIR / "3RRR.yaml")
    assert base.inverse_dynamics([0.1, 0, 0], [0, 0, 0, 1]).leg_joint_positions[0][1] > 2.15
    row = "  - {type: R, d: l1}          # q2"
    path = robot_copy("3RRR", {row: '  - {type: R, d: l1, limits: ["0", "6*l2"]}   # q2'})
    limited = load_model(path)
    assert limited.values.limits[1] == pytest.approx((0.0, 2.1))
    assert limited.values_sha256 == base.values_sha256          # the dynamics values are the same
    for backend in ("c", "python"):
        m = load_model(path, backend=backend)
        r = m.inverse_dynamics([0.05, 0, 0], [0, 0, 0, 1])       # inside: the same result as without limits
        assert np.allclose(r.actuator_efforts, base.inverse_dynamics([0.05, 0, 0], [0, 0, 0, 1]).actuator_efforts,
                           rtol=0, atol=1e-12)
        with pytest.raises(IKError) as ei:
            m.inverse_dynamics([0.1, 0, 0], [0, 0, 0, 1])
        assert "outside the workspace: leg 1 joint 2 angle 2.18 > 2.1" in str(ei.value)
    # limits that exclude home itself make the definition invalid
    path = robot_copy("3RRR", {row: "  - {type: R, d: l1, limits: [0, 1.5]}   # q2"}, filename="tight.yaml")
    with pytest.raises(DefinitionError) as ei:
        load_model(path)
    assert "outside the workspace" in str(ei.value)


@pytest.mark.parametrize("limits,words", [
    ("[0.8, 0.45]", ["chain[2].limits", "below"]),
    ("[0.45]", ["chain[2].limits", "2 numbers"]),
    ("[0.45, foo]", ["chain[2].limits[1]", "unknown name"]),   # the name itself is never quoted
])
def test_bad_limits_are_definition_errors(robot_copy, limits, words):
    path = robot_copy("6UPS", {"limits: [0.45, 0.80]": f"limits: {limits}"})
    with pytest.raises(DefinitionError) as ei:
        load_model(path)
    for w in words:
        assert w in str(ei.value)


def test_limits_on_the_coupling_joint_are_refused(robot_copy):
    path = robot_copy("6UPS", {"  - {type: R}                       # q4: coupling joint":
                               "  - {type: R, limits: [-1, 1]}     # q4: coupling joint"})
    with pytest.raises(DefinitionError) as ei:
        load_model(path)
    assert "chain[3].limits" in str(ei.value) and "not supported" in str(ei.value)


# --------------------------------------------------------------------------------------- backend
def test_backend_reason():
    assert model_for("3RRR", "python").backend_reason == "backend='python' requested"
    c = model_for("3RRR", "c")
    assert c.backend == "c" and c.backend_reason is None


def artifact_copy(tmp_path):
    import shutil

    src = model_for("3RRR", "c").model_path
    dst = tmp_path / "models" / src.name
    shutil.copytree(src, dst)
    return dst


def test_missing_library_is_rebuilt(tmp_path):
    folder = artifact_copy(tmp_path)
    (folder / json.loads((folder / "model.json").read_text())["c_library"]["file"]).unlink()
    with warnings.catch_warnings():
        warnings.simplefilter("error", FallbackWarning)
        m = load_model(ROBOTS_DIR / "3RRR.yaml", model_dir=folder.parent, generate=False)
    assert m.backend == "c" and m.backend_reason is None
    ref = model_for("3RRR", "c").inverse_dynamics([0.01, 0, 0], [0, 0, 0, 1], [0.1, 0, 0])
    assert np.array_equal(m.inverse_dynamics([0.01, 0, 0], [0, 0, 0, 1], [0.1, 0, 0]).actuator_efforts,
                          ref.actuator_efforts)


@pytest.mark.parametrize("env,cause", [({"CC": "", "PATH": ""}, "no C compiler"),
                                       ({"CC": "/bin/false"}, "build failed")])
def test_fallback_says_why(tmp_path, monkeypatch, env, cause):
    folder = artifact_copy(tmp_path)
    (folder / json.loads((folder / "model.json").read_text())["c_library"]["file"]).unlink()
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    with pytest.warns(FallbackWarning, match=cause):
        m = load_model(ROBOTS_DIR / "3RRR.yaml", model_dir=folder.parent, generate=False)
    assert m.backend == "python" and cause in m.backend_reason
    with pytest.raises(ArtifactError, match=cause):
        load_model(ROBOTS_DIR / "3RRR.yaml", model_dir=folder.parent, generate=False, backend="c")


def test_unverified_source_is_not_compiled(tmp_path):
    folder = artifact_copy(tmp_path)
    info = json.loads((folder / "model.json").read_text())
    (folder / info["c_library"]["file"]).unlink()
    source = folder / info["c_library"]["source"]
    source.write_text(source.read_text() + "\n/* edited */\n")
    with pytest.warns(FallbackWarning, match="checksum"):
        m = load_model(ROBOTS_DIR / "3RRR.yaml", model_dir=folder.parent, generate=False)
    assert m.backend == "python"
