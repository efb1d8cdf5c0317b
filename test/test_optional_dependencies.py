"""Optional features fail with one clear line when their Python package is missing.

package.xml declares only rosdep keys that install system packages (bloom refuses pip keys), so
a ROS install may lack these packages. Each case runs the CLI in a subprocess whose meta path
refuses the package's import, as an interpreter without it would.
"""

import os
import subprocess
import sys
import textwrap

import pytest

from pkm_dynamics.core.optional import OPTIONAL

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))

BLOCKER = textwrap.dedent("""\
    import sys
    BLOCKED = set(sys.argv.pop(1).split(","))

    class Blocker:
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in BLOCKED:
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
            return None

    sys.meta_path.insert(0, Blocker())
    for name in list(sys.modules):
        if name.split(".")[0] in BLOCKED:
            del sys.modules[name]
    from pkm_dynamics.cli.main import main
    sys.exit(main(sys.argv[1:]))
""")


def _cli(tmp_path, blocked, *args):
    script = tmp_path / "blocked_cli.py"
    script.write_text(BLOCKER)
    return subprocess.run([sys.executable, str(script), ",".join(blocked), *args], cwd=REPO,
                          capture_output=True, text=True, timeout=600)


@pytest.mark.parametrize("blocked, args, package, requirement", [
    (("mcap", "mcap_ros2"), ("replay", "no_such.mcap", "--robot", "3RRR"), "mcap_ros2", "mcap-ros2-support"),
    (("mcap_ros2",), ("plot", "no_such.mcap", "--out", "{tmp}/p.png"), "mcap_ros2", "mcap-ros2-support"),
    (("distributed", "dask"), ("sweep", "3RRR", "--grid", "l1=0.38:0.42:2", "--workers", "2", "--out", "{tmp}/s.csv"),
     "distributed", "dask[distributed]"),
])
def test_missing_optional_package_gives_one_line(tmp_path, blocked, args, package, requirement):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    out = _cli(tmp_path, blocked, *args)
    assert out.returncode == 2, out.stdout[-1000:] + out.stderr[-2000:]
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in out.stderr, out.stderr[-2000:]
    assert f"needs the Python package '{package}'" in lines[0] and f"pip install '{requirement}'" in lines[0]
    assert lines[0].startswith("pkm-dynamics: missing_dependency: "), lines[0]


def test_blocker_blocks(tmp_path):
    """The blocker itself: with nothing blocked, the same replay reaches the file check."""
    out = _cli(tmp_path, ("nothing_at_all",), "replay", "no_such.mcap", "--robot", "3RRR")
    assert out.returncode == 2 and "missing_dependency" not in out.stderr, out.stderr


def test_every_optional_package_is_a_pip_requirement():
    """What the message tells a user to install is what the dev venv installs."""
    with open(os.path.join(REPO, "requirements.txt")) as f:
        text = f.read().lower()
    for feature, requirement in OPTIONAL.values():
        assert requirement.split("[")[0].lower() in text, requirement
