"""A model with the values of a values file equals the model with those values in the definition:
DynPar 2 on a test robot outside config/robots (3PRR), DynPar 3 on 3RRR; with a payload on top;
load_model(values=...), Model.with_values_file, friction from the file, and the refusals. The
definitions with other masses have the structure and geometry of the originals, so every model
here is an artifact of the cache (no generation)."""

import json
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import load_model
from pkm_dynamics.artifact.values_file import write_values_file
from pkm_dynamics.cli.main import main
from pkm_dynamics.core.errors import ArtifactError, ValuesFileError
from pkm_dynamics.core.rotations import euler_to_matrix, matrix_to_quaternion
from pkm_reference.states import random_state

REPO = Path(__file__).resolve().parent.parent
PRR = REPO / "test" / "robots" / "3PRR.yaml"
RRR = REPO / "config" / "robots" / "3RRR.yaml"
PAYLOAD = (0.7, (0.01, -0.02, 0.03), (0.002, 0.003, 0.004, 0.0001, 0.0, -0.0002))


def heavier(path, folder):
    """A copy of the definition with every mass ×1.3 and the platform's CoM moved: other values."""
    lines = []
    for line in path.read_text().splitlines():
        if "mass:" in line and not line.lstrip().startswith("#"):
            head, _, rest = line.partition("mass:")
            number, sep, tail = rest.strip().partition(",")
            number = number.rstrip("}").strip()
            tail = ("," + tail) if sep else rest.strip()[len(number):]
            line = f"{head}mass: {float(number) * 1.3!r}{tail}"
        lines.append(line)
    out = folder / path.name
    out.write_text("\n".join(lines) + "\n")
    return out


def states(model, n, seed):
    rng = np.random.default_rng(seed)
    out = [random_state(model.values, model.platform_dof, rng) for _ in range(n)]
    return [np.array([s[k] for s in out]) for k in ("position", "quaternion", "v", "w", "a", "dw")]


def efforts(model, batch):
    return model.inverse_dynamics(*batch, data=model.create_data()).actuator_efforts


@pytest.fixture(scope="module")
def prr(tmp_path_factory):
    folder = tmp_path_factory.mktemp("values2")
    other = heavier(PRR, folder)
    return load_model(PRR), load_model(other), folder


def test_dynpar2_file_equals_the_definition_with_those_values(prr):
    base, other, folder = prr
    assert other.model_path == base.model_path and other.values_sha256 != base.values_sha256
    path = folder / "identified.yaml"
    write_values_file(path, base.definition, 2, dict(zip(other.info["regressor_parameters"],
                                                         other.dynamics_parameters())))
    for model in (base.with_values_file(path), load_model(PRR, values=path)):
        assert model.values_file.path == str(path) and model.backend == "c"
        batch = states(base, 8, 3)
        want = efforts(other, batch)
        assert np.array_equal(efforts(model, batch), want)       # the same numbers in the parameter vector
        assert np.array_equal(model.dynamics_parameters(), other.dynamics_parameters())
    own = folder / "own.yaml"          # the definition's own values: bit for bit the plain model
    write_values_file(own, base.definition, 2, dict(zip(base.info["regressor_parameters"], base.dynamics_parameters())))
    batch = states(base, 4, 4)
    assert np.array_equal(efforts(base.with_values_file(own), batch), efforts(base, batch))
    python = load_model(PRR, values=path, backend="python")
    assert python.backend == "python" and np.allclose(efforts(python, batch), efforts(other, batch), rtol=1e-9,
                                                      atol=1e-9)


def test_a_payload_on_a_file_model_adds_what_it_changes(prr):
    base, other, folder = prr
    path = folder / "identified_payload.yaml"
    write_values_file(path, base.definition, 2, dict(zip(other.info["regressor_parameters"],
                                                         other.dynamics_parameters())))
    model = base.with_values_file(path).with_payload(*PAYLOAD)
    batch = states(base, 6, 5)
    want = efforts(other.with_payload(*PAYLOAD), batch)
    assert np.abs(efforts(model, batch) - want).max() < 1e-12 * np.abs(want).max()
    assert model.values_file is not None
    with pytest.raises(ValuesFileError, match="constants: a model whose dynamics parameters come from this values"):
        base.with_values_file(path).with_values(constants={"l": 0.5})


def test_friction_comes_from_the_file(prr):
    base, _, folder = prr
    path = folder / "friction.yaml"
    write_values_file(path, base.definition, 2, dict(zip(base.info["regressor_parameters"],
                                                         base.dynamics_parameters())),
                      friction={"leg2_q1": {"viscous": 3.0, "offset": 0.25}})
    model = base.with_values_file(path)
    assert np.array_equal(model.friction, [[0, 0, 0], [0, 3.0, 0.25], [0, 0, 0]])
    batch = states(base, 5, 6)
    plain = base.inverse_dynamics(*batch, data=base.create_data())
    got = efforts(model, batch)
    want = plain.actuator_efforts.copy()
    want[:, 1] += 3.0 * plain.actuator_velocities[:, 1] + 0.25
    assert np.abs(got - want).max() < 1e-12 * np.abs(want).max()


def test_dynpar3_file_equals_the_definition_with_those_values(tmp_path):
    other_path = heavier(RRR, tmp_path)
    base, other = load_model(RRR, parameters=3), load_model(other_path, parameters=3)
    assert other.model_path == base.model_path
    path = tmp_path / "base.yaml"
    write_values_file(path, base.definition, 3, dict(other.base_parameters), base_parameters=list(base.base_parameters))
    model = load_model(RRR, values=path)            # form 3: the DynPar 3 artifact
    assert model.info["parameter_form"] == 3 and dict(model.base_parameters) == dict(other.base_parameters)
    batch = states(base, 8, 7)
    want = efforts(other, batch)
    assert np.array_equal(efforts(model, batch), want)
    with_payload = efforts(model.with_payload(*PAYLOAD), batch)
    want_payload = efforts(other.with_payload(*PAYLOAD), batch)
    assert np.abs(with_payload - want_payload).max() < 1e-10 * np.abs(want_payload).max()
    with pytest.raises(ArtifactError, match="only the base parameters are known"):
        model.dynamics_parameters()
    with pytest.raises(ValuesFileError, match="parameter_form: a DynPar 3 values file needs a model generated with "
                                              "--parameters 3"):
        load_model(RRR).with_values_file(path)
    with pytest.raises(ValuesFileError, match="parameters=2 was asked for"):
        load_model(RRR, values=path, parameters=2)


def test_a_bad_file_is_refused_by_load_model(prr, tmp_path):
    base, _, _ = prr
    bad = tmp_path / "bad.yaml"
    write_values_file(bad, base.definition, 2, dict(zip(base.info["regressor_parameters"], base.dynamics_parameters())))
    bad.write_text(bad.read_text().replace("  m1: ", "  m1: .nan #", 1))
    with pytest.raises(ValuesFileError, match="parameters.m1: expected a finite number"):
        load_model(PRR, values=bad)
    with pytest.raises(ValuesFileError, match="robot: made for another robot than 3RRR"):
        load_model(RRR, values=bad)


def test_cli_evaluating_commands_take_values(prr, tmp_path, capsys):
    base, other, _ = prr
    path = tmp_path / "cli.yaml"
    write_values_file(path, base.definition, 2, dict(zip(other.info["regressor_parameters"],
                                                         other.dynamics_parameters())),
                      friction={"leg1_q1": {"offset": 0.5}})
    pose = ["--pose-euler", "0.01", "-0.005", "0", "0", "0", "0.05", "--twist", "0.05", "0", "0", "0", "0", "0.2",
            "--json"]
    assert main(["eval", str(PRR), *pose, "--values", str(path)]) == 0
    got = json.loads(capsys.readouterr().out)["effort"]
    quaternion = matrix_to_quaternion(euler_to_matrix([0, 0, 0.05], other.definition.euler))
    r = other.inverse_dynamics([0.01, -0.005, 0], quaternion, [0.05, 0, 0], [0, 0, 0.2])
    want = r.actuator_efforts + np.array([0.5, 0.0, 0.0])
    assert np.allclose(got, want, rtol=1e-12, atol=1e-12)
    assert main(["info", str(PRR), "--values", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["values_file"]["sha256"] == base.with_values_file(path).values_file.sha256
    assert main(["eval", str(RRR), "--values", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pkm-dynamics: values_file: ") and "robot: made for another robot than 3RRR" in err
    assert err.count("\n") == 1
