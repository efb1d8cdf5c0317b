"""Values files (artifact/values_file.py): deterministic, atomic writing; reading through the
definitions' safe YAML reader; every malformed or foreign file refused with one bounded line that
names the file and the key and never quotes the file's text. No model is generated here."""

import os
from pathlib import Path

import pytest

from pkm_dynamics.artifact.format import regressor_names
from pkm_dynamics.artifact.values_file import FORMAT, read_values_file, write_values_file
from pkm_dynamics.core.errors import MAX_MESSAGE, ValuesFileError
from pkm_dynamics.definition.load import load_definition

REPO = Path(__file__).resolve().parent.parent
SECRET = "Zq7SECRETtoken_longer_than_a_key"     # file text that must never appear in a message (keys: longer
# than the 20 characters up to which a plain key is shown, as the definition reader does)


@pytest.fixture(scope="module")
def definition():
    return load_definition(REPO / "test" / "robots" / "3PRR.yaml")      # a robot outside config/robots


@pytest.fixture(scope="module")
def parameters(definition):
    return {n: 0.1 + 0.37 * i / 3 for i, n in enumerate(regressor_names(definition))}


def _write(definition, parameters, path, **kw):
    return write_values_file(path, definition, 2, parameters, **kw)


def test_round_trip_is_exact_and_bytes_are_deterministic(definition, parameters, tmp_path):
    friction = {definition.actuator_names[1]: {"viscous": 0.2, "coulomb": 1.0 / 3.0}}
    source = {"command": f"pkm-dynamics identify 3PRR \u00e9\U0001F600 \"q\" \\ \n", "bags": ["a.mcap", "b c"],
              "samples": 60000, "filtered": True}
    raw = _write(definition, parameters, tmp_path / "v.yaml", friction=friction, sigma={"m1": 1e-5}, source=source)
    assert (tmp_path / "v.yaml").read_bytes() == raw
    reversed_params = dict(reversed(list(parameters.items())))
    raw2 = _write(definition, reversed_params, tmp_path / "w.yaml", friction=friction, sigma={"m1": 1e-5},
                  source=dict(reversed(list(source.items()))))
    assert raw2 == raw                                                     # key order of the inputs does not matter
    v = read_values_file(tmp_path / "v.yaml", definition)
    assert v.parameter_form == 2 and dict(v.parameters) == parameters    # floats bit for bit
    assert {k: dict(x) for k, x in v.friction.items()} == friction
    assert dict(v.sigma) == {"m1": 1e-5}
    assert v.source["command"] == source["command"] and v.source["bags"] == ("a.mcap", "b c")
    assert v.source["filtered"] is True and v.source["samples"] == 60000
    assert raw.startswith(f"format: {FORMAT}\n".encode()) and len(v.sha256) == 64
    assert [p.name for p in tmp_path.iterdir()] and not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_write_replaces_atomically_and_a_refused_write_keeps_the_old_file(definition, parameters, tmp_path):
    target, other = tmp_path / "v.yaml", tmp_path / "elsewhere.yaml"
    other.write_text("kept\n")
    os.link(other, target)                           # a hard link: replaced, never written through
    _write(definition, parameters, target)
    assert other.read_text() == "kept\n" and read_values_file(target, definition).parameters["m1"] == 0.1
    before = target.read_bytes()
    with pytest.raises(ValuesFileError, match="parameters.m1: expected a finite number"):
        _write(definition, {**parameters, "m1": float("nan")}, target)
    assert target.read_bytes() == before
    with pytest.raises(ValuesFileError, match="cannot write"):
        _write(definition, parameters, tmp_path / "no" / "such" / "folder.yaml")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["elsewhere.yaml", "v.yaml"]


def _text(definition, values, **replace):
    """A values file's lines with keys replaced (value None: the key dropped)."""
    fields = {"format": FORMAT, "robot": definition.name, "structure_sha256": definition.structure_sha256(),
              "parameter_form": "2"}
    fields.update({k: v for k, v in replace.items() if k in fields})
    lines = [f"{k}: {v}" for k, v in fields.items() if v is not None]
    params = replace.get("parameters", "parameters:\n" + "\n".join(f"  {k}: {v!r}" for k, v in values.items()))
    return "\n".join(lines + ([params] if params else []) + [replace.get("extra", "")]) + "\n"


BAD = {   # case -> (replacements, text every message must contain)
    "another_robot": ({"robot": f"{SECRET}"}, "robot: made for another robot than 3PRR"),
    "another_structure": ({"structure_sha256": "0" * 64}, "structure_sha256: made for another structure"),
    "other_format": ({"format": f"pkm_dynamics.values/9{SECRET}"}, "format: not pkm_dynamics.values/1"),
    "form_4": ({"parameter_form": "4"}, "parameter_form: expected 2 (DynPar 2) or 3"),
    "form_text": ({"parameter_form": f"'{SECRET}'"}, "parameter_form: expected 2 (DynPar 2) or 3"),
    "form_bool": ({"parameter_form": "true"}, "parameter_form: expected 2"),
    "no_parameters": ({"parameters": None}, "parameters: missing required key"),
    "parameters_list": ({"parameters": "parameters: [1, 2]"}, "parameters: expected a mapping"),
    "missing_parameter": ({"drop": "m1"}, "parameters: missing 1 DynPar 2 regressor parameter(s) of this model: m1"),
    "extra_parameter": ({"add": "mQ: 1.0"}, "parameters.mQ: not a DynPar 2 regressor parameter"),
    "nan": ({"set": "m2: .nan"}, "parameters.m2: expected a finite number"),
    "inf": ({"set": "m2: -.inf"}, "parameters.m2: expected a finite number"),
    "text_value": ({"set": f"m2: {SECRET}"}, "parameters.m2: expected a finite number, got a string"),
    "duplicate": ({"add": "m1: 2.0"}, "parameters.m1: duplicate key"),
    "unknown_top": ({"extra": f"{SECRET}: 1"}, "unknown key"),
    "friction_actuator": ({"extra": f"friction: {{{SECRET}: {{coulomb: 1.0}}}}"}, "not an actuator of 3PRR"),
    "friction_kind": ({"extra": "friction: {leg1_q1: {stiction: 1.0}}"}, "friction.leg1_q1.stiction: unknown key"),
    "friction_nan": ({"extra": "friction: {leg1_q1: {viscous: .nan}}"}, "friction.leg1_q1.viscous: expected a finite"),
    "sigma_negative": ({"extra": "sigma: {m1: -1.0}"}, "sigma.m1: expected a finite number >= 0"),
    "tag": ({"extra": f"source: !!python/object:os.system {SECRET}"}, "YAML tag not supported"),
    "syntax": ({"extra": f"source: [{SECRET}"}, "not valid YAML"),
    "yaml11_bool": ({"parameter_form": "yes"}, "parameter_form: expected 2"),
}


def _case_text(definition, parameters, replace):
    params = dict(parameters)
    if "drop" in replace:
        params.pop(replace["drop"])
    text = _text(definition, params, **{k: v for k, v in replace.items() if k not in ("drop", "add", "set")})
    if "add" in replace:
        text = text.replace("parameters:\n", f"parameters:\n  {replace['add']}\n", 1)
    if "set" in replace:
        key = replace["set"].split(":")[0]
        text = "\n".join(f"  {replace['set']}" if ln.startswith(f"  {key}:") else ln for ln in text.split("\n"))
    return text


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_values_files_are_refused_with_one_bounded_line(case, definition, parameters, tmp_path):
    replace, expected = BAD[case]
    path = tmp_path / f"{case}.yaml"
    path.write_text(_case_text(definition, parameters, replace))
    with pytest.raises(ValuesFileError) as err:
        read_values_file(path, definition)
    msg = str(err.value)
    assert expected in msg, msg
    assert msg.startswith(str(path)[:40]) and "\n" not in msg and len(msg) <= MAX_MESSAGE
    assert SECRET not in msg and err.value.reason == "values_file"


def test_the_good_text_of_the_corpus_reads(definition, parameters, tmp_path):
    path = tmp_path / "good.yaml"        # the corpus' cases differ from this file by their replacement only
    path.write_text(_case_text(definition, parameters, {}))
    assert dict(read_values_file(path, definition).parameters) == parameters


def test_limits_of_the_definition_reader_apply(definition, tmp_path):
    big = tmp_path / "big.yaml"
    big.write_bytes(b"# " + b"x" * 1_100_000 + b"\n")
    with pytest.raises(ValuesFileError, match="too large"):
        read_values_file(big, definition)
    with pytest.raises(ValuesFileError, match="not a regular file"):
        read_values_file(tmp_path, definition)
    with pytest.raises(ValuesFileError, match="cannot read"):
        read_values_file(tmp_path / "missing.yaml", definition)
    (tmp_path / "bin.yaml").write_bytes(b"format: \xff\xfe\n")
    with pytest.raises(ValuesFileError, match="not UTF-8"):
        read_values_file(tmp_path / "bin.yaml", definition)


def test_base_parameter_names_are_checked_when_known(definition, tmp_path):
    base = {"m1": 1.0, "IzzP": 0.5}
    path = tmp_path / "base.yaml"
    write_values_file(path, definition, 3, base)
    assert dict(read_values_file(path, definition).parameters) == base      # a subset of the regressor names
    assert read_values_file(path, definition, base_parameters=["m1", "IzzP"]).parameter_form == 3
    with pytest.raises(ValuesFileError, match="missing 1 base parameter.*mxP"):
        read_values_file(path, definition, base_parameters=["m1", "IzzP", "mxP"])
    with pytest.raises(ValuesFileError, match="parameters.IzzP: not a base parameter"):
        read_values_file(path, definition, base_parameters=["m1"])
    with pytest.raises(ValuesFileError, match="parameters.mQ: not a base parameter"):
        write_values_file(path, definition, 3, {"mQ": 1.0})
