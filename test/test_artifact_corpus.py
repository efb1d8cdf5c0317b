"""Tampered artifacts: test/corpus/artifacts/*.yaml, each through the API and the CLI.

A case is ``description``, ``robot`` (a config/robots name), ``tamper`` (a list of ops applied in
order to a fresh copy of that robot's artifact) and ``expect: {error, match}``. Ops:

- ``set`` / ``delete`` ``key`` (dotted for nested fields) of model.json; ``swap`` entries ``i``,
  ``j`` of the list ``key``. The manifest checksum is recomputed afterwards (``reseal``, default
  true), so the semantic checks are exercised, not only the checksum; ``reseal: false`` leaves it.
- ``replace`` a ``file`` by ``text``, ``text_repeat: [s, n]`` or ``hex`` bytes; ``truncate`` it to
  ``keep_fraction``; ``append`` ``text``; ``remove`` it; ``make_dir`` in its place;
  ``symlink_outside``: move it out of the folder and leave a symlink to it.
- ``write_module``: replace the generated module by ``text`` with a matching module_sha256 and
  re-sealed manifest (a consistent artifact with bad code).

API: ``load_model(..., generate=False)`` and ``load_model(...)`` (never regenerated over) raise
the named error containing ``match``. CLI (``main(['info', ...])`` in-process for every case, a
real ``python -m pkm_dynamics info`` subprocess for a sample, all of them in the slow run): exit
2, one line of at most 500 characters on stderr containing ``match``, nothing on stdout.
"""

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import pkm_dynamics
from pkm_dynamics import load_model
from pkm_dynamics.artifact.format import MODEL_FILE, seal

REPO = Path(__file__).resolve().parent.parent
CASES = sorted((REPO / "test" / "corpus" / "artifacts").glob("*.yaml"))
SUBPROCESS_SAMPLE = {"actuator_types_string", "model_json_list", "parameters_swapped_resealed", "module_parent_path",
                     "module_symlink_out", "module_raises"}


def _load_case(path):
    case = yaml.safe_load(path.read_text())
    assert set(case) == {"description", "robot", "tamper", "expect"}, path.name
    assert hasattr(pkm_dynamics, case["expect"]["error"]), case["expect"]
    return case


def _json_op(folder, op):
    info = json.loads((folder / MODEL_FILE).read_text())
    *parents, last = op["key"].split(".")
    node = info
    for k in parents:
        node = node[k]
    if op["op"] == "set":
        node[last] = op["value"] if "value" in op else op["value_repeat"][0] * op["value_repeat"][1]
    elif op["op"] == "delete":
        del node[last]
    else:
        lst = node[last]
        lst[op["i"]], lst[op["j"]] = lst[op["j"]], lst[op["i"]]
    if op.get("reseal", True):
        info = seal({k: v for k, v in info.items() if k != "manifest_sha256"})
    (folder / MODEL_FILE).write_text(json.dumps(info))


def _file_op(folder, op, outside):
    path = folder / op["file"]
    kind = op["op"]
    if kind == "replace":
        data = (bytes.fromhex(op["hex"]) if "hex" in op else
                (op["text"] if "text" in op else op["text_repeat"][0] * op["text_repeat"][1]).encode())
        path.write_bytes(data)
    elif kind == "truncate":
        data = path.read_bytes()
        path.write_bytes(data[:int(len(data) * op["keep_fraction"])])
    elif kind == "append":
        path.write_bytes(path.read_bytes() + op["text"].encode())
    elif kind == "remove":
        path.unlink()
    elif kind == "make_dir":
        path.unlink()
        path.mkdir()
    elif kind == "symlink_outside":
        outside.mkdir(exist_ok=True)
        shutil.move(path, outside / path.name)
        path.symlink_to(outside / path.name)
    else:
        raise AssertionError(f"unknown op {kind}")


def _write_module(folder, text):
    info = json.loads((folder / MODEL_FILE).read_text())
    (folder / info["module"]).write_text(text)
    info["module_sha256"] = hashlib.sha256(text.encode()).hexdigest()
    (folder / MODEL_FILE).write_text(json.dumps(seal({k: v for k, v in info.items() if k != "manifest_sha256"})))


def tampered_copy(model, case, base):
    base.mkdir(parents=True, exist_ok=True)
    folder = base / model.model_path.name
    shutil.copytree(model.model_path, folder)
    for op in case["tamper"]:
        if op["op"] in ("set", "delete", "swap"):
            _json_op(folder, op)
        elif op["op"] == "write_module":
            _write_module(folder, op["text"])
        else:
            _file_op(folder, op, base.parent / "outside")
    return folder


def _check_line(text, match):
    lines = text.strip().splitlines()
    assert len(lines) == 1, text
    assert len(lines[0]) <= 500, len(lines[0])
    assert match in lines[0], lines[0]
    assert "Traceback" not in text


def test_corpus_has_the_issue_cases():
    names = {p.stem for p in CASES}
    assert len(names) >= 40
    for required in ("actuator_types_string", "model_json_list", "parameters_swapped", "parameters_swapped_resealed",
                     "module_absolute_path", "module_parent_path", "module_symlink_out"):
        assert required in names


@pytest.mark.parametrize("path", CASES, ids=[p.stem for p in CASES])
def test_tampered_artifact_is_refused_api_and_cli(models, tmp_path, capsys, path):
    from pkm_dynamics.cli.main import main

    case = _load_case(path)
    model = models[case["robot"]]
    error, match = getattr(pkm_dynamics, case["expect"]["error"]), case["expect"]["match"]
    base = tmp_path / "models"
    folder = tampered_copy(model, case, base)
    before = sorted(p.name for p in folder.iterdir()) if folder.is_dir() else None
    for generate in (False, True):
        with pytest.raises(error) as ei:
            load_model(model.definition.source, model_dir=base, generate=generate)
        _check_line(str(ei.value), match)
    assert (sorted(p.name for p in folder.iterdir()) if folder.is_dir() else None) == before, "regenerated over"
    capsys.readouterr()
    code = main(["info", str(model.definition.source), "--model-dir", str(base)])
    out, err = capsys.readouterr()
    assert code == 2 and out == "", (code, out)
    _check_line(err, match)


def _cli(model, base):
    return subprocess.run([sys.executable, "-m", "pkm_dynamics", "info", str(model.definition.source),
                           "--model-dir", str(base)], capture_output=True, text=True, timeout=120, cwd=REPO,
                          env=dict(os.environ))


def _run_subprocess_case(models, tmp_path, path):
    case = _load_case(path)
    model = models[case["robot"]]
    base = tmp_path / "models"
    tampered_copy(model, case, base)
    out = _cli(model, base)
    assert out.returncode == 2 and out.stdout == "", (out.returncode, out.stdout, out.stderr[-2000:])
    _check_line(out.stderr, case["expect"]["match"])


@pytest.mark.parametrize("path", [p for p in CASES if p.stem in SUBPROCESS_SAMPLE],
                         ids=[p.stem for p in CASES if p.stem in SUBPROCESS_SAMPLE])
def test_tampered_artifact_cli_subprocess(models, tmp_path, path):
    _run_subprocess_case(models, tmp_path, path)


@pytest.mark.slow
@pytest.mark.parametrize("path", [p for p in CASES if p.stem not in SUBPROCESS_SAMPLE],
                         ids=[p.stem for p in CASES if p.stem not in SUBPROCESS_SAMPLE])
def test_tampered_artifact_cli_subprocess_all(models, tmp_path, path):
    _run_subprocess_case(models, tmp_path, path)
