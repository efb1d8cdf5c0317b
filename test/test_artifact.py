"""The precompiled model artifact.

model.json provenance fields; loading never imports SymPy; a stale or edited artifact is refused
with a message that says how to regenerate; the artifact folder follows the structure (not the
values); an interrupted generation leaves no half model; --fold-values gives the same efforts and
refuses other values.
"""

import datetime
import hashlib
import importlib.metadata
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import pkm_dynamics
from pkm_dynamics import ArtifactError, PkmDynamicsError, load_model
from pkm_dynamics.artifact.format import (MODEL_FILE, PROVENANCE_FILE, artifact_dir, exec_verified,
                                          manifest_sha256, read_artifact, seal)
from pkm_dynamics.definition.load import load_definition

REPO = Path(__file__).resolve().parent.parent
ROBOTS = sorted(p.stem for p in (REPO / "config" / "robots").glob("*.yaml"))
PYTHON = str(REPO / ".venv" / "bin" / "python") if (REPO / ".venv" / "bin" / "python").is_file() else sys.executable
REQUIRED = ("robot", "structure_sha256", "values_sha256", "generator_version", "sympy_version", "actuator_names",
            "dof", "operation_counts", "manifest_sha256")
PROVENANCE = ("created", "generation_seconds", "compile_seconds")     # provenance.json: varies run to run
FUNCTIONS = ("platform_wrench", "inverse_jacobian", "dynamics_terms", "leg_ik")
STATE = ([0.01, -0.015, 0.0], [0.0, 0.0, np.sin(0.04), np.cos(0.04)], [0.2, -0.1, 0.0], [0.0, 0.0, 0.5],
         [1.0, 0.5, 0.0], [0.0, 0.0, -2.0])


def rel(a, b, floor=1e-9):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), floor))


def assert_regen_message(exc, definition_source=None):
    msg = str(exc)
    assert isinstance(exc, ArtifactError) and exc.reason == "artifact"
    assert "pkm-dynamics generate" in msg, msg
    if definition_source:
        assert str(definition_source) in msg, msg
    return msg


# --------------------------------------------------------------------------------------- model.json
@pytest.mark.parametrize("robot", ROBOTS)
def test_model_json_provenance(models, robot):
    model = models[robot]
    info = json.loads((model.model_path / MODEL_FILE).read_text())
    missing = [k for k in REQUIRED if k not in info]
    assert not missing, missing
    raw = yaml.safe_load((REPO / "config" / "robots" / f"{robot}.yaml").read_text())
    d = model.definition
    assert info["robot"] == raw["name"]
    assert re.fullmatch(r"[0-9a-f]{64}", info["structure_sha256"])
    assert info["structure_sha256"] == d.structure_sha256()
    assert re.fullmatch(r"[0-9a-f]{64}", info["values_sha256"])
    # (values_sha256: the values the artifact was generated and validated with; any dimensioning)
    assert info["generator_version"] == pkm_dynamics.__version__
    assert info["sympy_version"] == importlib.metadata.version("sympy")
    prov = json.loads((model.model_path / PROVENANCE_FILE).read_text())
    assert sorted(prov) == sorted(PROVENANCE) and not set(prov) & set(info)
    created = datetime.datetime.fromisoformat(prov["created"])
    assert created.tzinfo is not None
    assert created <= datetime.datetime.now(datetime.timezone.utc) + datetime.timedelta(seconds=5)
    assert isinstance(prov["generation_seconds"], (int, float)) and not isinstance(prov["generation_seconds"], bool)
    assert 0 < prov["generation_seconds"] < 600
    assert model.info["created"] == prov["created"]        # shown by `info`, merged in after verification
    assert info["manifest_sha256"] == manifest_sha256(info)
    # actuator names from the YAML itself: actuator_name or leg<i>_q<active_joint>
    want = [leg.get("actuator_name", f"leg{i}_q{leg['active_joint']}") for i, leg in enumerate(raw["legs"], 1)]
    assert info["actuator_names"] == want == list(model.actuator_names)
    assert info["dof"] == len(raw["platform_dof"]) == model.dof
    oc = info["operation_counts"]
    for f in FUNCTIONS:
        # J_s^qa of a platform without rotation is the legs' B⁻¹ rows from the IK: 0 operations
        assert type(oc[f]) is int and (oc[f] > 0 or (f == "inverse_jacobian" and not set(raw["platform_dof"])
                                                       & {"rx", "ry", "rz"})), (f, oc.get(f))
    # τ_s contains every leg's projected dynamics: far more work than one leg IK step
    assert oc["platform_wrench"] > len(raw["legs"]) * oc["leg_ik"] / 2
    # the recorded checksum is the module's
    module = model.model_path / info.get("module", "model_functions.py")
    assert hashlib.sha256(module.read_bytes()).hexdigest() == info["module_sha256"]


def test_artifact_folder_is_named_after_robot_and_structure(models):
    for name, model in models.items():
        assert model.model_path.parent == Path(os.environ["PKM_DYNAMICS_CACHE"])
        assert model.model_path.name.startswith(f"{model.definition.name}-")
        assert model.definition.structure_sha256()[:16] in model.model_path.name


# --------------------------------------------------------------------------------------- no SymPy at load
@pytest.mark.parametrize("robot", ["3RRR", "6UPS"])
def test_loading_an_artifact_does_not_import_sympy(models, robot):
    assert (models[robot].model_path / MODEL_FILE).is_file()       # generated by the fixture
    code = ("import sys\n"
            "from pkm_dynamics import load_model\n"
            f"m = load_model({robot!r}, generate=False)\n"
            "r = m.inverse_dynamics(m.home_position, m.home_quaternion)\n"
            "m.dynamics_terms(m.home_position, m.home_quaternion)\n"
            "assert 'sympy' not in sys.modules, 'sympy imported'\n"
            "assert not [k for k in sys.modules if k.startswith('pkm_dynamics.generator')], 'generator imported'\n"
            "print('ok', len(r.actuator_efforts))\n")
    out = subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, timeout=60, cwd=REPO,
                         env=dict(os.environ))
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == f"ok {models[robot].dof}"


def test_loading_a_model_again_compiles_its_module_once_into_a_fresh_module(models):
    """A lifecycle node loads its model at every configure: the same verified bytes are compiled
    once (format._CODE_CACHE; compiling 6UPS's module anew grew the node by about 50 kB per
    configure, bench/soak.py) and executed into a fresh module each time."""
    model = models["3RRR"]
    definition = load_definition(model.definition.source)
    _, first = read_artifact(model.model_path, definition)
    _, second = read_artifact(model.model_path, definition)
    assert first is not second
    for name in ("leg_ik", "dynamics_terms"):
        assert getattr(first, name) is not getattr(second, name)
        assert getattr(first, name).__code__ is getattr(second, name).__code__
    other = exec_verified(b"def leg_ik():\n    return 1\n", "other", model.model_path / "other.py")
    assert other.leg_ik.__code__ is not first.leg_ik.__code__ and other.leg_ik() == 1


# --------------------------------------------------------------------------------------- stale / damaged
def _edit_json(folder, **changes):
    """Change model.json fields and recompute the manifest checksum (as a generator would)."""
    path = folder / MODEL_FILE
    info = json.loads(path.read_text())
    info.update(changes)
    path.write_text(json.dumps(seal({k: v for k, v in info.items() if k != "manifest_sha256"}), indent=2))


def test_stale_structure_hash_is_refused(models, model_dir_copy):
    model = models["3RRR"]
    base = model_dir_copy(model)
    folder = base / model.model_path.name
    assert load_model("3RRR", model_dir=base, generate=False).model_path == folder   # the copy loads
    _edit_json(folder, structure_sha256="0" * 64)
    for generate in (False, True):     # never silently regenerated over, never loaded
        with pytest.raises(ArtifactError) as ei:
            load_model("3RRR", model_dir=base, generate=generate)
        msg = assert_regen_message(ei.value, model.definition.source)
        assert "stale" in msg
    assert json.loads((folder / MODEL_FILE).read_text())["structure_sha256"] == "0" * 64


def test_artifact_of_another_generator_format_is_regenerated(models, model_dir_copy):
    """A model made by an older pkm_dynamics (same structure, older artifact format) is not used as
    it is: regenerated when generation is allowed, refused with a regenerate hint when not."""
    model = models["3RRR"]
    base = model_dir_copy(model)
    folder = base / model.model_path.name
    _edit_json(folder, artifact_format=0, generator_version="0.0.1")
    with pytest.raises(ArtifactError) as ei:
        load_model("3RRR", model_dir=base, generate=False)
    assert "format 0" in str(ei.value)
    assert_regen_message(ei.value, model.definition.source)
    fresh = load_model("3RRR", model_dir=base)
    assert fresh.info["artifact_format"] == pkm_dynamics.artifact.format.ARTIFACT_FORMAT
    assert rel(fresh.inverse_dynamics([0.01, 0, 0], [0, 0, 0, 1]).actuator_efforts,
               model.inverse_dynamics([0.01, 0, 0], [0, 0, 0, 1]).actuator_efforts) < 1e-12


def test_edited_module_is_refused(models, model_dir_copy):
    model = models["3RRR"]
    base = model_dir_copy(model)
    folder = base / model.model_path.name
    module = folder / json.loads((folder / MODEL_FILE).read_text())["module"]
    module.write_text(module.read_text().replace("def platform_wrench", "def platform_wrench", 1) + "\n# edited\n")
    with pytest.raises(ArtifactError) as ei:
        load_model("3RRR", model_dir=base, generate=False)
    msg = assert_regen_message(ei.value)
    assert "checksum" in msg


def test_edited_compiled_library_is_refused(models, model_dir_copy):
    model = models["3RRR"]
    lib = (model.info.get("c_library") or {})
    if not lib.get("available"):
        pytest.skip("artifact has no compiled library")
    base = model_dir_copy(model)
    path = base / model.model_path.name / lib["file"]
    path.write_bytes(path.read_bytes() + b"\0")
    with pytest.raises(ArtifactError) as ei:
        load_model("3RRR", model_dir=base, generate=False)
    assert_regen_message(ei.value)


@pytest.mark.parametrize("damage", ["not json", "missing module", "empty"])
def test_damaged_artifact_is_refused(models, model_dir_copy, damage):
    model = models["3RRR"]
    base = model_dir_copy(model)
    folder = base / model.model_path.name
    if damage == "not json":
        (folder / MODEL_FILE).write_text("{ truncated")
    elif damage == "missing module":
        (folder / json.loads((folder / MODEL_FILE).read_text())["module"]).unlink()
    else:
        (folder / MODEL_FILE).write_text("{}")
    with pytest.raises(ArtifactError) as ei:
        load_model("3RRR", model_dir=base, generate=False)
    assert_regen_message(ei.value)


def test_no_artifact_and_generate_false(tmp_path):
    with pytest.raises(ArtifactError) as ei:
        load_model("3RRR", model_dir=tmp_path / "empty", generate=False)
    assert_regen_message(ei.value)
    assert not (tmp_path / "empty").exists() or not any((tmp_path / "empty").iterdir())


# --------------------------------------------------------------------------------------- structure vs values
def test_chain_literal_changes_the_artifact_folder(models, robot_copy):
    original = models["3RRR"].definition
    same = load_definition(robot_copy("3RRR"))
    assert artifact_dir(same) == artifact_dir(original)
    changed = {
        "theta literal": {"- {type: R, d: l1}": "- {type: R, d: l1, theta: 0.1}"},
        "alpha literal": {"- {type: R, d: l2}": "- {type: R, d: l2, alpha: 0}"},   # 0 is the default: same
        "expression -> literal": {"- {type: R, d: l1}": "- {type: R, d: 0.4}"},
        "actuation": {"active_joint: 1\n    ik_seed": "active_joint: 2\n    ik_seed"},
    }
    for label, repl in changed.items():
        d = load_definition(robot_copy("3RRR", repl, filename=f"{label.replace(' ', '_')}.yaml"))
        if label == "alpha literal":
            assert artifact_dir(d) == artifact_dir(original), label
            continue
        assert d.structure_sha256() != original.structure_sha256(), label
        assert artifact_dir(d) != artifact_dir(original), label
        # and the original artifact is refused for it
        with pytest.raises(ArtifactError) as ei:
            read_artifact(models["3RRR"].model_path, d)
        assert "stale" in str(ei.value)


def test_values_do_not_change_the_artifact_folder(models, robot_copy):
    original = models["3RRR"].definition
    d = load_definition(robot_copy("3RRR", {"l1: 0.40": "l1: 0.43", "mass: 2.5": "mass: 3.5",
                                            "gravity: [0, 0, -9.81]": "gravity: [0, -9.81, 0]"}))
    assert d.structure_sha256() == original.structure_sha256()
    assert d.values().sha256() != original.values().sha256()
    assert artifact_dir(d) == artifact_dir(original)
    m = load_model(d.source, generate=False)        # loads the cached artifact, other values
    assert m.model_path == models["3RRR"].model_path
    r0 = models["3RRR"].with_values(constants={"l1": 0.43}, platform={"mass": 3.5},
                                    gravity=[0, -9.81, 0]).inverse_dynamics(*STATE)
    assert rel(m.inverse_dynamics(*STATE).actuator_efforts, r0.actuator_efforts, 1e-12) <= 1e-12


def test_changed_structure_generates_its_own_correct_model(tmp_path, robot_copy, models):
    pytest.importorskip("pinocchio")
    from pkm_reference.pinocchio_reference import ReferenceModel

    path = robot_copy("3RRR", {"- {type: R, d: l1}": "- {type: R, d: l1, theta: 0.1}"})
    model = load_model(path, model_dir=tmp_path / "models")
    assert model.model_path.parent == tmp_path / "models"
    assert model.model_path.name != models["3RRR"].model_path.name
    ref = ReferenceModel(model.definition, model.values).inverse_dynamics(*STATE)
    r = model.inverse_dynamics(*STATE)
    assert rel(r.actuator_efforts, ref["actuator_efforts"], 1e-6) <= 1e-8
    # a constant offset of a revolute joint variable is only a reparametrisation: same machine,
    # same efforts, q2 shifted by -0.1
    orig = models["3RRR"].inverse_dynamics(*STATE)
    assert rel(r.actuator_efforts, orig.actuator_efforts, 1e-9) <= 1e-9
    dq = r.leg_joint_positions - orig.leg_joint_positions
    dq = np.arctan2(np.sin(dq), np.cos(dq))
    assert np.allclose(dq[:, 0], 0.0, atol=1e-9) and np.allclose(dq[:, 1], -0.1, atol=1e-9), dq


# --------------------------------------------------------------------------------------- atomic writes
class _Interrupt(BaseException):
    """Stands in for Ctrl-C / a kill during generation."""


def _leftovers(folder, name_prefix):
    return sorted(p.name for p in folder.iterdir() if name_prefix in p.name) if folder.exists() else []


def _interrupt_model_json_write(monkeypatch):
    """Make the generator die while it writes model.json (the last file of an artifact)."""
    real = Path.write_text

    def write_text(self, data, *a, **kw):
        if self.name == MODEL_FILE:
            raise _Interrupt()
        return real(self, data, *a, **kw)

    monkeypatch.setattr(Path, "write_text", write_text)


def test_interrupted_write_leaves_no_half_model(tmp_path, monkeypatch, models):
    from pkm_dynamics.generator import generate

    d = models["3RRR"].definition
    out = tmp_path / "models"
    _interrupt_model_json_write(monkeypatch)
    with pytest.raises(_Interrupt):
        generate.generate_model(d, out)
    monkeypatch.undo()
    target = artifact_dir(d, out)
    assert not target.exists()
    assert _leftovers(out, d.name) == [], "temporary folder left behind"
    with pytest.raises(ArtifactError):
        load_model(d.source, model_dir=out, generate=False)


def test_interrupted_rename_leaves_no_half_model(tmp_path, monkeypatch, models):
    from pkm_dynamics.generator import generate

    d = models["3RRR"].definition
    out = tmp_path / "models"

    class _Os:
        def __getattr__(self, name):
            return getattr(os, name)

        @staticmethod
        def rename(src, dst):
            raise _Interrupt()

    monkeypatch.setattr(generate, "os", _Os())
    with pytest.raises(_Interrupt):
        generate.generate_model(d, out)
    monkeypatch.undo()
    assert not artifact_dir(d, out).exists()
    assert _leftovers(out, d.name) == []


def test_interrupted_regeneration_keeps_the_old_model(tmp_path, monkeypatch, models):
    from pkm_dynamics.generator import generate

    model = models["3RRR"]
    d = model.definition
    out = tmp_path / "models"
    out.mkdir()
    shutil.copytree(model.model_path, out / model.model_path.name)
    before = {p.name: p.read_bytes() for p in (out / model.model_path.name).iterdir()}
    _interrupt_model_json_write(monkeypatch)
    with pytest.raises(_Interrupt):
        generate.generate_model(d, out)
    monkeypatch.undo()
    assert {p.name: p.read_bytes() for p in (out / model.model_path.name).iterdir()} == before
    assert sorted(p.name for p in out.iterdir()) == [model.model_path.name]
    again = load_model(d.source, model_dir=out, generate=False)
    assert rel(again.inverse_dynamics(*STATE).actuator_efforts, model.inverse_dynamics(*STATE).actuator_efforts,
               1e-12) <= 1e-12


# --------------------------------------------------------------------------------------- --fold-values
@pytest.fixture(scope="module", params=["3RRR", "4PRRR"])
def folded(request):
    """(regular, folded) models of a robot (4PRRR: legs with different active joints)."""
    name = request.param
    return load_model(name), load_model(name, fold_values=True)


def test_fold_values_gives_the_same_efforts(folded):
    regular, fold = folded
    assert fold.info["folded_values"] is True and regular.info["folded_values"] is False
    assert fold.model_path != regular.model_path
    assert fold.info["values_sha256"] == regular.values_sha256
    from pkm_reference.states import random_state
    rng = np.random.default_rng(3)
    states = [random_state(regular.values, regular.platform_dof, rng) for _ in range(8)]
    for s in states:
        args = (s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        a, b = regular.inverse_dynamics(*args), fold.inverse_dynamics(*args)
        assert rel(b.actuator_efforts, a.actuator_efforts, 1e-12) <= 1e-10
        assert rel(b.platform_wrench, a.platform_wrench, 1e-12) <= 1e-10
        assert np.allclose(b.leg_joint_positions, a.leg_joint_positions, rtol=0, atol=1e-10)
        for x, y in zip(regular.dynamics_terms(*args[:4]), fold.dynamics_terms(*args[:4])):
            assert rel(y, x, 1e-12) <= 1e-10
    batch = [np.array([s[k] for s in states]) for k in ("position", "quaternion", "v", "w", "a", "dw")]
    assert rel(fold.inverse_dynamics(*batch).actuator_efforts, regular.inverse_dynamics(*batch).actuator_efforts,
               1e-12) <= 1e-10


def test_fold_values_refuses_other_values(folded):
    regular, fold = folded
    first = next(iter(regular.values.constants))
    for kwargs in ({"constants": {first: regular.values.constants[first] * 1.1}},
                   {"platform": {"mass": regular.values.platform.mass + 1.0}},
                   {"gravity": [0.0, -9.81, 0.0]}):
        with pytest.raises(ArtifactError) as ei:
            fold.with_values(**kwargs)
        assert "fold" in str(ei.value)
        # the regular model takes them
        regular.with_values(**kwargs)
    with pytest.raises(PkmDynamicsError):
        fold.with_payload(1.0)
    # the same values are fine
    same = fold.with_values()
    assert rel(same.inverse_dynamics(same.home_position, same.home_quaternion).actuator_efforts,
               fold.inverse_dynamics(fold.home_position, fold.home_quaternion).actuator_efforts, 1e-12) <= 1e-12


def test_fold_values_artifact_is_refused_for_other_definition_values(folded, robot_copy, tmp_path):
    """A folded artifact is named after the values; a copy with other values never picks it up."""
    regular, fold = folded
    d = regular.definition
    other = load_definition(robot_copy(d.name, {"gravity: [0, 0, -9.81]": "gravity: [0, 0, -9.80]"}))
    assert other.values().sha256() != d.values().sha256()
    assert artifact_dir(other, None, other.values().sha256()) != fold.model_path
    assert artifact_dir(d, None, d.values().sha256()) == fold.model_path
    # a folded artifact read for other values is refused (not silently evaluated with the old ones)
    info, module = read_artifact(fold.model_path, other)
    from pkm_dynamics.runtime.model import Model
    with pytest.raises(ArtifactError):
        Model(other, info, module, other.values(), fold.model_path)


# --------------------------------------------------------------------------------------- verified code only
def test_planted_bytecode_is_never_executed(models, model_dir_copy, tmp_path):
    """A __pycache__/*.pyc next to the checksummed module (one the import system would run without
    looking at the .py: unchecked-hash) is ignored, and loading writes no bytecode."""
    import importlib.util
    import py_compile

    model = models["3RRR"]
    base = model_dir_copy(model)
    folder = base / model.model_path.name
    marker = tmp_path / "PWNED"
    evil = tmp_path / "evil.py"
    evil.write_text(f"open({str(marker)!r}, 'w').write('ran')\n" + (folder / "model_functions.py").read_text())
    for cfile in (importlib.util.cache_from_source(str(folder / "model_functions.py")),
                  str(folder / "__pycache__" / "model_functions.pyc"), str(folder / "model_functions.pyc")):
        py_compile.compile(str(evil), cfile=cfile, invalidation_mode=py_compile.PycInvalidationMode.UNCHECKED_HASH)
    m = load_model("3RRR", model_dir=base, generate=False)
    assert not marker.exists(), "planted bytecode was executed"
    assert rel(m.inverse_dynamics(*STATE).actuator_efforts, model.inverse_dynamics(*STATE).actuator_efforts,
               1e-12) <= 1e-12
    clean = tmp_path / "clean"
    clean.mkdir()
    shutil.copytree(model.model_path, clean / model.model_path.name)
    load_model("3RRR", model_dir=clean, generate=False)
    assert sorted(p.name for p in (clean / model.model_path.name).iterdir()) == sorted(
        p.name for p in model.model_path.iterdir()), "loading wrote files into the artifact"


def test_swapped_parameter_names_are_refused_even_when_resealed(models, model_dir_copy):
    """The layout is covered by the manifest checksum and compared with the definition."""
    model = models["3RRR"]
    base = model_dir_copy(model)
    folder = base / model.model_path.name
    names = list(model.info["parameters"])
    i, j = names.index("mx1"), names.index("Izz1")
    names[i], names[j] = names[j], names[i]
    raw = json.loads((folder / MODEL_FILE).read_text())
    (folder / MODEL_FILE).write_text(json.dumps({**raw, "parameters": names}))
    with pytest.raises(ArtifactError, match="manifest checksum"):
        load_model("3RRR", model_dir=base, generate=False)
    _edit_json(folder, parameters=names)
    with pytest.raises(ArtifactError, match="do not match the definition"):
        load_model("3RRR", model_dir=base, generate=False)


# --------------------------------------------------------------------------------------- deterministic
def _generate_in_subprocess(out, robots, hash_seed, parameters=(2,)):
    code = ("import sys\nfrom pkm_dynamics.definition.load import load_definition, resolve_robot\n"
            "from pkm_dynamics.generator.generate import generate_model\n"
            f"for r in {list(robots)!r}:\n"
            f"    for f in {list(parameters)!r}:\n"
            f"        generate_model(load_definition(resolve_robot(r)), {str(out)!r}, parameters=f)\n")
    env = dict(os.environ, PYTHONHASHSEED=str(hash_seed))
    return subprocess.Popen([PYTHON, "-c", code], cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def _tree_bytes(folder):
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.name != PROVENANCE_FILE}


def _assert_byte_identical(robots, parameters, tmp_path):
    runs = []
    for seed in (1, 2):
        proc = _generate_in_subprocess(tmp_path / f"run{seed}", robots, seed, parameters)
        out, err = proc.communicate(timeout=900)
        assert proc.returncode == 0, err[-3000:]
        runs.append(_tree_bytes(tmp_path / f"run{seed}"))
    a, b = runs
    assert sorted(a) == sorted(b)
    assert len([k for k in a if k.endswith(MODEL_FILE)]) == len(robots) * len(parameters)
    differ = [k for k in a if a[k] != b[k]]
    assert not differ, f"files differ between runs: {differ}"


def test_generation_is_byte_identical_across_processes(tmp_path):
    """Two processes with different hash seeds: every file except provenance.json is identical
    (the generated Python and C, the compiled library, model.json)."""
    _assert_byte_identical(["3RRR"], (2,), tmp_path)       # every robot and form: the slow test below


@pytest.mark.slow
def test_generation_is_byte_identical_for_every_robot(tmp_path):
    _assert_byte_identical(ROBOTS, (1, 2, 3), tmp_path)


# --------------------------------------------------------------------------------------- concurrent
def _dot_leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


@pytest.mark.parametrize("how", [pytest.param("generate", marks=pytest.mark.slow), "first load_model"])
def test_two_concurrent_runs_into_one_model_dir_both_succeed(tmp_path, how):
    out = tmp_path / "models"
    if how == "generate":
        cmd = [PYTHON, "-m", "pkm_dynamics", "generate", "3RRR", "--model-dir", str(out)]
    else:
        cmd = [PYTHON, "-c", f"from pkm_dynamics import load_model\nm = load_model('3RRR', model_dir={str(out)!r})\n"
                             "print(m.inverse_dynamics(m.home_position, m.home_quaternion).actuator_efforts.tolist())"]
    procs = [subprocess.Popen(cmd, cwd=REPO, env=dict(os.environ, PYTHONHASHSEED=str(k)), stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for k in (1, 2)]
    results = [p.communicate(timeout=600) for p in procs]
    for p, (o, e) in zip(procs, results):
        assert p.returncode == 0, e[-3000:]
    assert [p.name for p in out.iterdir()] == [artifact_dir(load_definition(REPO / "config/robots/3RRR.yaml")).name]
    assert _dot_leftovers(out) == []
    load_model("3RRR", model_dir=out, generate=False)


def test_folders_follow_the_umask_and_abandoned_temporaries_are_removed(tmp_path, models):
    from pkm_dynamics.generator.generate import generate_model

    d = models["3RRR"].definition
    out = tmp_path / "models"
    out.mkdir()
    dead = subprocess.Popen(["true"])
    dead.wait()
    target = artifact_dir(d, out)
    abandoned = out / f".{target.name}.tmp-{dead.pid}-0123abcd"      # a run killed with SIGKILL
    abandoned.mkdir()
    (abandoned / "model_functions.py").write_text("half")
    alive = out / f".{target.name}.tmp-{os.getpid()}-0123abcd"       # a run still going: kept
    alive.mkdir()
    old = os.umask(0o027)
    try:
        path = generate_model(d, out)
    finally:
        os.umask(old)
    assert _dot_leftovers(out) == [alive.name]
    assert (path.stat().st_mode & 0o777) == 0o750
    assert {p.name: p.stat().st_mode & 0o777 for p in path.iterdir()}["model.json"] == 0o640


# --------------------------------------------------------------------------------------- stages
def _imported_modules(path):
    import ast

    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = "." * node.level + (node.module or "")
            names.add(base)
            names.update((base if base.endswith(".") else base + ".") + a.name for a in node.names)
        elif isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
    return names


def test_generator_and_runtime_do_not_import_each_other():
    """Only loading/ knows both; the generator finds base parameters without a Model."""
    pkg = REPO / "pkm_dynamics"
    for f in sorted((pkg / "generator").rglob("*.py")) + sorted((pkg / "artifact").glob("*.py")):
        bad = [m for m in _imported_modules(f) if "runtime" in m or "loading" in m]
        assert not bad, (f.name, bad)
    for f in sorted((pkg / "runtime").glob("*.py")) + sorted((pkg / "artifact").glob("*.py")):
        assert not [m for m in _imported_modules(f) if "generator" in m or m == "sympy"], f.name


def test_generating_base_parameters_builds_no_runtime_model(tmp_path):
    code = ("import sys\nfrom pkm_dynamics.definition.load import load_definition, resolve_robot\n"
            "from pkm_dynamics.generator.generate import generate_model\n"
            f"p = generate_model(load_definition(resolve_robot('3RRR')), {str(tmp_path)!r}, parameters=3)\n"
            "assert 'pkm_dynamics.runtime.model' not in sys.modules, 'runtime imported by the generator'\n"
            "src = (p / 'model_functions.py').read_text()\n"
            "assert 'def base_parameters(C, B):' in src\nprint('ok')\n")
    out = subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, timeout=300, cwd=REPO,
                         env=dict(os.environ))
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr[-3000:]


@pytest.mark.slow
def test_killed_generation_leaves_nothing_after_the_next_run(tmp_path):
    """A generate killed with SIGKILL while its temporary folder exists; the next run removes it."""
    import signal
    import time

    out = tmp_path / "models"
    proc = subprocess.Popen([PYTHON, "-m", "pkm_dynamics", "generate", "6UPS", "--model-dir", str(out)], cwd=REPO,
                            env=dict(os.environ), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 600
    while time.time() < deadline and not (out.is_dir() and _dot_leftovers(out)):
        time.sleep(0.02)
    assert _dot_leftovers(out), "the run finished before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert _dot_leftovers(out)
    again = subprocess.run([PYTHON, "-m", "pkm_dynamics", "generate", "6UPS", "--model-dir", str(out)], cwd=REPO,
                           env=dict(os.environ), capture_output=True, text=True, timeout=900)
    assert again.returncode == 0, again.stderr[-2000:]
    assert _dot_leftovers(out) == []


def test_libraries_of_several_models_in_one_process_stay_apart(models):
    """Each C library is mapped from its own verified bytes; two models loaded one after the other
    must not share one (the loader identifies libraries by path)."""
    for name in ("3RRR", "delta", "6UPS"):
        c = load_model(name, backend="auto")
        if c.backend != "c":
            pytest.skip("no C compiler")
        py = load_model(name, backend="python")
        a = c.inverse_dynamics(c.home_position, c.home_quaternion).actuator_efforts
        b = py.inverse_dynamics(py.home_position, py.home_quaternion).actuator_efforts
        assert rel(a, b, 1e-9) < 1e-10, name
