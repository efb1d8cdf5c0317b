"""The adversarial corpus (test/corpus/README.md): definitions, CLI argument abuse, damaged bags.

API: every case raises the expected PkmDynamicsError subclass (nothing else), with a bounded
one-line message that never contains the planted marker or other distinctive text of the input.
CLI: exit 2, exactly one stderr line of at most 500 characters, no distinctive text of the input
files. The API sweep covers every case; the CLI runs the cases marked ``smoke`` in ``make test``
and every case (definitions through ``info FILE`` too) in the slow sweep.
"""

import os
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import pytest

from corpus_cases import (MARKER, REPO, as_bytes, base_texts, cases, content, distinctive_tokens, error_class,
                          make_bag)
from pkm_dynamics.core.errors import MAX_DEFINITION_MESSAGE, MAX_MESSAGE, PkmDynamicsError

DEFINITIONS = cases("definitions")
CLI = cases("cli")
BAGS = cases("bags")
PYTHON = sys.executable
REASONS = {"usage": "error"}


def test_corpus_is_large_and_well_formed():
    kinds = {"definition", "definition_text", "cli", "bag"}
    assert len(DEFINITIONS) + len(CLI) + len(BAGS) >= 110
    for cid, case in DEFINITIONS + CLI + BAGS:
        assert set(case) >= {"description", "kind", "input", "expect"} and case["kind"] in kinds, cid
        assert case["expect"]["exit"] == 2 and case["expect"]["error"], cid


def check_message(exc, expect, data, limit=MAX_MESSAGE):
    msg = str(exc)
    assert isinstance(exc, error_class(expect["error"])), (type(exc).__name__, msg)
    assert len(msg) <= limit and "\n" not in msg and msg.isprintable(), msg
    if expect.get("match"):
        assert expect["match"] in msg, msg
    assert MARKER not in msg, msg
    leaked = [t for t in distinctive_tokens(data, base_texts()) if t in msg]
    assert not leaked, (leaked, msg)


@pytest.mark.parametrize("cid, case", DEFINITIONS, ids=[c for c, _ in DEFINITIONS])
def test_definition_case_via_api(cid, case, tmp_path):
    from pkm_dynamics.definition.load import load_definition, load_definition_text

    data = content(case["input"])
    calls = [lambda: load_definition_text(data, source="<corpus>")]
    if case["kind"] == "definition":
        f = tmp_path / "case.yaml"
        f.write_bytes(as_bytes(data))
        calls.append(lambda: load_definition(f))
    for call in calls:
        with pytest.raises(PkmDynamicsError) as info:
            call()
        check_message(info.value, case["expect"], data, MAX_DEFINITION_MESSAGE)


@pytest.mark.parametrize("cid, case", BAGS, ids=[c for c, _ in BAGS])
def test_bag_case_via_api(cid, case, tmp_path):
    from pkm_dynamics.bags.replay import replay

    path = make_bag(case["input"]["recipe"], tmp_path / "case.mcap")
    options = dict(case["input"].get("options", {}))
    with pytest.raises(PkmDynamicsError) as info:
        replay(path, **options)
    check_message(info.value, case["expect"], MARKER)     # the recipe's key names may be quoted


def cli_job(case, tmp_path):
    """(argv, files' contents) of a CLI case, its files written into tmp_path."""
    inp = case["input"] if case["kind"] == "cli" else None
    data = []
    if case["kind"] == "bag":
        bag = make_bag(case["input"]["recipe"], tmp_path / "case.mcap")
        opts = case["input"].get("options", {})
        argv = ["replay", str(bag)] + (["--allow-truncated"] if opts.get("allow_truncated") else []) + \
            (["--robot", opts["robot"]] if opts.get("robot") else [])
        return argv, [MARKER]          # the recipe's key names may be quoted; planted text not
    if case["kind"] != "cli":
        f = tmp_path / "case.yaml"
        f.write_bytes(as_bytes(content(case["input"])))
        return ["info", str(f), "--model-dir", str(tmp_path / "models")], [content(case["input"])]
    for name, spec in inp["files"].items():
        f = tmp_path / name
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_bytes(as_bytes(content(spec)))
        data.append(content(spec))

    def place(arg):
        m = re.fullmatch(r"\{bag:(\w+)\}", arg)
        if m:
            return str(REPO / "bags" / f"{m.group(1)}.mcap")
        return re.sub(r"\{([^{}]+)\}", lambda g: str(tmp_path / g.group(1)), arg)
    return [place(a) for a in inp["args"]], data


def run_cli(argv):
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    return subprocess.run([PYTHON, "-m", "pkm_dynamics", *argv], capture_output=True, timeout=300, env=env,
                          cwd=REPO)


def check_cli(case, argv, data, out):
    err = out.stderr.decode("utf-8", "replace")
    assert out.returncode == 2, (argv[:3], out.returncode, err[-800:])
    lines = err.split("\n")
    assert len(lines) == 2 and lines[1] == "" and len(lines[0]) <= MAX_MESSAGE, err[:800]
    error = case["expect"]["error"]
    reason = REASONS.get(error) or error_class(error).reason
    assert lines[0].startswith(f"pkm-dynamics: {reason}: "), lines[0]
    if case["kind"] == "cli" and case["expect"].get("match"):
        assert case["expect"]["match"] in lines[0], lines[0]
    allowed = base_texts() + " ".join(argv)
    for d in data:
        leaked = [t for t in distinctive_tokens(d, allowed) if t in lines[0]]
        assert not leaked, (leaked, lines[0])


def sweep(selected, tmp_path_factory):
    jobs = []
    for cid, case in selected:
        argv, data = cli_job(case, tmp_path_factory.mktemp(re.sub(r"\W", "_", cid)))
        jobs.append((case, argv, data))
    with ThreadPoolExecutor(max_workers=2) as pool:
        outs = list(pool.map(lambda j: run_cli(j[1]), jobs))
    failures = []
    for (case, argv, data), out in zip(jobs, outs):
        try:
            check_cli(case, argv, data, out)
        except AssertionError as exc:
            failures.append(f"{case['description']}: {exc}"[:600])
    assert not failures, "\n".join(failures)


def test_cli_smoke_cases(tmp_path_factory):
    """The representative subset (cases marked ``smoke``), in ``make test``."""
    selected = [(c, k) for c, k in CLI + BAGS if k.get("smoke")]
    assert len(selected) >= 8
    sweep(selected, tmp_path_factory)


@pytest.mark.slow
def test_cli_full_sweep(tmp_path_factory):
    """Every CLI and bag case, and every definition file through ``pkm-dynamics info FILE``."""
    sweep([(c, k) for c, k in CLI + BAGS if not k.get("smoke")] +
          [(c, k) for c, k in DEFINITIONS if k["kind"] == "definition"], tmp_path_factory)
