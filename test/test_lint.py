"""The linters `colcon test` runs (CMakeLists.txt: ament_flake8, ament_pep257) pass.

ament_cmake_flake8 / ament_cmake_pep257 register each as a ctest that runs the tool from the
package's source folder with the arguments of the CMake call (ament_lint, branch jazzy:
ament_cmake_flake8/cmake/ament_flake8.cmake and ament_cmake_pep257/cmake/ament_pep257.cmake;
ctest itself has no wheel here). This test reads those calls from CMakeLists.txt and builds the
same command lines, so it checks what ctest checks: the same paths, config file and ignore list,
in the same order (ament_pep257's ``--add-ignore`` takes every word after it, so the paths must
come first, as in the CMake call).

A Jazzy install of ament_flake8 also installs the flake8 plugins its package.xml depends on
(ament_lint, branch jazzy: ament_flake8/package.xml), and ament_flake8 runs every plugin flake8
finds, so without them here the flake8 run would pass code a Jazzy ``colcon test`` fails: the
plugins must be loaded before that run counts.
"""

import os
import re
import shlex
import shutil
import subprocess
import sys
from configparser import ConfigParser
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
CMAKE_ONE_VALUE = {"ament_flake8": ("EXCLUDE", "MAX_LINE_LENGTH", "TESTNAME", "CONFIG_FILE"),
                   "ament_pep257": ("TESTNAME",)}


def cmake_call(function):
    """The arguments of the one ``function(...)`` call in CMakeLists.txt, variables expanded."""
    text = (REPO / "CMakeLists.txt").read_text()
    calls = re.findall(rf"^\s*{function}\((.*?)\)", text, flags=re.S | re.M)
    assert len(calls) == 1, f"CMakeLists.txt: expected one {function}() call, found {len(calls)}"
    return shlex.split(calls[0].replace("${CMAKE_CURRENT_SOURCE_DIR}", str(REPO)))


def ctest_command(function, xunit_file):
    """The command ament_cmake_<linter> registers for the call: ``--xunit-file``, then the options
    its cmake_parse_arguments recognises, then the remaining arguments unchanged."""
    args, options = cmake_call(function), {}
    rest = []
    while args:
        word = args.pop(0)
        if word in CMAKE_ONE_VALUE[function]:
            options[word] = args.pop(0)
        else:
            rest.append(word)
    exe = Path(sys.executable).with_name(function)
    exe = str(exe) if exe.exists() else shutil.which(function)
    assert exe, f"{function} is not installed (requirements-ros.txt; package.xml test_depend ament_cmake_*)"
    cmd = [exe, "--xunit-file", str(xunit_file)]
    if "CONFIG_FILE" in options:
        cmd += ["--config", options["CONFIG_FILE"]]
    if "MAX_LINE_LENGTH" in options:
        cmd += ["--linelength", options["MAX_LINE_LENGTH"]]
    if "EXCLUDE" in options:
        cmd += ["--exclude", options["EXCLUDE"]]
    return cmd + rest


# the exec_depend python3-flake8-* of ament_flake8/package.xml (jazzy), by flake8 --version's names
# (blind-except, class-newline and deprecated are commented out there, so a Jazzy install lacks them)
AMENT_FLAKE8_PLUGINS = ("flake8-builtins", "flake8-comprehensions", "flake8-docstrings", "flake8-import-order",
                        "flake8-quotes")


def flake8_run(*args):
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST")}
    return subprocess.run([sys.executable, "-m", "flake8", *args], cwd=REPO, capture_output=True, text=True,
                          timeout=300, env=env)


def check_plugins_loaded():
    """Fail with the missing names unless flake8 (this interpreter's, as ament_flake8 uses it) has
    every plugin a Jazzy ament_flake8 brings."""
    version = flake8_run("--version")
    assert version.returncode == 0, f"flake8 --version: rc {version.returncode}: {version.stderr[-500:]}"
    loaded = set(re.findall(r"([\w-]+): [\d.]+", version.stdout))
    missing = [p for p in AMENT_FLAKE8_PLUGINS if p not in loaded]
    assert not missing, (f"flake8 lacks the plugins ament_flake8 depends on: {', '.join(missing)} "
                         f"(pip install -c constraints.txt -r requirements-ros.txt); it has: {version.stdout.strip()}")


def test_flake8_has_the_plugins_of_a_jazzy_ament_flake8():
    check_plugins_loaded()


def single_quoted_paths():
    """The paths resource/ament_flake8.ini exempts from the library's double quotes (Q000)."""
    config = ConfigParser()
    config.read(REPO / "resource" / "ament_flake8.ini")
    entries = [e.split(":") for e in config["flake8"]["per-file-ignores"].split()]
    return [pattern for pattern, codes in entries if "Q000" in codes.split(",")]


def test_ros_layer_is_single_quoted():
    """The ROS layer, launch file and setup.py keep ament's single quotes, checked on their own."""
    patterns = single_quoted_paths()
    files = sorted({str(p.relative_to(REPO)) for pattern in patterns for p in REPO.glob(pattern)})
    assert patterns and len(files) >= len(patterns), f"per-file-ignores {patterns} match {files}"
    run = flake8_run("--isolated", "--select", "Q", "--inline-quotes", "single", *files)
    assert run.returncode == 0 and not run.stdout, f"flake8 --inline-quotes single: rc {run.returncode}\n" \
        + "\n".join(run.stdout.splitlines()[:40] or [run.stderr[-2000:]])


@pytest.mark.parametrize("linter", ["ament_flake8", "ament_pep257"])
def test_ament_linter_as_ctest_runs_it(linter, tmp_path):
    if linter == "ament_flake8":
        check_plugins_loaded()
    cmd = ctest_command(linter, tmp_path / f"{linter}.xunit.xml")
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST")}
    run = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=300, env=env)
    findings = [line for line in (run.stdout + run.stderr).splitlines()
                if re.match(r"^\S+\.py:\d+", line) or "Error code passed" in line]
    assert run.returncode == 0 and not findings, \
        f"{' '.join(cmd[:1] + cmd[3:])}: rc {run.returncode}\n" + "\n".join(findings[:40] or [run.stdout[-2000:]])
    assert "No problems found" in run.stdout
