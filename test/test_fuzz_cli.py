"""Property-based fuzzing (hypothesis) of the ``sweep`` and ``simulate`` command lines, in process
through ``pkm_dynamics.cli.main``: whatever the arguments (bad numbers, NaN/inf, unknown names,
malformed ranges, sizes at and beyond the bounds, an unusable --out or --scheduler), the command
exits 0, 2 (bad input) or 3 (simulate stopped early, with the reason), never with a traceback, and
every failure is exactly one line on stderr. The number of examples is bounded and the runs that
are accepted are kept short (a few designs, a few states, a few integration steps)."""

import contextlib
import io
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pkm_dynamics.cli.main import main
from pkm_dynamics.core.errors import MAX_MESSAGE

FUZZ = settings(max_examples=40, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def run(argv, folder):
    """(exit code, stdout, stderr) of main(argv) with ``{out}`` in arguments replaced by ``folder``."""
    argv = [a.replace("{out}", str(folder)) for a in argv]
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:          # argparse: usage errors
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def check(code, err, allowed, argv, success_lines):
    assert code in allowed, (argv, code, err[-800:])
    assert "Traceback" not in err, (argv, err[-800:])
    lines = err.splitlines()
    if code == 0:
        assert len(lines) <= success_lines, (argv, err[-800:])
    else:
        assert len(lines) == 1 and err.endswith("\n") and len(lines[0]) <= MAX_MESSAGE, (argv, err[-800:])
        assert lines[0].startswith("pkm-dynamics: "), (argv, lines[0])


# ---- sweep ---------------------------------------------------------------------------------------
def mostly(valid, invalid):
    """One of ``valid`` nine times in ten, else one of ``invalid`` (so that whole runs succeed too)."""
    return st.integers(0, 9).flatmap(lambda i: st.sampled_from(invalid if i == 5 else valid))


COLUMNS = mostly(["l1", "l2", "rp", "platform.mass", "payload_mass", "gravity_x", "links[0].mass"],
                 ["links[9].mass", "bogus", "", "feasible", "reason", "l1 ", "pi"])
BOUND = mostly(["0.3", "0.45", "0.5", "-0.2", "0"], ["nan", "inf", "-inf", "1e400", "x", "", "0x10", "1_0", "1e9"])
COUNT = mostly(["1", "2", "3"], ["0", "-1", "2.5", "x", "", "100000000000"])


@st.composite
def sweep_argv(draw):
    argv = ["sweep", draw(mostly(["3RRR"], ["nope", "", "/etc/passwd"])), "--no-progress"]
    if draw(st.integers(0, 5)) == 5:
        argv += ["--scheduler", draw(st.sampled_from(["localhost", "tcp://", "tcp://[::1", "tcp://127.0.0.1:1"]))]
    else:
        argv += ["--workers", draw(mostly(["1"], ["0", "-2", "x"]))]
    random = draw(st.booleans())
    for _ in range(draw(st.integers(0 if random else 1, 2))):
        sep = draw(mostly([":"], [";", "", "::"]))
        argv += ["--grid", f"{draw(COLUMNS)}={draw(BOUND)}{sep}{draw(BOUND)}:{draw(COUNT)}"]
    if random:
        argv += ["--random", draw(mostly(["1", "3"], ["0", "-1"])), "--seed", draw(mostly(["0", "7"], ["-1"]))]
        for _ in range(draw(mostly([1, 2], [0]))):
            argv += ["--range", f"{draw(COLUMNS)}={draw(BOUND)}:{draw(BOUND)}"]
    duration, rate = draw(mostly([("0.2", "20"), ("0.1", "50")],
                                 [("1e9", "500"), ("0.2", "1e12"), ("nan", "20"), ("0.2", "0"), ("-1", "20"),
                                  ("0.2", "inf")]))
    argv += ["--duration", duration, "--rate", rate]
    if draw(st.booleans()):
        argv += ["--amplitude-scale", draw(mostly(["0", "1", "50"], ["-1", "nan"]))]
    if draw(st.booleans()):
        argv += ["--chunk-size", draw(mostly(["1", "2"], ["0", "-3"]))]
    if draw(st.booleans()):
        argv += ["--trajectory", draw(mostly(["builtin"], ["{out}/missing.mcap", "{out}", "x.txt"]))]
    argv += ["--out", draw(mostly(["{out}/r.csv", "{out}/r.parquet"], ["{out}/r.txt", "{out}", "",
                                                                        "{out}/no/such/r.csv"]))]
    return argv


@FUZZ
@given(sweep_argv())
def test_sweep_cli_arguments(argv):
    with tempfile.TemporaryDirectory() as folder:
        code, _, err = run(argv, folder)
        if code == 0:
            assert any(p.suffix in (".csv", ".parquet") for p in Path(folder).rglob("r.*")), argv
    check(code, err, {0, 2}, argv, success_lines=1)     # success: the one "sweep ROBOT: ..." line


# ---- simulate ------------------------------------------------------------------------------------
@st.composite
def simulate_argv(draw):
    argv = ["simulate", draw(mostly(["3RRR", "3RRR", "6UPS"], ["nope", ""]))]
    duration, rate = draw(mostly([("0.01", "1000"), ("0.05", "200"), ("4", "1"), ("4", "0.5"), ("2", "2")],
                                 [("1e5", "1e5"), ("nan", "1"), ("1", "nan"), ("-1", "1"), ("1", "0"), ("inf", "1"),
                                  ("1", "1e6"), ("x", "1"), ("0.02", "-inf")]))
    argv += ["--duration", duration, "--rate", rate]
    if draw(st.booleans()):
        argv += ["--controller", draw(mostly(["feedforward", "pd", "pd-only", "computed-torque"], ["lqr", ""]))]
    if draw(st.booleans()):
        argv += ["--mass-error", draw(mostly(["0.05", "4", "-0.5"], ["-0.95", "20", "nan", "inf", "x", "1_0"]))]
    if draw(st.booleans()):
        argv += ["--natural-frequency", draw(mostly(["20", "5", "1e3"], ["0", "-1", "nan", "1e5", "x"]))]
    if draw(st.booleans()):
        argv += ["--out", draw(mostly(["{out}/s.mcap"], ["{out}/no/such/s.mcap", "{out}", ""]))]
    return argv


@FUZZ
@given(simulate_argv())
def test_simulate_cli_arguments(argv):
    with tempfile.TemporaryDirectory() as folder:
        code, out, err = run(argv, folder)
    check(code, err, {0, 2, 3}, argv, success_lines=0)
    if code in (0, 3):            # the summary says how it ended, and the exit code agrees
        first = out.splitlines()[0]
        assert ("; completed: " in first) == (code == 0), (argv, first)
