"""The line protocol of the exported C tool pkm_<name>_eval: one output line per input line, flushed.

Whatever a line holds (NUL bytes, lines of any length, empty lines, random bytes), the tool prints
exactly one line for it, either the efforts or ``error <STATUS> <reason>``; it answers each line
before it reads the next (a coprocess). Checked on 3RRR (under AddressSanitizer/UBSan) and on a
robot outside config/robots, against the Python model's efforts, with hypothesis fuzzing the input.
"""

import os
import re
import select
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pkm_dynamics import load_model
from pkm_reference.states import Trajectory

REPO = Path(__file__).resolve().parent.parent
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
# the 3RRR tool runs under AddressSanitizer/UBSan (a read past the line buffer aborts it), the other at -O2
SANITIZERS = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer", "-g", "-O1"]
SANITIZER_ENV = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0", UBSAN_OPTIONS="print_stacktrace=1")
ERROR_LINE = re.compile(r"error [A-Z_]+ [^\n]+")
STATUS_NAMES = {"OK", "IK_NOT_CONVERGED", "OFF_MOTION_SPACE", "LEG_SINGULAR", "PARALLEL_SINGULAR",
                "NONFINITE_RESULT", "OTHER_ASSEMBLY_MODE", "OUTSIDE_JOINT_LIMITS", "NONFINITE_INPUT",
                "BAD_QUATERNION", "DOF_VIOLATION", "INVALID_ARGUMENT", "INVALID_VALUES", "NOT_INITIALISED"}

pytestmark = pytest.mark.skipif(not shutil.which("gcc"), reason="no C compiler (gcc) on PATH")


class EvalTool:
    """The exported eval tool of one robot, built with the strict flags, and two states it solves."""

    def __init__(self, path, root, sanitize):
        from pkm_dynamics.export import export

        model = load_model(path)
        out = export(path, "c", root / "export")
        prefix = f"pkm_{model.definition.name}"
        self.exe = root / f"{prefix}_eval"
        sources = [out / "tools" / f"{prefix}_eval.c", out / "src" / f"{prefix}.c"]
        proc = subprocess.run(["gcc", *STRICT, *(SANITIZERS if sanitize else ["-O2"]), "-I", str(out / "include"),
                               *map(str, sources), "-lm", "-o", str(self.exe)],
                              capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stderr[-3000:]
        self.n_actuators = len(model.definition.actuator_names)
        # two states on a trajectory around home, and the efforts the Python model gives for them
        trajectory = Trajectory(model.values, model.platform_dof, seed=3)
        rows = [np.concatenate([s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"]])
                for s in (trajectory(0.3), trajectory(0.7))]
        self.state_bytes = [" ".join(f"{x:.17g}" for x in r).encode() for r in rows]
        self.answers = [self.run(s + b"\n")[0] for s in self.state_bytes]
        for row, answer in zip(rows, self.answers):
            want = model.inverse_dynamics(row[:3], row[3:7], row[7:10], row[10:13], row[13:16], row[16:19])
            assert self.is_efforts(answer), answer
            np.testing.assert_allclose(np.array(answer.split(), float), want.actuator_efforts, rtol=1e-9, atol=1e-9)

    def run(self, data):
        proc = subprocess.run([str(self.exe)], input=data, capture_output=True, timeout=120, env=SANITIZER_ENV)
        assert proc.returncode == 0 and proc.stderr == b"", proc.stderr[-2000:]
        assert proc.stdout == b"" or proc.stdout.endswith(b"\n")
        return proc.stdout.decode("ascii").split("\n")[:-1]

    def is_efforts(self, line):
        parts = line.split(" ")
        return len(parts) == self.n_actuators and all(np.isfinite(float(p)) for p in parts)


def outside_robot(tmp_dir):
    """A robot outside config/robots: the 3RRR actuated at its middle joint."""
    text = (REPO / "config" / "robots" / "3RRR.yaml").read_text()
    for old, new in (("name: 3RRR", "name: RRR_mid"), ("active_joint: 1", "active_joint: 2")):
        assert old in text, old
        text = text.replace(old, new)
    path = Path(tmp_dir) / "RRR_mid.yaml"
    path.write_text(text)
    return path


_TOOLS = {}


@pytest.fixture(scope="module", params=["3RRR", "RRR_mid"])
def tool(request, tmp_path_factory):
    if request.param not in _TOOLS:
        root = tmp_path_factory.mktemp(f"eval_{request.param}")
        path = outside_robot(root) if request.param == "RRR_mid" else REPO / "config" / "robots" / "3RRR.yaml"
        _TOOLS[request.param] = EvalTool(path, root, sanitize=request.param == "3RRR")
    return _TOOLS[request.param]


LONG = "error INVALID_ARGUMENT line longer than 4094 bytes"
NUL = "error INVALID_ARGUMENT NUL byte in the line"


def check_answers(tool, lines, out):
    """One output line per input line, by the documented rules: a line over 4094 bytes and a line
    with a NUL byte get their error line, a state alone its efforts, anything else an error line
    or efforts (a random line may be a valid state)."""
    assert len(out) == len(lines), (len(out), len(lines))
    for line, answer in zip(lines, out):
        if len(line) > 4094:
            assert answer == LONG, answer
        elif b"\0" in line:
            assert answer == NUL, answer
        elif line in tool.state_bytes:
            want = np.array(tool.answers[tool.state_bytes.index(line)].split(), float)
            np.testing.assert_allclose(np.array(answer.split(), float), want, rtol=1e-9, atol=1e-9)
        else:
            assert tool.is_efforts(answer) or (ERROR_LINE.fullmatch(answer) and answer.split()[1] in STATUS_NAMES), \
                answer


def test_nul_and_8000_spaces_then_a_state_give_two_lines(tool):
    """19 numbers, a NUL byte and 8000 spaces, then a valid line: two lines in, two lines out (the
    length is checked first), and the valid line gets the answer it gets alone."""
    out = tool.run(tool.state_bytes[0] + b"\0" + b" " * 8000 + b"\n" + tool.state_bytes[1] + b"\n")
    assert out == [LONG, tool.answers[1]], out
    out = tool.run(tool.state_bytes[0] + b"\0" + b" " * 80 + b"\n" + tool.state_bytes[1] + b"\n")
    assert out == [NUL, tool.answers[1]], out


def test_bytes_after_a_nul_are_not_ignored(tool):
    state = tool.state_bytes[0]
    for line in (state + b"\0", state + b"\0 1", b"\0" + state, state[:5] + b"\0" + state[5:]):
        assert tool.run(line + b"\n") == [NUL], line[:40]


@pytest.mark.parametrize("length", [4094, 4095, 4096, 8192, 100_000, 1_000_000])
def test_long_lines_give_one_line_each(tool, length):
    """A state padded with blanks to ``length`` bytes: a state up to 4094 bytes, refused above."""
    state = tool.state_bytes[1]
    line = state + b" " * (length - len(state))
    out = tool.run(line + b"\n" + state + b"\n" + b"x" * length + b"\n")
    assert out[0] == LONG if length > 4094 else tool.is_efforts(out[0]), out[0][:80]
    check_answers(tool, [state if length <= 4094 else line, state, b"x" * length], out)


def test_empty_lines_crlf_and_a_last_line_without_newline(tool):
    state = tool.state_bytes[0]
    lines = [b"", b"", state + b"\r", b" \t", state]
    out = tool.run(b"\n".join(lines))
    assert out[0] == out[1] == out[3] and out[0].startswith("error INVALID_ARGUMENT expected 19 numbers"), out
    check_answers(tool, [b"", b"", state, b" \t", state], out)
    assert tool.run(b"") == []


def test_coprocess_gets_each_answer_before_writing_the_next_line(tool):
    """Write one line, wait for its answer (10 s at most), then the next: stdout is flushed per line."""
    proc = subprocess.Popen([str(tool.exe)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=SANITIZER_ENV)
    try:
        fd = proc.stdout.fileno()
        pending = b""
        for k, line in enumerate([tool.state_bytes[0], b"garbage", tool.state_bytes[1] + b"\0", b"",
                                  tool.state_bytes[1]] * 3):
            proc.stdin.write(line + b"\n")
            proc.stdin.flush()
            while b"\n" not in pending:
                ready, _, _ = select.select([fd], [], [], 10.0)
                assert ready, f"no answer within 10 s to line {k}"
                chunk = os.read(fd, 65536)
                assert chunk, "the tool closed stdout"
                pending += chunk
            answer, pending = pending.split(b"\n", 1)
            assert pending == b"", "more than one line for one line"
            check_answers(tool, [line], [answer.decode()])
        proc.stdin.close()
        assert proc.wait(timeout=30) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


# one line: random bytes (NUL, CR, blanks, digits), a state, a state with bytes appended, or a long run
_BYTES = st.binary(max_size=200).map(lambda b: b.replace(b"\n", b""))
_NUMERIC = st.lists(st.sampled_from([b"0", b"1", b"-", b".", b"e", b" ", b"\t", b"\0", b"\r", b"nan", b"inf",
                                     b"0x1p3", b"1e999"]), max_size=60).map(b"".join)


def _line_strategy(tool):
    states = st.sampled_from(tool.state_bytes)
    return st.one_of(
        _BYTES, _NUMERIC, states,
        st.tuples(states, _BYTES).map(b"".join),
        st.tuples(states, st.sampled_from([b"\0", b" \0", b"\0\0"]), st.integers(0, 9000)).map(
            lambda t: t[0] + t[1] + b" " * t[2]),
        st.tuples(st.sampled_from([b" ", b"x", b"\0", b"1 "]), st.integers(3000, 20000)).map(lambda t: t[0] * t[1]),
    )


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                  HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data())
def test_fuzzed_stdin_gives_one_line_per_line(tool, data):
    lines = data.draw(st.lists(_line_strategy(tool), min_size=1, max_size=40), label="lines")
    final_newline = data.draw(st.booleans(), label="final newline")
    text = b"\n".join(lines) + (b"\n" if final_newline else b"")
    if not final_newline and lines[-1] == b"":
        lines = lines[:-1]          # no byte after the last newline: no line
    check_answers(tool, lines, tool.run(text))


def test_many_lines_in_one_stream(tool):
    """20000 lines mixing states, errors and long lines: 20000 answers, in order."""
    rng = np.random.default_rng(7)
    kinds = [tool.state_bytes[0], tool.state_bytes[1], b"", b"\0", b"1 2 3", b" " * 5000]
    lines = [kinds[k] for k in rng.integers(0, len(kinds), 20000)]
    check_answers(tool, lines, tool.run(b"\n".join(lines) + b"\n"))
